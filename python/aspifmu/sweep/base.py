"""The base configuration of a sweep: a named preset, optionally with a parameter file.

``base_config(preset="paper")`` returns the run configuration (the dict described in
``aspifmu.sweep.factors``) of a preset of ``aspifmu.presets`` (docs/presets.md): its
actuator and controller start values, step, stop time, algorithm and (sine) reference,
with the identified actuator of docs/model.md §2 in the actuator and the controller's
model, an ideal sensor, current limits ±6 A and the controller's first sample x = x0.
``params=PATH`` takes the actuator from a parameter file (``aspifmu identify --out``,
``aspifmu.paramfile.ActuatorParameters``): its model in both FMUs, its tau as the
actuator's tau and the controller's tauModel, its current limits and default step.
"""

from __future__ import annotations

import math
from typing import Any, Dict, Optional

__all__ = ["base_config"]

from ..run import PAPER


def base_config(preset: Optional[str] = None, params: Optional[str] = None) -> Dict[str, Any]:
    """The run configuration of a preset (default "paper"), optionally with the actuator
    of a parameter file."""
    from .. import presets
    from ..params import paper_parameters

    p = presets.load("paper" if preset is None else preset)
    ref = p.reference.to_dict()
    if ref.get("kind") != "sine":
        raise ValueError(f"[base] preset = {p.name!r}: its reference is {ref.get('kind')!r}; "
                         "sweeps run sine references (amplitude, frequency)")
    plant = {"tau": PAPER.tau, "x0": 0.0, "sensorResolution": 0.0, "noiseStd": 0.0, "seed": 1,
             **p.plant}
    controller = {"mode": 1, "vMin": PAPER.v_min, "vMax": PAPER.v_max, **p.controller,
                  "x": plant["x0"]}  # the controller's first sample sees x(t0)
    config = {"plant": plant, "controller": controller,
              "reference": {"amplitude": float(ref["amplitude"]),
                            "frequency": float(ref["omega"]) / (2.0 * math.pi)},
              "stop_time": p.stop_time, "step": p.step, "algorithm": p.algorithm}
    model = paper_parameters()
    if params is not None:
        from ..paramfile import ActuatorParameters

        actuator = ActuatorParameters.load(params)
        model = actuator.aspi
        if actuator.tau is not None:
            plant["tau"] = controller["tauModel"] = actuator.tau
        controller["vMin"], controller["vMax"] = actuator.current_limits()
        config["step"] = actuator.default_step()
    plant["model"] = model.to_dict()
    controller["model"] = model.to_dict()
    return config
