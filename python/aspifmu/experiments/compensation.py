"""Open-loop inverse compensation (paper Fig. 13).

AspiController in mode 0 (compensator only: v = Pi^-1[xd] by the exact per-step inverse of
its model) drives AspiActuator (the paper's identified model as the true actuator):
``controller.v -> plant.v``, xd = B1 sin 2 pi t for B1 = 2, 5, 10 um, two periods, step
1e-3 s. The compensation error is u - u_d with u the actuator's hysteresis output and u_d
the target the controller inverted (its ``ud`` output), paired by
``compensation_error(result, algorithm)``. The measured displacement x lags u by the
actuator's first-order dynamics (tau = 0.1 s), which is why x against xd is an ellipse even
when u = u_d exactly.

Two controller models: "exact" (the controller's model is the actuator's: the paper's
simulation, "exactly linear", residual at rounding level) and "identified" (the model of
the identification experiment: a small residual loop, as on the paper's hardware).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import start_values
from .._deprecation import renamed_keyword
from ..cosim import simulate
from ..run import PAPER
from ._common import ACTUATOR, CONTROLLER, actuator_start, open_system
from ._plot import legend_outside, subplots
from .result import Claim, ExperimentResult, Figure, Kind, Run, doc_body

__all__ = ["run", "compensate", "compensation_error", "CompensationResult", "AMPLITUDES"]

NAME = "compensation"
AMPLITUDES = (2.0, 5.0, 10.0)
EXACT_TOLERANCE = 1e-9  # um
MODELS = ("exact", "identified")


@dataclass(kw_only=True)
class CompensationResult(ExperimentResult):
    """residuals: (model label, B1) -> max |u - u_d| in um."""

    residuals: dict


def compensation_error(result, algorithm="gauss-seidel"):
    """u - u_d of a co-simulation result with ``controller.v -> plant.v``, each u = Pi[v]
    paired with the u_d that v was computed from.

    Row k+1 of the controller holds sample t_k's u_d and v. Gauss-Seidel (controller
    first): the plant holds that v over [t_k, t_k+1), so its u is in row k+1 too. Jacobi:
    the plant holds the previous sample's v, so the matching u is one row later."""
    if algorithm not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"algorithm = {algorithm!r}: use 'gauss-seidel' or 'jacobi'")
    lag = 1 if algorithm == "jacobi" else 0
    n = len(result)
    return result["plant.u"][1 + lag:] - result["controller.ud"][1:n - lag]


@renamed_keyword("model", "controller_params")
def compensate(fmus, amplitude, controller_params=None, step=PAPER.step, periods=2.0,
               frequency=1.0, progress=None):
    """One open-loop run; controller_params=None (``model=`` is its deprecated spelling):
    the controller keeps its default model, the actuator's. Returns the cosim result."""
    ctrl = {"mode": 0}
    if controller_params is not None:
        ctrl.update(start_values(controller_params))
    w = 2 * np.pi * frequency
    instances = [("controller", CONTROLLER, ctrl), ("plant", ACTUATOR, actuator_start())]
    with open_system(fmus, instances) as system:
        system.connect("controller.v", "plant.v")
        system.set_input("controller.xd", lambda t: amplitude * np.sin(w * t))
        system.set_input("controller.dxd", lambda t: amplitude * w * np.cos(w * t))
        return simulate(system, periods / frequency, step, progress=progress,
                        outputs=["controller.ud", "controller.v", "controller.inverseResidual",
                                 "plant.u", "plant.x"])


def run(fmus, *, identification=None, amplitudes=AMPLITUDES, step=PAPER.step, progress=None):
    """``identification``: the identification experiment's result, whose model is the
    second variant's (skipped when None)."""
    identified = None if identification is None else identification.identified
    runs, claims, residuals = [], [], {}
    variants = [("exact", None)] + ([("identified", identified)] if identified is not None
                                    else [])
    for label, controller_params in variants:
        for b1 in amplitudes:
            res = compensate(fmus, b1, controller_params=controller_params, step=step,
                             progress=progress)
            r = float(np.max(np.abs(compensation_error(res))))
            residuals[(label, float(b1))] = r
            runs.append(Run(f"{label}_B1_{b1:g}", f"B1 = {b1:g} µm",
                            {"model": label, "B1": float(b1)}, res))
            if label == "exact":
                claims.append(Claim(f"max |u - u_d|, exact model, B1 = {b1:g} um",
                                    "exactly linear (simulation)", f"{r:.1e} um", Kind.PAPER,
                                    bool(r <= EXACT_TOLERANCE), "Fig. 13", "compensation"))
        if label == "identified":
            rel = ", ".join(f"{100 * residuals[(label, float(b))] / b:.2g} %"
                            for b in amplitudes)
            claims.append(Claim("max |u - u_d| / B1, identified model, "
                                f"B1 = {', '.join(f'{b:g}' for b in amplitudes)} um",
                                "a small residual loop", rel, Kind.HARDWARE, None, "Fig. 13",
                                "compensation_error"))
    result = CompensationResult(name=NAME, title="Open-loop inverse compensation",
                                paper_figures="Fig. 13", description=doc_body(__doc__),
                                runs=runs, claims=claims, residuals=residuals)
    result.figures = [Figure("compensation", lambda: _draw_compensation(result))]
    if identified is not None:
        result.figures.append(Figure("compensation_error", lambda: _draw_error(result)))
    return result


def _draw_compensation(result):
    labels = [m for m in MODELS if result.runs_where(model=m)]
    fig, ax = subplots(len(labels), 2, figsize=(12, 4.8 * len(labels)), squeeze=False)
    for i, label in enumerate(labels):
        runs = sorted(result.runs_where(model=label), key=lambda r: -r.parameters["B1"])
        for n, r in enumerate(runs):  # largest first, so all stay visible
            d = r.result[1:]
            ax[i, 0].plot(d["controller.ud"], d["plant.x"], lw=2.0 - 0.5 * n, label=r.label)
            ax[i, 1].plot(d["controller.ud"], d["plant.u"], lw=3.0 - 1.0 * n, label=r.label)
        ax[i, 0].set_xlabel("reference x_d (µm)")
        ax[i, 0].set_ylabel("measured displacement x (µm)")
        ax[i, 0].set_title(f"{label} model: x against x_d (paper Fig. 13)")
        ax[i, 1].set_xlabel("desired output u_d (µm)")
        ax[i, 1].set_ylabel("actuator output u (µm)")
        ax[i, 1].set_title(f"{label} model: u against u_d")
        for a in ax[i]:
            legend_outside(a)
    fig.suptitle("Open-loop inverse compensation, x_d = u_d = B1 sin 2πt (cf. paper Fig. 13)")
    return fig


def _draw_error(result):
    fig, ax = subplots(figsize=(9, 4))
    for r in result.runs_where(model="identified"):
        ax.plot(r.result["time"][1:], compensation_error(r.result), lw=0.8, label=r.label)
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("u - u_d (µm)")
    ax.set_title("Compensation error with the identified model")
    legend_outside(ax)
    return fig
