"""Closed-loop prescribed performance adaptive control (paper Figs 14-16).

AspiController (mode 1) and AspiActuator in a loop: ``plant.x -> controller.x``,
``controller.v -> plant.v``; xd = 5 sin t, dxd = 5 cos t, x(0) = 1.8 um, tau = 0.1 s, 45 s,
step 1e-3 s, Gauss-Seidel with the controller first (the order rule of aspifmu.cosim: the
instance fed with the reference goes first when cutting either connection costs the same),
the paper's gains and funnel (the FMU's defaults). The paper's Figs 14-16 are measured on
its hardware (unmodelled dynamics, a real sensor); its ~0.45 um and ~3 A are shown for
reference only, the funnel is the paper's design guarantee and is held.

Variants: "exact model" (the controller's model is the actuator's, ideal sensor) and
"identified model + sensor" (the identification experiment's model in the controller, the
experiment's sensor -- 35.53 nm quantisation and noise -- on the actuator).

Tracking data are put on the sample grid: at t_k the measured x(t_k) (row k of the plant),
xd(t_k), e = x - xd, and the controller's funnel bounds, rho and command v for sample t_k
(row k+1 of the controller: its outputs after doStep(t_k) describe sample t_k). The
controller's own ``e`` must equal x - xd there, which checks the timing end to end.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import start_values
from .._deprecation import renamed_keyword
from ..cosim import simulate
from ..run import PAPER
from ._common import ACTUATOR, CONTROLLER, actuator_start, open_system
from ._plot import legend_outside, subplots, ylim_including
from .identification import NOISE_STD, SENSOR_RESOLUTION
from .result import Claim, ExperimentResult, Figure, Kind, Run, doc_body

__all__ = ["run", "closed_loop", "run_loop", "assess", "ClosedLoopResult"]

NAME = "closed_loop"
PAPER_STEADY_ERROR = 0.45  # um, over the last seconds
V_LIMIT = PAPER.v_max      # A


@renamed_keyword("model", "controller_params")
def closed_loop(fmus, stop_time=PAPER.stop_time, step=PAPER.step, tau=PAPER.tau, x0=PAPER.x0,
                controller_params=None, resolution=0.0, noise=0.0, seed=1,
                amplitude=PAPER.amplitude, frequency=None, algorithm=PAPER.algorithm,
                controller=None, weight_scale=1.0, mode=1,
                progress=None, realtime=False, stats=None, reference=None):
    """One closed-loop co-simulation (mode 1; mode 0 runs the compensator alone, which
    ignores the fed-back x). controller_params: the controller's AspiParameters (None: its
    default, the actuator's; ``model=`` is its deprecated spelling); weight_scale scales the
    *actuator's* true weights (model mismatch); frequency: of xd = A sin(w t) in Hz (None:
    w = 1 rad/s as in the paper); reference: an aspifmu.reference object (Sine, Steps)
    instead of amplitude/frequency; controller: extra controller start values; realtime,
    stats: as for ``aspifmu.cosim.simulate``. Returns (cosim result, tracking array)."""
    from .. import paper_parameters
    from ..reference import Sine

    if reference is None:
        reference = Sine(amplitude, PAPER.omega if frequency is None else 2 * np.pi * frequency)
    ctrl = {"mode": int(mode), "x": x0}
    if controller_params is not None:
        ctrl.update(start_values(controller_params))
    ctrl.update(controller or {})
    truth = None
    if weight_scale != 1.0:
        p = paper_parameters()
        truth = p.replace(p0=p.p0 * weight_scale, p=p.p * weight_scale, q=p.q * weight_scale)
    plant = actuator_start(x0=x0, tau=tau, resolution=resolution, noise=noise, seed=seed,
                           params=truth)
    return run_loop(fmus, ctrl, plant, reference, stop_time, step, algorithm=algorithm,
                    progress=progress, realtime=realtime, stats=stats)


def run_loop(fmus, controller_start, plant_start, reference, stop_time, step,
             algorithm="gauss-seidel", progress=None, realtime=False, stats=None,
             plant_ports=("v", "x"), **simulate_options):
    """The loop of closed_loop() with exactly the given start values (an empty dict
    sets none: the FMUs run on their defaults). reference: an aspifmu.reference object;
    plant_ports: the plant's current input and displacement output (another plant FMU
    than AspiActuator may call them otherwise; its ``u``, when it has none, is NaN in
    the tracking array); simulate_options: more keywords of ``aspifmu.cosim.simulate``
    (e.g. ``spin``). Returns (cosim result, tracking array on the sample grid)."""
    v_in, x_out = plant_ports
    instances = [("controller", CONTROLLER, dict(controller_start)),
                 ("plant", ACTUATOR, dict(plant_start))]
    with open_system(fmus, instances) as system:
        system.connect(f"plant.{x_out}", "controller.x")
        system.connect("controller.v", f"plant.{v_in}")
        system.set_input("controller.xd", reference.xd)
        system.set_input("controller.dxd", reference.dxd)
        res = simulate(system, stop_time, step, algorithm=algorithm, progress=progress,
                       realtime=realtime, stats=stats, **simulate_options)
    t = res["time"]
    track = np.empty(len(t) - 1, dtype=[
        ("time", float), ("x", float), ("xd", float), ("e", float), ("e_controller", float),
        ("funnelLow", float), ("funnelUp", float), ("rho", float), ("v", float),
        ("u", float), ("inFunnel", bool), ("zetaHat", float), ("aHat", float),
        ("DHat", float)])
    track["time"] = t[:-1]
    track["x"] = res[f"plant.{x_out}"][:-1]
    track["xd"] = reference.xd(t[:-1])
    track["e"] = track["x"] - track["xd"]
    for name in ("funnelLow", "funnelUp", "rho", "v", "inFunnel", "zetaHat", "aHat", "DHat"):
        track[name] = res[f"controller.{name}"][1:]
    track["e_controller"] = res["controller.e"][1:]
    # Pi[v_k], held over [t_k, t_k+1)
    track["u"] = res["plant.u"][1:] if "plant.u" in res.dtype.names else np.nan
    return res, track


@dataclass(kw_only=True)
class ClosedLoopResult(ExperimentResult):
    """timing_mismatch: variant -> max |e - e_controller| (um), the end-to-end timing
    check (the controller saw x(t_k) and x_d(t_k))."""

    timing_mismatch: dict

    def tracking(self, variant):
        """The tracking array of a variant ("exact" or "identified")."""
        return self.run(f"{variant}_tracking").result


VARIANTS = {"exact": "exact model", "identified": "identified model + sensor"}


def assess(track, label, steady_from=40.0):
    """Claims for one closed-loop run."""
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
        Claim(f"error stays in the funnel ({label})", "Mlow rho < e < Mup rho (by design)",
              f"{'yes' if inside else 'no'} (smallest margin {margin:.3g} um)", Kind.PAPER,
              inside, "Fig. 14", "closed_loop_error"),
        Claim(f"max |e| over {steady_from:g}-{stop:g} s ({label})",
              f"~{PAPER_STEADY_ERROR} um", f"{e_late:.3f} um", Kind.HARDWARE, None,
              "Fig. 14", "closed_loop_error"),
        Claim(f"current |v| ({label})", f"~3 A (limit {V_LIMIT:g} A)",
              f"max {v_max:.2f} A, after 5 s {v_steady:.2f} A", Kind.HARDWARE, None,
              "Fig. 16", "closed_loop_current"),
    ]


def run(fmus, *, identification=None, stop_time=PAPER.stop_time, step=PAPER.step, progress=None):
    """``identification``: the identification experiment's result, whose model is the
    second variant's (skipped when None). The full 45 s are needed for the steady-error
    claim over 40-45 s."""
    identified = None if identification is None else identification.identified
    runs, claims, mismatch = [], [], {}
    variants = [("exact", dict(controller_params=None))]
    if identified is not None:
        variants.append(("identified", dict(controller_params=identified,
                                            resolution=SENSOR_RESOLUTION, noise=NOISE_STD)))
    for key, kw in variants:
        res, track = closed_loop(fmus, stop_time=stop_time, step=step, progress=progress, **kw)
        runs += [Run(key, VARIANTS[key], {"variant": key, "series": "cosim"}, res),
                 Run(f"{key}_tracking", VARIANTS[key], {"variant": key, "series": "tracking"},
                     track)]
        mismatch[key] = float(np.max(np.abs(track["e"] - track["e_controller"])))
        claims += assess(track, VARIANTS[key])
    result = ClosedLoopResult(
        name=NAME, title="Closed-loop prescribed performance adaptive control",
        paper_figures="Figs 14-16", description=doc_body(__doc__), runs=runs, claims=claims,
        timing_mismatch=mismatch)
    result.notes = ["Timing check: the controller's own error output equals x(t_k) - x_d(t_k) "
                    "from the plant's row k to "
                    + ", ".join(f"{v:.1e} um ({k})" for k, v in mismatch.items()) + "."]
    keys = list(mismatch)
    result.figures = [Figure("closed_loop_error", lambda: _draw_error(result, keys)),
                      Figure("closed_loop_tracking", lambda: _draw_tracking(result, keys)),
                      Figure("closed_loop_current", lambda: _draw_current(result, keys))]
    return result


# the noisy identified-model trace is drawn below the smooth exact one (drawn last it
# covered the exact trace completely)
ZORDER = {"exact": 3, "identified": 2}


def _draw_error(result, keys, steady_from=40.0):
    fig, ax = subplots(len(keys), 2, figsize=(13, 3.6 * len(keys)), squeeze=False)
    for i, k in enumerate(keys):
        d = result.tracking(k)
        for j, lo in enumerate((0.0, steady_from)):
            m = d["time"] >= lo
            a = ax[i, j]
            a.plot(d["time"][m], d["e"][m], lw=0.7, label="error e = x - x_d")
            a.plot(d["time"][m], d["funnelUp"][m], "r--", lw=0.8,
                   label="funnel Mlow ρ(t),\nMup ρ(t)")
            a.plot(d["time"][m], d["funnelLow"][m], "r--", lw=0.8)
            if j == 0:
                a.set_ylim(-2.5, 2.5)
            else:
                a.axhline(PAPER_STEADY_ERROR, color="g", ls=":", lw=1,
                          label=f"paper's hardware\n±{PAPER_STEADY_ERROR} µm")
                a.axhline(-PAPER_STEADY_ERROR, color="g", ls=":", lw=1)
                ylim_including(a, d["e"][m], d["funnelUp"][m], d["funnelLow"][m],
                               [PAPER_STEADY_ERROR, -PAPER_STEADY_ERROR])
            a.set_xlabel("time t (s)")
            a.set_ylabel("tracking error (µm)")
            a.set_title(f"{VARIANTS[k]}: " + ("whole run" if j == 0 else
                                              f"from {steady_from:g} s"))
            legend_outside(a)
    fig.suptitle("Tracking error inside the prescribed funnel (cf. paper Fig. 14)")
    return fig


def _draw_tracking(result, keys):
    fig, ax = subplots(1, 2, figsize=(13, 4.5))
    for k in keys:
        d = result.tracking(k)
        late = d["time"] >= 5.0
        ax[0].plot(d["xd"][late], d["x"][late], lw=0.7, label=VARIANTS[k] + " (t ≥ 5 s)",
                   zorder=ZORDER[k])
        ax[1].plot(d["time"], d["x"], lw=0.7, label=f"x, {VARIANTS[k]}", zorder=ZORDER[k])
    d = result.tracking(keys[0])
    ax[1].plot(d["time"], d["xd"], "k--", lw=0.7, label="x_d = 5 sin t")
    ax[0].set_xlabel("reference x_d (µm)")
    ax[0].set_ylabel("displacement x (µm)")
    ax[0].set_title("x against x_d (cf. paper Fig. 15)")
    ax[1].set_xlim(0, 15)
    ax[1].set_xlabel("time t (s)")
    ax[1].set_ylabel("displacement (µm)")
    ax[1].set_title("first 15 s")
    for a in ax:
        legend_outside(a)
    return fig


def _draw_current(result, keys):
    fig, ax = subplots(figsize=(10, 4))
    for k in keys:
        d = result.tracking(k)
        line, = ax.plot(d["time"], d["v"], lw=0.6, label=VARIANTS[k], zorder=ZORDER[k])
        i = int(np.argmax(np.abs(d["v"])))
        ax.plot(d["time"][i], d["v"][i], "o", ms=5, mfc="none", color=line.get_color(),
                zorder=4, label=f"max |v| = {abs(d['v'][i]):.2f} A ({VARIANTS[k]})")
    ax.axhline(3, color="g", ls=":", lw=1, label="paper's hardware ≈ ±3 A")
    ax.axhline(-3, color="g", ls=":", lw=1)
    ax.set_xlim(-0.02 * d["time"][-1], None)  # the t = 0 spike off the axis spine
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("current v (A)")
    ax.set_title("Control current (cf. paper Fig. 16); the t = 0 spike is the first "
                 "command from x(0) = 1.8 µm")
    legend_outside(ax)
    return fig
