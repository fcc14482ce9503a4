"""Open-loop inverse compensation (paper Fig. 13).

AspiController in mode 0 (compensator only: v = Pi^-1[xd] by the exact per-step inverse of
its model) drives AspiActuator (the paper's identified model as the true actuator):
``controller.v -> plant.v``, xd = B1 sin 2 pi t for B1 = 2, 5, 10 um, two periods, step
1e-3 s. The compensation error is u - u_d with u the actuator's hysteresis output and u_d
the target the controller inverted (its ``ud`` output), both from the same row of the
result (row k+1 holds the controller's u_d of sample t_k and the actuator's u = Pi[v_k]
held over [t_k, t_k+1)).

Two controller models: "exact" (the controller's model is the actuator's: the paper's
simulation, "exactly linear", residual at rounding level) and "identified" (the model of
the identification experiment: a small residual loop, as on the paper's hardware).
"""

from __future__ import annotations

import numpy as np

from .. import start_values
from ..cosim import simulate
from ._common import ACTUATOR, CONTROLLER, ExperimentResult, Row, actuator_start, open_system

NAME = "compensation"
AMPLITUDES = (2.0, 5.0, 10.0)
EXACT_TOLERANCE = 1e-9  # um


def compensate(fmus, amplitude, model=None, step=1e-3, periods=2.0, frequency=1.0,
               progress=None):
    """One open-loop run; model=None: the controller keeps its default (= the actuator's)
    model. Returns the cosim result."""
    ctrl = {"mode": 0}
    if model is not None:
        ctrl.update(start_values(model))
    w = 2 * np.pi * frequency
    instances = [("controller", CONTROLLER, ctrl), ("plant", ACTUATOR, actuator_start())]
    with open_system(fmus, instances) as system:
        system.connect("controller.v", "plant.v")
        system.set_input("controller.xd", lambda t: amplitude * np.sin(w * t))
        system.set_input("controller.dxd", lambda t: amplitude * w * np.cos(w * t))
        return simulate(system, periods / frequency, step, progress=progress,
                        outputs=["controller.ud", "controller.v", "controller.inverseResidual",
                                 "plant.u", "plant.x"])


def run(fmus, identified=None, amplitudes=AMPLITUDES, step=1e-3, progress=None):
    """``identified``: AspiParameters for the second variant (skipped when None)."""
    rows, data, residuals = [], {}, {}
    variants = [("exact", None)] + ([("identified", identified)] if identified is not None
                                    else [])
    for label, model in variants:
        for b1 in amplitudes:
            res = compensate(fmus, b1, model=model, step=step, progress=progress)
            err = res["plant.u"] - res["controller.ud"]
            r = float(np.max(np.abs(err)))
            residuals[(label, b1)] = r
            data[f"{label}_B1={b1:g}"] = res
            if label == "exact":
                rows.append(Row(NAME, f"max |u - u_d|, exact model, B1 = {b1:g} um",
                                "exactly linear (simulation)", f"{r:.1e} um",
                                bool(r <= EXACT_TOLERANCE), "Fig. 13", "compensation.png"))
        if label == "identified":
            rel = ", ".join(f"{100 * residuals[(label, b)] / b:.2g} %" for b in amplitudes)
            rows.append(Row(NAME, "max |u - u_d| / B1, identified model, "
                            f"B1 = {', '.join(f'{b:g}' for b in amplitudes)} um",
                            "hardware: a small residual loop", rel, None, "Fig. 13",
                            "compensation_error.png"))
    return ExperimentResult(NAME, "Open-loop inverse compensation", rows, data,
                            {"residuals": residuals})


__all__ = ["run", "compensate", "AMPLITUDES"]
