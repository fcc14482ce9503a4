"""The experiments of docs/model.md §9, each a co-simulation of the project's FMUs.

One module per experiment; each has ``run(fmus, *, identification=None, progress=None,
...)`` returning an ``ExperimentResult`` (a subclass with the experiment's typed values),
where ``fmus`` maps a model identifier ("AspiActuator", "AspiController") to the path of
its .fmu (``aspifmu.fmubuild.build_fmus()`` returns such a dict) and ``identification`` is
the identification experiment's ``IdentificationResult`` (its ``identified`` model, its
``fits`` of every data set; experiments that do not use it ignore it). An
ExperimentResult owns its runs (``Run``: name, label, parameters, structured array), its
claims (``Claim``, whose ``Kind`` says whether the paper's value is comparable or a
hardware figure), its figures and tables; ``aspifmu.report`` lays them out.

``run_all(fmus)`` runs them in report order: the identification first, because its
identified parameters become the controller's model in the "identified" variants.
"""

from . import (
    baseline,
    closed_loop,
    comparison,
    compensation,
    construction,
    identification,
    loops,
    pi_versus_aspi,
    time_scales,
    timescale_sweep,
)
from .result import Claim, ExperimentResult, Figure, Kind, Run, Table

__all__ = ["run_all", "EXPERIMENTS", "ASSUMPTIONS", "Claim", "ExperimentResult", "Figure",
           "Kind", "Run", "Table", "identification", "pi_versus_aspi", "construction", "loops", "compensation",
           "closed_loop", "comparison", "baseline", "timescale_sweep", "time_scales"]

# what this reproduction assumes where the paper is silent (stated at the top of the report)
ASSUMPTIONS = (
    "The \"true\" actuator is the paper's identified ASPI model (its Sec. 6.2 weights, "
    "thresholds r and slopes c) followed by first-order dynamics tau x' = -x + u; the "
    "identification therefore fits data of its own structure (a self-consistency check).",
    "tau = 0.1 s is this project's assumption: the paper gives no time constant; 0.1 s is "
    "chosen because the paper's controller gains fit it (docs/model.md §7). Terfenol-D "
    "hardware is much faster.",
    f"Sensor in the identification and the \"identified model + sensor\" runs: quantisation "
    f"{identification.SENSOR_RESOLUTION * 1e3:g} nm (the paper's capacitive sensor) plus "
    f"Gaussian noise sigma = {identification.NOISE_STD:g} um (this project's assumption; the "
    "paper gives no noise level); the other runs use an ideal sensor.",
    "Communication step 1e-3 s, Gauss-Seidel with the controller first; no unmodelled "
    "dynamics, so hardware figures of the paper are shown for reference, not held.",
)

# the experiments after the identification, in report order (each takes identification=)
EXPERIMENTS = (pi_versus_aspi, construction, loops, compensation, closed_loop, time_scales, comparison,
               baseline, timescale_sweep)


def run_all(fmus, progress=None):
    """Run every experiment at full length; returns a list of ExperimentResult in report
    order."""
    ident = identification.run(fmus, progress=progress)
    return [ident] + [m.run(fmus, identification=ident, progress=progress)
                      for m in EXPERIMENTS]
