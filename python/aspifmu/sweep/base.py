"""The base configuration of a sweep: a named preset or a parameter file.

``base_config(preset="paper")`` returns the run configuration (the dict described in
``aspifmu.sweep.factors``) of the paper's closed loop: the identified actuator of
docs/model.md §2 in both the actuator and the controller's model, tau = 0.1 s,
x(0) = 1.8 um, xd = 5 sin t, prescribed performance control (mode 1) with the FMU's
default gains, step 1e-3 s, Gauss-Seidel with the controller first. ``preset="fast"``
is the same loop at tau = 1e-3 s with the controller's tauModel = tau and h = 1e-4 s.
``params=PATH`` starts from an ASPI parameter file (``aspifmu.AspiParameters.load``):
that model in the actuator and in the controller, otherwise the paper's loop.
"""

from __future__ import annotations

import copy
import math
from typing import Any, Dict, Optional

__all__ = ["PRESETS", "base_config"]

_PAPER = {
    "plant": {"tau": 0.1, "x0": 1.8, "sensorResolution": 0.0, "noiseStd": 0.0, "seed": 1},
    "controller": {"mode": 1, "x": 1.8, "vMin": -6.0, "vMax": 6.0},
    "reference": {"amplitude": 5.0, "frequency": 1.0 / (2.0 * math.pi)},
    "stop_time": 45.0,
    "step": 1e-3,
    "algorithm": "gauss-seidel",
}

PRESETS = ("paper", "fast")


def _model_dict(params) -> Dict[str, Any]:
    return params.to_dict()


def base_config(preset: Optional[str] = None, params: Optional[str] = None) -> Dict[str, Any]:
    """The run configuration of a preset (default "paper") or a parameter file."""
    from ..params import AspiParameters, paper_parameters

    if preset is not None and params is not None:
        raise ValueError("[base]: give either preset or params, not both")
    config = copy.deepcopy(_PAPER)
    if params is not None:
        model = AspiParameters.load(params)
    else:
        preset = "paper" if preset is None else preset
        if preset not in PRESETS:
            raise ValueError(f"[base] preset = {preset!r}: unknown preset (known: "
                             f"{', '.join(PRESETS)})")
        model = paper_parameters()
        if preset == "fast":
            config["plant"]["tau"] = 1e-3
            config["controller"]["tauModel"] = 1e-3
            config["step"] = 1e-4
    config["plant"]["model"] = _model_dict(model)
    config["controller"]["model"] = _model_dict(model)
    return config
