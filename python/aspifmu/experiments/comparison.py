"""Compensators side by side: why an asymmetric model and its inverse (paper Secs 3 and 5).

Four compensators, each the AspiController FMU with its model parameters set to a model
fitted by the identification experiment to the same sensed data of the actuator: "none"
(a linear gain: the controller's model with p0 only, no plays, no shifts, g = 0, i.e.
v = u_d / p0, still run by the FMU), the inverse of the fitted PI model, the inverse of
the fitted ASPI model, and the exact inverse (the controller's model is the one the plant
FMU simulates). Every run is a co-simulation of the two FMUs on two data sets: the paper's
actuator (the ASPI fit has the true structure) and the shipped non-twin actuator (it does
not), so that the comparison is not built into the data.

Open loop (controller mode 0, ideal sensor, step 1e-3 s): x_d = A sin 2 pi t for the data
set's two amplitudes and one multi-sine. The error on the actuator's hysteresis output is
u - u_d (``compensation.compensation_error``); on the measured displacement x it is
x - G_tau[x_d], the reference passed through the plant's own first-order dynamics (the lag
every compensator shares would otherwise drown the differences). Errors are taken after
the first period (the virgin curve and the filter's start).

Closed loop (mode 1, the paper's gains scaled to the actuator's time constant by the
controller's ``tauModel``, the paper's funnel, x_d = A sin t): each compensator
inside the adaptive loop, and the ASPI inverse with adaptation switched off
(etaZeta = GammaA = etaD = 0). Each row gives the error over the last 5 s (the data set's
window), the number of
funnel re-initialisations (``funnelResets``; derived from ``inFunnel`` when the controller
has no such output) and the time of the first funnel exit, so that a recovered exit is
not hidden by an error measured after the transient.
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import Callable, Dict, Tuple

import numpy as np

from .. import _core, start_values
from ..cosim import simulate
from ._common import ACTUATOR, CONTROLLER, open_system
from ._plot import legend_outside, subplots, ylim_including
from .compensation import compensation_error
from .result import Claim, ExperimentResult, Figure, Kind, Run, Table, doc_body

__all__ = ["run", "open_loop", "closed_loop", "references", "ComparisonResult",
           "COMPENSATORS", "Reference"]

NAME = "comparison"
COMPENSATORS = {"linear": "none (linear gain)", "pi": "PI inverse", "aspi": "ASPI inverse",
                "exact": "exact inverse"}
ADAPTATION_OFF = {"etaZeta": 0.0, "GammaA": 0.0, "etaD": 0.0}
OPEN_LOOP_STEP = 1e-3     # s
ASPI_GAIN = 5.0           # the ASPI inverse's open-loop error at most 1/5 of the others'


@dataclass(frozen=True)
class Reference:
    """x_d(t) and its derivative (um, um/s), the run length and the transient skipped."""

    name: str
    label: str
    xd: Callable
    dxd: Callable
    duration: float
    transient: float


def references(amplitudes):
    """The open-loop references of a data set: two sines at 1 Hz and a multi-sine of
    three incommensurate tones whose sum peaks near the larger amplitude."""
    w = 2 * np.pi
    out = [Reference(f"sine{a:g}", f"{a:g} sin 2πt", lambda t, a=a: a * np.sin(w * t),
                     lambda t, a=a: a * w * np.cos(w * t), 2.0, 1.0) for a in amplitudes]
    tones = ((0.5, 0.7), (0.3, 1.9), (0.2, 3.3))  # (fraction of the amplitude, Hz)
    a = max(amplitudes)
    out.append(Reference("multisine", f"multi-sine ({a:g} µm, 0.7/1.9/3.3 Hz)",
                         lambda t: sum(a * k * np.sin(w * f * t) for k, f in tones),
                         lambda t: sum(a * k * w * f * np.cos(w * f * t) for k, f in tones),
                         3.0, 1.0))
    return out


@dataclass(kw_only=True)
class ComparisonResult(ExperimentResult):
    """open_loop[dataset][(compensator, reference)] -> {"u_max", "u_rms", "x_max",
    "x_rms"} (um); closed_loop[dataset][variant] -> {"max", "rms", "resets",
    "first_exit"} (um, um, count, s or None)."""

    open_loop: Dict[str, Dict[Tuple[str, str], Dict[str, float]]]
    closed_loop: Dict[str, Dict[str, Dict[str, object]]]


def _controller_start(model, dataset, mode, extra=None):
    lo, hi = dataset.v_limits
    start = {"mode": int(mode), "vMin": float(lo), "vMax": float(hi)}
    start.update(start_values(model))
    start.update(extra or {})
    return start


def open_loop(fmus, dataset, model, reference, step=OPEN_LOOP_STEP, progress=None):
    """One open-loop co-simulation (controller mode 0 with ``model``, the data set's true
    actuator with an ideal sensor); returns the series on the sample grid: time t_k,
    u_d, u = Pi[v_k], x(t_k), G_tau[u_d](t_k), e_u = u - u_d, e_x = x - G_tau[u_d]."""
    instances = [("controller", CONTROLLER, _controller_start(model, dataset, 0)),
                 ("plant", ACTUATOR, dataset.plant_start())]
    with open_system(fmus, instances) as system:
        system.connect("controller.v", "plant.v")
        system.set_input("controller.xd", reference.xd)
        system.set_input("controller.dxd", reference.dxd)
        res = simulate(system, reference.duration, step, progress=progress,
                       outputs=["controller.ud", "plant.u", "plant.x"])
    ud = res["controller.ud"][1:]          # the target of sample t_k
    # x(t_k) follows from u of samples before t_k: the filter's convention y[i](u[:i])
    x_ref = _core.filter_first_order(step, dataset.tau, 0.0, ud)
    out = np.empty(len(ud), dtype=[(n, float) for n in ("time", "ud", "u", "x", "x_ref",
                                                         "e_u", "e_x")])
    out["time"], out["ud"], out["u"] = res["time"][:-1], ud, res["plant.u"][1:]
    out["x"], out["x_ref"] = res["plant.x"][:-1], x_ref
    out["e_u"] = compensation_error(res)
    out["e_x"] = out["x"] - x_ref
    return out


def closed_loop(fmus, dataset, model, adaptation=True, progress=None):
    """One closed loop with ``model`` in the controller's inverse (mode 1; adaptation
    off: the three adaptation gains 0) around the data set's true actuator (ideal
    sensor); returns the tracking series on the sample grid, with ``funnelResets``."""
    from ..reference import Sine
    from .closed_loop import run_loop

    cl = dataset.closed_loop
    extra = dict(cl["controller"], x=float(cl["x0"]))
    if not adaptation:
        extra.update(ADAPTATION_OFF)
    with warnings.catch_warnings():
        # a funnel exit is this experiment's result (its table's columns), not a fault
        warnings.filterwarnings("ignore", message=r"(?s)FMU warnings.*funnel",
                                category=RuntimeWarning)
        res, track = run_loop(fmus, _controller_start(model, dataset, 1, extra),
                              dataset.plant_start(x0=float(cl["x0"])),
                              Sine(float(cl["amplitude"]), float(cl["omega"])),
                              float(cl["stop_time"]), float(cl["step"]), progress=progress)
    fields = ("time", "e", "funnelLow", "funnelUp", "v", "inFunnel")
    out = np.empty(len(track), dtype=[(n, track.dtype[n]) for n in fields]
                   + [("funnelResets", float)])
    for n in fields:
        out[n] = track[n]
    if "controller.funnelResets" in res.dtype.names:
        out["funnelResets"] = res["controller.funnelResets"][1:]
    else:  # each exit from the funnel is one re-initialisation of a recovering controller
        exits = np.diff(np.r_[1, out["inFunnel"].astype(int)]) < 0
        out["funnelResets"] = np.cumsum(exits)
    return out


def _closed_loop_metrics(track, window):
    late = track["time"] >= track["time"][-1] - window
    e = track["e"][late]
    # an exit shows as the error outside the bounds, inFunnel false, or a re-initialisation
    # (a controller that re-initialises at once may never report inFunnel false)
    outside = (~(track["inFunnel"].astype(bool) & (track["e"] > track["funnelLow"])
                 & (track["e"] < track["funnelUp"]))
               | (np.diff(np.r_[0.0, track["funnelResets"]]) > 0))
    first = float(track["time"][np.argmax(outside)]) if np.any(outside) else None
    return {"max": float(np.max(np.abs(e))), "rms": float(np.sqrt(np.mean(e ** 2))),
            "resets": int(track["funnelResets"][-1]), "first_exit": first}


def run(fmus, *, identification=None, progress=None):
    """The comparison on every data set of the identification experiment (its fits are
    the compensators' models); needs ``identification``."""
    if identification is None:
        raise ValueError("comparison.run: give identification= (the identification "
                         "experiment's result, whose fits are the compensators)")
    runs, open_metrics, closed_metrics = [], {}, {}
    for name, fits in identification.fits.items():
        ds = fits.dataset
        models = dict(fits.models, exact=ds.truth)
        om, cm = open_metrics.setdefault(name, {}), closed_metrics.setdefault(name, {})
        for ref in references(ds.amplitudes):
            for comp in COMPENSATORS:
                series = open_loop(fmus, ds, models[comp], ref, progress=progress)
                runs.append(Run(f"{name}_open_{comp}_{ref.name}",
                                f"{ds.label}: {COMPENSATORS[comp]}, {ref.label}",
                                {"dataset": name, "part": "open", "compensator": comp,
                                 "reference": ref.name}, series))
                late = series["time"] >= ref.transient
                eu, ex = series["e_u"][late], series["e_x"][late]
                om[(comp, ref.name)] = {
                    "u_max": float(np.max(np.abs(eu))), "u_rms": float(np.sqrt(np.mean(eu ** 2))),
                    "x_max": float(np.max(np.abs(ex))), "x_rms": float(np.sqrt(np.mean(ex ** 2)))}
        variants = [(c, models[c], True) for c in COMPENSATORS] + [("aspi_fixed",
                                                                     models["aspi"], False)]
        for key, model, adapt in variants:
            track = closed_loop(fmus, ds, model, adaptation=adapt, progress=progress)
            runs.append(Run(f"{name}_closed_{key}", f"{ds.label}: {_variant_label(key)}",
                            {"dataset": name, "part": "closed", "compensator": key,
                             "window": float(ds.closed_loop["window"])}, track))
            cm[key] = _closed_loop_metrics(track, float(ds.closed_loop["window"]))
    result = ComparisonResult(name=NAME, title="Compensators compared: none, PI, ASPI, exact",
                              paper_figures="Secs 3, 5", description=doc_body(__doc__),
                              runs=runs, open_loop=open_metrics, closed_loop=closed_metrics)
    for name, fits in identification.fits.items():
        ds = fits.dataset
        result.claims += _claims(ds, open_metrics[name], closed_metrics[name])
        result.tables += _tables(ds, open_metrics[name], closed_metrics[name])
        result.notes.append(_summary(ds, open_metrics[name], closed_metrics[name]))
    sets = list(identification.fits)
    result.figures = [Figure("comparison_open_loop_u", lambda: _draw_open(result, sets, "u")),
                      Figure("comparison_open_loop_x", lambda: _draw_open(result, sets, "x")),
                      Figure("comparison_closed_loop", lambda: _draw_closed(result, sets))]
    return result


def _variant_label(key):
    return "ASPI inverse, adaptation off" if key == "aspi_fixed" else COMPENSATORS[key]


def _worst(om, comp, quantity):
    """The largest error of a compensator over the references."""
    return max(v[quantity] for (c, _ref), v in om.items() if c == comp)


def _claims(ds, om, cm):
    u = {c: _worst(om, c, "u_max") for c in COMPENSATORS}
    ratio = min(u["pi"], u["linear"]) / u["aspi"]
    text = (f"max |u - u_d|: ASPI {u['aspi']:.2g} um, PI {u['pi']:.2g} um "
            f"({u['pi'] / u['aspi']:.0f}x), linear {u['linear']:.2g} um "
            f"({u['linear'] / u['aspi']:.0f}x), exact {u['exact']:.1g} um")
    what = f"open loop on u, ASPI inverse vs PI inverse and linear gain ({ds.label})"
    adaptive = {c: cm[c]["max"] for c in COMPENSATORS}
    masked = (f"max |e| over the last {ds.closed_loop['window']:g} s: linear "
              f"{adaptive['linear']:.3f}, PI {adaptive['pi']:.3f}, ASPI {adaptive['aspi']:.3f}, "
              f"exact {adaptive['exact']:.3f} um; adaptation off: funnel exit "
              + _exit_text(cm["aspi_fixed"]))
    closed = Claim(f"closed loop, each compensator in the adaptive loop ({ds.label})",
                   "not given (the paper runs its ASPI inverse only)", masked, Kind.CHECK,
                   None, "-", "comparison_closed_loop")
    if ds.name == "paper":
        return [Claim(what, "the ASPI inverse cancels the asymmetric hysteresis, a symmetric "
                      f"PI inverse cannot (Secs 3, 5): >= {ASPI_GAIN:g}x smaller error", text,
                      Kind.PAPER, bool(ratio >= ASPI_GAIN), "Secs 3, 5",
                      "comparison_open_loop_u"), closed]
    return [Claim(what, "not given (the fitted structure differs from the actuator's)", text,
                  Kind.CHECK, None, "-", "comparison_open_loop_u"), closed]


def _exit_text(m):
    return "none" if m["first_exit"] is None else f"at {m['first_exit']:.2f} s"


def _tables(ds, om, cm):
    refs = list(dict.fromkeys(r for (_c, r) in om))
    rows = tuple((COMPENSATORS[c], r, *(f"{om[(c, r)][q]:.3g}" for q in ("u_max", "u_rms",
                                                                          "x_max", "x_rms")))
                 for c in COMPENSATORS for r in refs)
    open_table = Table(f"Open loop, {ds.label}: error after the first period (µm); on x "
                       f"against the reference through the plant's dynamics (τ = {ds.tau:g} s):",
                       ("compensator", "reference", "max |u - u_d|", "RMS u - u_d",
                        "max |x - G_τ[x_d]|", "RMS x - G_τ[x_d]"), rows)
    cl = ds.closed_loop
    rows = tuple((_variant_label(k), f"{m['max']:.3g}", f"{m['rms']:.3g}", str(m["resets"]),
                  _exit_text(m)) for k, m in cm.items())
    closed_table = Table(f"Closed loop, {ds.label}: x_d = {cl['amplitude']:g} sin "
                         f"{cl['omega']:g}t µm, x(0) = {cl['x0']:g} µm, error over the last "
                         f"{cl['window']:g} s of {cl['stop_time']:g} s (µm):",
                         ("compensator", "max |e|", "RMS e", "funnelResets",
                          "first funnel exit"), rows)
    return [open_table, closed_table]


def _summary(ds, om, cm):
    """What the numbers show, in words, from the numbers."""
    u = {c: _worst(om, c, "u_max") for c in COMPENSATORS}
    x = {c: _worst(om, c, "x_max") for c in COMPENSATORS}
    e = {c: cm[c]["max"] for c in COMPENSATORS}
    open_ratio = u["linear"] / u["aspi"]
    closed_ratio = e["linear"] / e["aspi"]
    text = (f"**{ds.label.capitalize()}.** In open loop the fitted ASPI inverse leaves at most "
            f"{u['aspi']:.2g} µm of u - u_d, the PI inverse {u['pi']:.2g} µm and the linear "
            f"gain {u['linear']:.2g} µm ({open_ratio:.0f} times the ASPI's); on the measured x, "
            f"against the reference through the plant's dynamics, {x['aspi']:.2g}, "
            f"{x['pi']:.2g} and {x['linear']:.2g} µm. Inside the adaptive loop the same "
            f"compensators leave {e['aspi']:.3f}, {e['pi']:.3f} and {e['linear']:.3f} µm "
            f"over the last {ds.closed_loop['window']:g} s: ")
    if closed_ratio < open_ratio / 2:
        text += (f"the linear gain's error is {closed_ratio:.1f} times the ASPI inverse's "
                 f"instead of {open_ratio:.0f} times, i.e. the adaptive loop masks most of "
                 "the compensator's quality. ")
    else:
        text += (f"the linear gain's error stays {closed_ratio:.1f} times the ASPI "
                 "inverse's, so here the adaptive loop does not mask the compensator. ")
    exits = [f"{COMPENSATORS[c]} at {cm[c]['first_exit']:.2f} s" for c in COMPENSATORS
             if cm[c]["first_exit"] is not None]
    if exits:
        text += ("With adaptation on, the error left the funnel for: " + ", ".join(exits)
                 + " (see the funnelResets column). ")
    fixed = cm["aspi_fixed"]
    text += ("With adaptation switched off the ASPI inverse alone "
             + ("keeps the funnel" if fixed["first_exit"] is None else
                f"leaves the funnel at {fixed['first_exit']:.2f} s")
             + f" (max |e| {fixed['max']:.3f} µm over the last {ds.closed_loop['window']:g} s): "
             "the adaptation, not the inverse, holds the prescribed performance.")
    return text


def _draw_open(result, sets, quantity):
    fig, ax = subplots(len(sets), 1, figsize=(10, 3.8 * len(sets)), squeeze=False)
    for a, name in zip(ax[:, 0], sets, strict=False):
        ref = None
        for comp in COMPENSATORS:
            runs = result.runs_where(dataset=name, part="open", compensator=comp)
            r = runs[-2]  # the larger sine
            ref = r.parameters["reference"]
            d = r.result
            a.semilogy(d["time"], np.abs(d[f"e_{quantity}"]) + 1e-16, lw=0.8,
                       label=COMPENSATORS[comp])  # + 1e-16: the exact inverse's zeros
        a.set_ylim(1e-16, None)
        a.set_xlabel("time t (s)")
        a.set_ylabel("|u - u_d| (µm)" if quantity == "u" else "|x - G_τ[x_d]| (µm)")
        a.set_title(f"{result.run(f'{name}_open_aspi_{ref}').label.split(':')[0]}, "
                    f"x_d = {ref.replace('sine', '')} sin 2πt µm")
        legend_outside(a)
    fig.suptitle("Open loop: error on " + ("the hysteresis output u" if quantity == "u" else
                                           "the measured displacement x"))
    return fig


# the exact inverse is drawn wide and pale underneath: the ASPI inverse's trace lies on it
STYLE = {"linear": {}, "pi": {}, "aspi": {}, "exact": {"lw": 3.0, "alpha": 0.35, "zorder": 1},
         "aspi_fixed": {}}


def _draw_closed(result, sets):
    fig, ax = subplots(len(sets), 2, figsize=(14, 3.8 * len(sets)), squeeze=False)
    for row, name in zip(ax, sets, strict=False):
        runs = result.runs_where(dataset=name, part="closed")
        d = runs[0].result
        window = float(runs[0].parameters["window"])
        late_from = d["time"][-1] - window
        for j, a in enumerate(row):
            shown = runs if j == 0 else [r for r in runs
                                         if r.parameters["compensator"] != "aspi_fixed"]
            m = d["time"] >= (0.0 if j == 0 else late_from)
            for r in shown:
                key = r.parameters["compensator"]
                a.plot(r.result["time"][m], r.result["e"][m],
                       **{"lw": 0.8, **STYLE[key]}, label=_variant_label(key))
            a.plot(d["time"][m], d["funnelUp"][m], "r--", lw=0.8, label="funnel")
            a.plot(d["time"][m], d["funnelLow"][m], "r--", lw=0.8)
            errors = [r.result["e"][m] for r in shown]
            ylim_including(a, *errors, d["funnelUp"][m][-1:], d["funnelLow"][m][-1:])
            a.set_xlabel("time t (s)")
            a.set_ylabel("tracking error e (µm)")
            a.set_title(runs[0].label.split(":")[0] + (": whole run" if j == 0 else
                                                       f": last {window:g} s"))
            legend_outside(a)
    fig.suptitle("Closed loop: each compensator inside the adaptive loop")
    return fig
