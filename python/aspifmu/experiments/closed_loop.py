"""Closed-loop prescribed performance adaptive control (paper Figs 14-16).

AspiController (mode 1) and AspiActuator in a loop: ``plant.x -> controller.x``,
``controller.v -> plant.v``; xd = 5 sin t, dxd = 5 cos t, x(0) = 1.8 um, tau = 0.1 s, 45 s,
step 1e-3 s, Gauss-Seidel with the controller first (the order rule of aspifmu.cosim: the
instance fed with the reference goes first when cutting either connection costs the same),
the paper's gains and funnel (the FMU's defaults).

Variants: "exact model" (the controller's model is the actuator's, ideal sensor) and
"identified model + sensor" (the identification experiment's model in the controller, the
experiment's sensor -- 35.53 nm quantisation and noise -- on the actuator).

Tracking data are put on the sample grid: at t_k the measured x(t_k) (row k of the plant),
xd(t_k), e = x - xd, and the controller's funnel bounds, rho and command v for sample t_k
(row k+1 of the controller: its outputs after doStep(t_k) describe sample t_k). The
controller's own ``e`` must equal x - xd there, which checks the timing end to end.
"""

from __future__ import annotations

import numpy as np

from .. import start_values
from ..cosim import simulate
from ._common import ACTUATOR, CONTROLLER, ExperimentResult, Row, actuator_start, open_system
from .identification import SENSOR_RESOLUTION

NAME = "closed_loop"
PAPER_STEADY_ERROR = 0.45  # um, over the last seconds
V_LIMIT = 6.0              # A


def closed_loop(fmus, stop_time=45.0, step=1e-3, tau=0.1, x0=1.8, model=None,
                resolution=0.0, noise=0.0, seed=1, amplitude=5.0, frequency=None,
                algorithm="gauss-seidel", controller=None, weight_scale=1.0, mode=1,
                progress=None):
    """One closed-loop co-simulation (mode 1; mode 0 runs the compensator alone, which
    ignores the fed-back x). model: the controller's AspiParameters (None: its
    default, the actuator's); weight_scale scales the *actuator's* true weights (model
    mismatch); frequency: of xd = A sin(w t) in Hz (None: w = 1 rad/s as in the paper);
    controller: extra controller start values. Returns (cosim result, tracking array)."""
    from .. import paper_parameters

    w = 1.0 if frequency is None else 2 * np.pi * frequency
    ctrl = {"mode": int(mode), "x": x0}
    if model is not None:
        ctrl.update(start_values(model))
    ctrl.update(controller or {})
    truth = None
    if weight_scale != 1.0:
        p = paper_parameters()
        truth = p.replace(p0=p.p0 * weight_scale, p=p.p * weight_scale, q=p.q * weight_scale)
    plant = actuator_start(x0=x0, tau=tau, resolution=resolution, noise=noise, seed=seed,
                           params=truth)
    instances = [("controller", CONTROLLER, ctrl), ("plant", ACTUATOR, plant)]
    with open_system(fmus, instances) as system:
        system.connect("plant.x", "controller.x")
        system.connect("controller.v", "plant.v")
        system.set_input("controller.xd", lambda t: amplitude * np.sin(w * t))
        system.set_input("controller.dxd", lambda t: amplitude * w * np.cos(w * t))
        res = simulate(system, stop_time, step, algorithm=algorithm, progress=progress)
    t = res["time"]
    track = np.empty(len(t) - 1, dtype=[
        ("time", float), ("x", float), ("xd", float), ("e", float), ("e_controller", float),
        ("funnelLow", float), ("funnelUp", float), ("rho", float), ("v", float),
        ("u", float), ("inFunnel", bool), ("zetaHat", float), ("aHat", float),
        ("DHat", float)])
    track["time"] = t[:-1]
    track["x"] = res["plant.x"][:-1]
    track["xd"] = amplitude * np.sin(w * t[:-1])
    track["e"] = track["x"] - track["xd"]
    for name in ("funnelLow", "funnelUp", "rho", "v", "inFunnel", "zetaHat", "aHat", "DHat"):
        track[name] = res[f"controller.{name}"][1:]
    track["e_controller"] = res["controller.e"][1:]
    track["u"] = res["plant.u"][1:]  # Pi[v_k], held over [t_k, t_k+1)
    return res, track


def assess(track, label, steady_from=40.0):
    """Report rows for one closed-loop run."""
    inside = bool(np.all(track["inFunnel"]) and np.all(track["e"] > track["funnelLow"])
                  and np.all(track["e"] < track["funnelUp"]))
    late = track["time"] >= steady_from
    e_late = float(np.max(np.abs(track["e"][late])))
    v_max = float(np.max(np.abs(track["v"])))
    v_steady = float(np.max(np.abs(track["v"][track["time"] >= 5.0])))
    stop = float(track["time"][-1] + (track["time"][1] - track["time"][0]))
    margin = float(np.min(np.minimum(track["e"] - track["funnelLow"],
                                     track["funnelUp"] - track["e"])))
    return [
        Row(NAME, f"error stays in the funnel ({label})", "Mlow rho < e < Mup rho",
            f"{'yes' if inside else 'no'} (smallest margin {margin:.3g} um)", inside, "Fig. 14",
            "closed_loop_error.png"),
        Row(NAME, f"max |e| over {steady_from:g}-{stop:g} s ({label})",
            f"~{PAPER_STEADY_ERROR} um", f"{e_late:.3f} um", bool(e_late <= PAPER_STEADY_ERROR),
            "Fig. 14", "closed_loop_error.png"),
        Row(NAME, f"current |v| ({label})", "~3 A (limit 6 A)",
            f"max {v_max:.2f} A, after 5 s {v_steady:.2f} A", bool(v_max <= V_LIMIT), "Fig. 16",
            "closed_loop_current.png"),
    ]


def run(fmus, identified=None, stop_time=45.0, step=1e-3, progress=None):
    """``identified``: AspiParameters for the second variant (skipped when None). The full
    45 s are needed for the steady-error claim over 40-45 s."""
    rows, data, extra = [], {}, {}
    variants = [("exact model", dict(model=None))]
    if identified is not None:
        variants.append(("identified model + sensor",
                         dict(model=identified, resolution=SENSOR_RESOLUTION, noise=0.01)))
    for label, kw in variants:
        res, track = closed_loop(fmus, stop_time=stop_time, step=step, progress=progress, **kw)
        key = "exact" if label == "exact model" else "identified"
        data[f"{key}"] = res
        data[f"{key}_tracking"] = track
        extra[f"{key}_timing_mismatch"] = float(np.max(np.abs(track["e"]
                                                              - track["e_controller"])))
        rows += assess(track, label)
    return ExperimentResult(NAME, "Closed-loop prescribed performance adaptive control", rows,
                            data, extra)


__all__ = ["run", "closed_loop", "assess"]
