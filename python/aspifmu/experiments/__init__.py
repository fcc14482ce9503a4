"""The experiments of MODEL.md section 9, each a co-simulation of the project's FMUs.

One module per experiment; each has ``run(fmus, ...) -> ExperimentResult`` where
``fmus`` maps a model identifier ("AspiActuator", "AspiController") to the path of its .fmu
(``aspifmu.fmubuild.build_fmus()`` returns such a dict). An ExperimentResult carries the
simulated arrays (numpy structured arrays as ``aspifmu.cosim.simulate`` returns them) and the
report rows: what the paper shows, what this run gives, and whether it holds.

``run_all(fmus)`` runs them in order: the identification first, because its
identified parameters become the controller's model in the "identified" variants.
"""

from ._common import ExperimentResult, Row, PAPER_FIGURES  # noqa: F401
from . import identification, loops, compensation, closed_loop  # noqa: F401

EXPERIMENTS = ("identification", "loops", "compensation", "closed_loop")


def run_all(fmus, progress=None):
    """Run every experiment (all at full length: about 150 000 co-simulation steps, a few
    seconds); returns a list of ExperimentResult in report order."""
    ident = identification.run(fmus, progress=progress)
    model = ident.extra["identified"]
    return [
        ident,
        loops.run(fmus, progress=progress),
        compensation.run(fmus, identified=model, progress=progress),
        closed_loop.run(fmus, identified=model, progress=progress),
    ]
