"""Closed loop on other time scales and references (issue 9; docs/presets.md).

Two runs of AspiController and AspiActuator (the paper's identified model as the true
actuator, ideal sensor, Gauss-Seidel with the controller first), each held to what the
controller documents (docs/timescale.md), not to a figure of the paper:

* "fast": the ``fast`` preset -- tau = tauModel = 1e-3 s, step 1e-4 s, xd = 5 sin t,
  x(0) = 1.8 um, 20 s. The error stays in the funnel with no re-initialisation
  (funnelResets = 0), max |e| over the last 5 s is at most 0.1 um, and after the first
  second the command's increment changes sign on at most 5 % of the samples (no
  sample-rate limit cycle).
* "steps": the ``paper`` preset's timing (tau = tauModel = 0.1 s, step 1e-3 s) with
  x(0) = 0 and xd = 0 until 5 s, then +3, -3, +3, -3 um for 5 s each (jumps of 3 and
  6 um, dxd = 0). Each jump leaves the funnel and re-initialises it once
  (funnelResets = 4); from 1 s after each jump to the next, |e| <= 0.1 um at every sample.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np

from .. import presets
from ..reference import Steps
from ._plot import legend_outside, subplots
from .closed_loop import run_loop
from .result import Claim, ExperimentResult, Figure, Kind, Run, doc_body

__all__ = ["run", "STEPS", "sign_change_fraction", "TimeScalesResult"]

NAME = "time_scales"
STEPS = Steps(times=(5.0, 10.0, 15.0, 20.0), levels=(3.0, -3.0, 3.0, -3.0), initial=0.0)
STEPS_STOP = 25.0
SETTLE = 1.0               # s after a jump from which |e| is held
STEADY_ERROR = 0.1         # um
SIGN_CHANGES = 0.05        # fraction of samples


def sign_change_fraction(v, time, after=1.0):
    """Fraction of the samples after ``after`` s at which the increment of v changes sign
    (a period-2 limit cycle gives 1)."""
    dv = np.diff(np.asarray(v, dtype=float))[np.asarray(time)[1:] >= after]
    return float(np.mean(dv[1:] * dv[:-1] < 0.0)) if dv.size > 1 else 0.0


def _preset_run(fmus, preset, reference=None, x0=None, stop=None, progress=None):
    plant = dict(preset.plant)
    ctrl = {**preset.controller, "x": preset.plant.get("x0", 0.0)}
    if x0 is not None:
        plant["x0"], ctrl["x"] = x0, x0
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        out = run_loop(fmus, ctrl, plant, reference or preset.reference,
                       stop or preset.stop_time, preset.step, algorithm=preset.algorithm,
                       progress=progress)
    for w in caught:  # passed on, saying where they come from (a steps run exits at its jumps)
        where = (f"{NAME} experiment, reference steps at t = {', '.join(f'{t:g}' for t in reference.times)} s "
                 "(a funnel exit at each jump is intended; the report counts them)" if reference is not None
                 else f"{NAME} experiment, preset {preset.name!r}")
        warnings.warn(f"{where}: {w.message}", w.category, stacklevel=2)
    return out


def _resets(res):
    return int(res["controller.funnelResets"][-1])


def _inside(track):
    return bool(np.all((track["e"] > track["funnelLow"]) & (track["e"] < track["funnelUp"])))


@dataclass(kw_only=True)
class TimeScalesResult(ExperimentResult):
    """figures of merit by run: resets, steady error, sign-change fraction."""

    merits: dict


def run(fmus, *, identification=None, progress=None):
    """The two runs of the module docstring; ``identification`` is not used."""
    fast = presets.load("fast")
    res_f, tr_f = _preset_run(fmus, fast, progress=progress)
    late = tr_f["time"] >= fast.stop_time - 5.0 - 0.5 * fast.step
    e_fast = float(np.max(np.abs(tr_f["e"][late])))
    sc_fast = sign_change_fraction(tr_f["v"], tr_f["time"])
    r_fast = _resets(res_f)

    paper = presets.load("paper")
    res_s, tr_s = _preset_run(fmus, paper, reference=STEPS, x0=0.0, stop=STEPS_STOP,
                              progress=progress)
    t = tr_s["time"]
    edges = (0.0,) + STEPS.times + (STEPS_STOP,)
    settled = np.zeros(t.size, dtype=bool)
    for a, b in zip(edges[:-1], edges[1:], strict=False):
        settled |= (t >= a + SETTLE - 1e-9) & (t < b - 1e-9)
    e_steps = float(np.max(np.abs(tr_s["e"][settled])))
    r_steps = _resets(res_s)

    claims = [
        Claim("fast preset (tau = 1e-3 s, h = 1e-4 s): funnel held, no re-initialisation",
              "funnelResets = 0, e inside the funnel",
              f"funnelResets = {r_fast}, inside: {'yes' if _inside(tr_f) else 'no'}",
              Kind.CHECK, bool(r_fast == 0 and _inside(tr_f)), "-", "time_scales"),
        Claim("fast preset: max |e| over the last 5 s", f"<= {STEADY_ERROR:g} um",
              f"{e_fast:.3g} um", Kind.CHECK, bool(e_fast <= STEADY_ERROR), "-",
              "time_scales"),
        Claim("fast preset: samples where the increment of v changes sign (t > 1 s)",
              f"<= {100 * SIGN_CHANGES:g} %", f"{100 * sc_fast:.2f} %", Kind.CHECK,
              bool(sc_fast <= SIGN_CHANGES), "-", "time_scales"),
        Claim("steps 0, +3, -3, +3, -3 um (tau = 0.1 s): re-initialisations",
              "funnelResets = 4 (one per jump)", f"funnelResets = {r_steps}", Kind.CHECK,
              bool(r_steps == 4), "-", "time_scales"),
        Claim(f"steps: max |e| from {SETTLE:g} s after each jump to the next",
              f"<= {STEADY_ERROR:g} um", f"{e_steps:.3g} um", Kind.CHECK,
              bool(e_steps <= STEADY_ERROR), "-", "time_scales"),
    ]
    runs = [Run("fast", "fast preset", {"preset": "fast"}, res_f),
            Run("fast_tracking", "fast preset", {"preset": "fast", "series": "tracking"}, tr_f),
            Run("steps", "reference steps", {"preset": "paper", "reference": "steps"}, res_s),
            Run("steps_tracking", "reference steps",
                {"preset": "paper", "reference": "steps", "series": "tracking"}, tr_s)]
    result = TimeScalesResult(
        name=NAME, title="Closed loop at tau = 1 ms and with reference steps",
        description=doc_body(__doc__), runs=runs, claims=claims,
        merits={"fast": {"resets": r_fast, "steady_error": e_fast, "sign_changes": sc_fast},
                "steps": {"resets": r_steps, "settled_error": e_steps}})
    result.figures = [Figure("time_scales", lambda: _draw(tr_f, tr_s))]
    return result


def _draw(tr_f, tr_s):
    fig, ax = subplots(1, 2, figsize=(13, 4.2))
    for a, d, title in ((ax[0], tr_f, "fast preset: tau = 1 ms, h = 0.1 ms"),
                        (ax[1], tr_s, "reference steps: tau = 0.1 s, h = 1 ms")):
        a.plot(d["time"], d["e"], lw=0.7, label="error e = x - x_d")
        a.plot(d["time"], d["funnelUp"], "r--", lw=0.8, label="funnel")
        a.plot(d["time"], d["funnelLow"], "r--", lw=0.8)
        a.set_ylim(-max(1.0, 1.2 * float(np.max(np.abs(d["e"])))),
                   max(1.0, 1.2 * float(np.max(np.abs(d["e"])))))
        a.set_xlabel("time t (s)")
        a.set_ylabel("tracking error (µm)")
        a.set_title(title)
        legend_outside(a)
    return fig
