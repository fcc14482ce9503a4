"""The adaptive loop against a plain baseline: AspiController mode 1 against mode 2.

Mode 1 is the prescribed performance adaptive law (docs/model.md §8.2); mode 2 the exact
inverse with the zero-order-hold feedforward of dx_d and a pole-placement PI on the
sampled first-order plant (docs/model.md §8.6). Both invert the same model and run with
their defaults; the funnel is the same, and in mode 2 it is only monitored (so exits can
be compared). Each case is one 20 s co-simulation per mode at h = 1e-3 s, Gauss-Seidel,
xd = 5 sin t from x(0) = 1.8 um unless the case says otherwise:

ideal (the controller's model is the actuator's, ideal sensor); noise 0.01 and 0.05 um
(the paper's sensor quantisation 35.53 nm plus seeded Gaussian noise); the actuator's tau
0.2 s and 0.05 s (twice and half the controller's tauModel = 0.1 s); the controller's
model weights +30 % and -30 % of the actuator's; an asymmetric Preisach actuator with the
ASPI model identified from its response (experiments/preisach.py; not an FMU, stepped in
Python); reference steps 0, +3, -3, +3 um every 5 s from x(0) = 0; saturation, xd =
10 sin 2 pi t with vMax = 5 A (the peaks out of reach).

Columns: late max |e| -- over the last 4 s (16-20 s: 1 s after the last reference step),
of the measured error x - xd (what the controller sees, sensor noise included) and of
the true error (the actuator's displacement reconstructed from its hysteresis output u,
noise-free); the time of the first funnel exit; funnelResets; rms dv, the rms of the
current's change per step after the first second; chatter, the fraction of the current's
step-to-step motion that is a period-2 oscillation (the measure of the controller's
chatter output, (B - 3C/2) / (A + B) with A, B, C the mean squares of dv_k + dv_k-1,
dv_k - dv_k-1 and dv_k - dv_k-2, over the samples after the first second); and the largest
value after the first second of the controller's own chatter output (the same measure,
exponentially weighted over 512 steps, docs/model.md §8.7). A controller
"wins" a column in a case when its value is less than 0.8 times the other's (both at or
below 1e-4 um: even).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Dict, Tuple

import numpy as np

from .. import _core, paper_parameters, start_values
from ..reference import Sine, Steps
from ..run import PAPER
from . import preisach
from ._plot import legend_outside, subplots
from .identification import SENSOR_RESOLUTION
from .result import Claim, ExperimentResult, Figure, Kind, Run, Table, doc_body

__all__ = ["run", "CASES", "MODES", "metrics", "chatter", "winner", "readme_table",
           "BaselineResult"]

NAME = "baseline"
MODES = {1: "adaptive (mode 1)", 2: "baseline (mode 2)"}
STOP, STEP, LATE_FROM, SETTLE = 20.0, PAPER.step, 16.0, 1.0   # s
TAU = PAPER.tau                                                # s, the controller's tauModel
WIN_RATIO = 0.8       # a value below 0.8 times the other's wins
EVEN_BELOW = 1e-4     # um: errors both below this are even
PAPER_SINE = Sine(5.0, 1.0)


@dataclass(frozen=True)
class Case:
    """One plant and reference; ``plant`` the AspiActuator's start values (or "preisach"),
    ``controller`` extra controller start values."""

    name: str
    label: str
    plant: object
    controller: Dict[str, float]
    reference: object = PAPER_SINE
    x0: float = PAPER.x0
    tau: float = TAU


def _scaled(factor):
    p = paper_parameters()
    return start_values(p.replace(p0=p.p0 * factor, p=p.p * factor, q=p.q * factor))


def _sensor(noise):
    return {"sensorResolution": SENSOR_RESOLUTION, "noiseStd": noise, "seed": 1}


CASES = (
    Case("ideal", "ideal", {}, {}),
    Case("noise0.01", "noise 0.01 µm", _sensor(0.01), {}),
    Case("noise0.05", "noise 0.05 µm", _sensor(0.05), {}),
    Case("tau2x", "actuator τ ×2", {}, {}, tau=2 * TAU),
    Case("tau0.5x", "actuator τ ×0.5", {}, {}, tau=0.5 * TAU),
    Case("weights_plus30", "model weights +30 %", {}, _scaled(1.3)),
    Case("weights_minus30", "model weights −30 %", {}, _scaled(0.7)),
    Case("preisach", "Preisach actuator", "preisach", {}),
    Case("steps", "reference steps", {}, {}, Steps((5.0, 10.0, 15.0), (3.0, -3.0, 3.0)), x0=0.0),
    Case("saturation", "saturation (vMax 5 A)", {}, {"vMax": 5.0},
         Sine(10.0, 2 * np.pi)),
)


def chatter(v, time, settle=SETTLE):
    """The period-2 fraction of the step-to-step motion of v after ``settle`` (s), in
    [0, 1] (see the module docstring); 0 for a command that does not move."""
    dv = np.diff(np.asarray(v, dtype=float))[np.asarray(time)[1:] >= settle]
    if len(dv) < 3:
        return 0.0
    a = np.mean((dv[1:] + dv[:-1]) ** 2)
    b = np.mean((dv[1:] - dv[:-1]) ** 2)
    c = np.mean((dv[2:] - dv[:-2]) ** 2)
    return float(np.clip((b - 1.5 * c) / (a + b), 0.0, 1.0)) if a + b > 0 else 0.0


def metrics(track, tau, x0):
    """The columns of one run (see the module docstring) from its tracking array."""
    t = track["time"]
    late, moving = t >= LATE_FROM - 0.5 * STEP, t[1:] >= SETTLE
    x_true = _core.filter_first_order(STEP, tau, x0, np.ascontiguousarray(track["u"]))
    exits = np.flatnonzero(~track["inFunnel"])
    dv = np.diff(track["v"])[moving]
    return {"late_e": float(np.max(np.abs(track["e"][late]))),
            "late_true": float(np.max(np.abs(x_true[late] - track["xd"][late]))),
            "first_exit": float(t[exits[0]]) if len(exits) else None,
            "resets": int(track["funnelResets"][-1]),
            "dv_rms": float(np.sqrt(np.mean(dv ** 2))),
            "chatter": chatter(track["v"], t),
            "chatter_fmu": float(np.max(track["chatter"][t >= SETTLE]))}


def winner(one, two, floor=0.0):
    """1 or 2 (the mode with the clearly smaller value) or 0 (even)."""
    if max(one, two) <= floor:
        return 0
    if one < WIN_RATIO * two:
        return 1
    if two < WIN_RATIO * one:
        return 2
    return 0


def _run_case(fmus, case, mode):
    from .closed_loop import run_loop

    ctrl = dict(case.controller, mode=mode)
    if case.plant == "preisach":
        model, _report = preisach.identified_model()
        ctrl.update(start_values(model))
        return preisach.closed_loop(fmus, ctrl, case.reference, STOP, STEP, tau=case.tau,
                                    x0=case.x0)
    plant = dict(case.plant, tau=case.tau, x0=case.x0)
    with warnings.catch_warnings():
        # funnel exits and saturation are this experiment's results, not faults
        warnings.filterwarnings("ignore", message=r"(?s)FMU warnings", category=RuntimeWarning)
        res, track = run_loop(fmus, dict(ctrl, x=case.x0), plant, case.reference, STOP, STEP)
    out = np.empty(len(track), dtype=track.dtype.descr + [("funnelResets", np.int32),
                                                           ("chatter", float)])
    for name in track.dtype.names:
        out[name] = track[name]
    out["funnelResets"] = res["controller.funnelResets"][1:]
    out["chatter"] = res["controller.chatter"][1:]
    return out


@dataclass(kw_only=True)
class BaselineResult(ExperimentResult):
    """values[case][mode] -> the metrics dict of that run."""

    values: Dict[str, Dict[int, Dict[str, object]]]

    def wins(self, column, floor=0.0) -> Dict[int, Tuple[str, ...]]:
        """mode (0: even) -> the case names where it wins ``column``."""
        out = {0: [], 1: [], 2: []}
        for case in CASES:
            v = self.values[case.name]
            out[winner(v[1][column], v[2][column], floor)].append(case.name)
        return {k: tuple(names) for k, names in out.items()}


def _fmt(value, unit=""):
    if value is None:
        return "never"
    if isinstance(value, int):
        return str(value)
    return f"{value:.2g}{unit}"


def _rows(values):
    rows = []
    for case in CASES:
        for mode, label in MODES.items():
            v = values[case.name][mode]
            rows.append((case.label, label, _fmt(v["late_e"]), _fmt(v["late_true"]),
                         _fmt(v["first_exit"], " s"), _fmt(v["resets"]), _fmt(v["dv_rms"]),
                         _fmt(v["chatter"]), _fmt(v["chatter_fmu"])))
    return tuple(rows)


COLUMNS = ("case", "controller", "late max |e| (µm)", "late max |true e| (µm)", "first exit",
           "funnelResets", "rms Δv (A/step)", "chatter", "chatter output, max")


def _labels(names):
    by_name = {c.name: c.label for c in CASES}
    return ", ".join(by_name[n] for n in names) or "none"


def verdicts(result):
    """Plain statements of who wins each column, built from the measured values."""
    out = []
    for column, what, floor in (("late_true", "the late true error", EVEN_BELOW),
                                ("dv_rms", "the rms current step", 0.0)):
        w = result.wins(column, floor)
        out.append(f"On {what}, the baseline (mode 2) wins: {_labels(w[2])}; the adaptive "
                   f"loop (mode 1) wins: {_labels(w[1])}; even: {_labels(w[0])}.")
    resets = [c.label for c in CASES
              if result.values[c.name][1]["resets"] != result.values[c.name][2]["resets"]]
    out.append("funnelResets differ in: " + (", ".join(resets) or "no case") + ".")
    return out


def readme_table(result):
    """The README's summary table (Markdown) of this result: late true error and rms Δv."""
    lines = ["| case | late max \\|true e\\| (µm), mode 1 / mode 2 | rms Δv (A/step), mode 1 / mode 2 |",
             "|---|---|---|"]
    for case in CASES:
        v = result.values[case.name]
        lines.append(f"| {case.label} | {_fmt(v[1]['late_true'])} / {_fmt(v[2]['late_true'])} | "
                     f"{_fmt(v[1]['dv_rms'])} / {_fmt(v[2]['dv_rms'])} |")
    return "\n".join(lines)


def run(fmus, *, identification=None, progress=None):
    """Every case in both modes; returns a BaselineResult."""
    runs, values = [], {}
    for case in CASES:
        values[case.name] = {}
        for mode in MODES:
            track = _run_case(fmus, case, mode)
            values[case.name][mode] = metrics(track, case.tau, case.x0)
            runs.append(Run(f"{case.name}_mode{mode}", f"{case.label}, {MODES[mode]}",
                            {"case": case.name, "mode": mode}, track))
    result = BaselineResult(
        name=NAME, title="The adaptive loop against an inverse + feedforward + PI baseline",
        paper_figures="not in the paper", description=doc_body(__doc__), runs=runs,
        values=values,
        tables=[Table("Mode 1 (adaptive) and mode 2 (baseline), 20 s per run:", COLUMNS,
                      _rows(values))],
        figures=[Figure("baseline_comparison", lambda: _draw(values))])
    result.notes = verdicts(result)
    ideal, steps = values["ideal"][2], values["steps"]
    result.claims = [
        Claim("baseline (mode 2), ideal: late max |e|", "<= 0.01 µm (docs/model.md §8.6)",
              f"{ideal['late_e']:.2g} µm", Kind.CHECK, ideal["late_e"] <= 0.01,
              figure="baseline_comparison"),
        Claim("funnel exits counted alike: reference steps, funnelResets mode 1 / mode 2",
              "one per step (3 / 3): mode 2 monitors the same funnel",
              f"{steps[1]['resets']} / {steps[2]['resets']}", Kind.CHECK,
              steps[1]["resets"] == steps[2]["resets"] == 3),
        Claim("who has the smaller late true error (cases won)", "measured, no expectation",
              "; ".join(f"{MODES[m]}: {len(result.wins('late_true', EVEN_BELOW)[m])}"
                        for m in (1, 2)) + f"; even: {len(result.wins('late_true', EVEN_BELOW)[0])}",
              Kind.CHECK, figure="baseline_comparison"),
        Claim("who has the smaller rms current step (cases won)", "measured, no expectation",
              "; ".join(f"{MODES[m]}: {len(result.wins('dv_rms')[m])}" for m in (1, 2))
              + f"; even: {len(result.wins('dv_rms')[0])}", Kind.CHECK,
              figure="baseline_comparison"),
    ]
    return result


def _draw(values):
    fig, axes = subplots(2, 1, figsize=(8.0, 5.5), sharex=True)
    names = [c.name for c in CASES]
    pos = np.arange(len(names))
    for ax, column, label in ((axes[0], "late_true", "late max |true e| (µm)"),
                              (axes[1], "dv_rms", "rms Δv per step (A)")):
        for offset, (mode, mlabel) in zip((-0.2, 0.2), MODES.items(), strict=True):
            ys = [max(values[n][mode][column], 1e-9) for n in names]
            ax.bar(pos + offset, ys, width=0.4, label=mlabel)
        ax.set_yscale("log")
        ax.set_ylabel(label)
        legend_outside(ax)
    axes[1].set_xticks(pos, [c.label for c in CASES], rotation=35, ha="right", fontsize=8)
    return fig
