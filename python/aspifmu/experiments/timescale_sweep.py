"""A small time-scale map: the paper's loop over the actuator's time constant and the step.

A robustness sweep (``aspifmu.sweep``, on a local Dask cluster of two worker processes)
of the closed loop of the closed-loop experiment, 10 s each, over tau = 0.1, 0.03 and
0.01 s and h = 1, 2, 5 and 10 ms (12 runs; h/tau from 0.01 to 1), with the controller told
the actuator's time constant (``tau_model`` = tau) where the controller has that parameter.
It is the small version of examples/timescale_map.toml; the map shows where the sampled
loop holds its funnel and where the command starts to alternate (Δv changing sign at most
samples; ideal sensor, so the sign count is not confused by noise). The paper has no such
figure: this is a robustness check of this implementation, not a reproduction.
"""

from __future__ import annotations

import os
import shutil
import tempfile

import numpy as np

from .result import Claim, ExperimentResult, Figure, Kind, Run, doc_body

NAME = "timescale_sweep"
TAUS = (0.1, 0.03, 0.01)
STEPS = (1e-3, 2e-3, 5e-3, 1e-2)
STOP_TIME = 10.0
CHATTER_LIMIT = 0.05   # fraction of samples with a sign change of dv that counts as alternating
FIGURE = "timescale_map"


def spec(fmus=None):
    """The sweep's Spec; tau_model follows tau when the controller has tauModel."""
    from ..sweep import Spec

    base = {"preset": "paper", "stop_time": STOP_TIME}
    if fmus is None or _has_tau_model(fmus):
        base["tau_model"] = "tau"
    return Spec(base=base, factors={"tau": list(TAUS), "step": list(STEPS)},
                plot={"x": "tau", "y": "step"})


def _has_tau_model(fmus):
    from fmpy import read_model_description
    md = read_model_description(os.fspath(fmus["AspiController"]))
    return any(v.name == "tauModel" for v in md.modelVariables)


def run(fmus, *, identification=None, workers=2, progress=None):
    """Run the sweep into a temporary folder; its rows become the result's run "map".
    ``identification`` is not used."""
    from ..sweep import read_rows, run_sweep

    sweep = spec(fmus)
    tmp = tempfile.mkdtemp(prefix="aspifmu-timescale-")
    try:
        run_sweep(sweep, os.path.join(tmp, "sweep"), {k: str(v) for k, v in fmus.items()},
                  workers=min(workers, os.cpu_count() or 1), progress=bool(progress))
        table = read_rows(os.path.join(tmp, "sweep"))
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    rows = sorted(table.to_pylist(), key=lambda r: r["index"])
    data = np.empty(len(rows), dtype=[
        ("tau", float), ("step", float), ("h_over_tau", float), ("funnel_held", bool),
        ("funnel_resets", float), ("e_late_max", float), ("dv_sign_changes", float),
        ("failed", bool)])
    for i, r in enumerate(rows):
        data[i] = (r["tau"], r["step"], r["step"] / r["tau"], bool(r["funnel_held"]),
                   np.nan if r["funnel_resets"] is None else r["funnel_resets"],
                   r["e_late_max"], r["dv_sign_changes"], r["error"] is not None)
    from ..sweep.summary import draw_map

    return ExperimentResult(
        name=NAME, title="Time-scale map: tau x h sweep on Dask",
        description=doc_body(__doc__),
        runs=[Run("map", f"{len(data)} runs over tau x h", {"runs": len(data)}, data)],
        claims=assess(data, sweep),
        figures=[Figure(FIGURE, lambda: draw_map(
            table, sweep, title="Time-scale map: funnel held over tau x h (sweep on Dask)"))])


def assess(data, sweep):
    """The claims of the map (checks of this project: the paper has no such map)."""
    from ..paramfile import STEP_PER_TAU

    good = data["funnel_held"] & (data["dv_sign_changes"] <= CHATTER_LIMIT) & ~data["failed"]
    smooth = data[good]
    largest = f"{smooth['h_over_tau'].max():.3g}" if len(smooth) else "none"
    follows = "tau_model = tau" if "tau_model" in sweep.constants else "default tauModel"
    inside = data["h_over_tau"] <= 1.0 / STEP_PER_TAU * (1 + 1e-9)
    return [
        Claim(f"sweep of {len(data)} runs on a local Dask cluster", "every run has its row",
              f"{len(data) - int(data['failed'].sum())} of {len(data)} runs without error",
              Kind.CHECK, bool(not data["failed"].any()), "", FIGURE),
        Claim(f"funnel held, dv sign changes <= {CHATTER_LIMIT:.0%}, wherever h/tau <= 1/{STEP_PER_TAU:g} "
              f"({follows})", "every such run (the default step rule of a parameter file)",
              f"{int(np.sum(good & inside))} of {int(np.sum(inside))} runs; in all "
              f"{len(smooth)} of {len(data)}, largest h/tau {largest}",
              Kind.CHECK, bool(np.all(good[inside])), "", FIGURE),
    ]


__all__ = ["run", "spec", "assess", "TAUS", "STEPS"]
