"""Named sets of start values for the closed loop, shipped with the package.

A preset fixes what a run of the two FMUs needs besides the hysteresis model: the
actuator's start values (its time constant ``tau``, ``x0``), the controller's
(``mode``, ``tauModel``), the communication step, the stop time, the master algorithm
and the reference x_d. Shipped presets (docs/presets.md):

``paper``
    tau = 0.1 s, step 1e-3 s, xd = 5 sin t um, 45 s: the paper's experiment.
``fast``
    tau = 1e-3 s, step 1e-4 s, tauModel = 1e-3 s, xd = 5 sin t um, 20 s.

Examples
--------
>>> from aspifmu import presets
>>> p = presets.load("fast")
>>> p.plant["tau"], p.controller["tauModel"], p.step
(0.001, 0.001, 0.0001)
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import Any, Dict, Mapping, Tuple

from ..reference import Reference, reference_from_dict

__all__ = ["Preset", "load", "names", "from_dict", "FORMAT", "VERSION"]

FORMAT = "aspifmu.Preset"
VERSION = 1
_ALGORITHMS = ("gauss-seidel", "jacobi")
_FIELDS = ("format", "version", "name", "description", "step", "stop_time", "algorithm",
           "reference", "plant", "controller")


@dataclass(frozen=True)
class Preset:
    """One named set of start values (read-only).

    Attributes
    ----------
    name, description : str
    plant : Mapping[str, float | int | bool]
        AspiActuator start values by variable name (e.g. ``tau``, ``x0``).
    controller : Mapping[str, float | int | bool]
        AspiController start values by variable name (e.g. ``mode``, ``tauModel``).
    step, stop_time : float
        Communication step and stop time, s.
    algorithm : str
        ``"gauss-seidel"`` (controller first) or ``"jacobi"``.
    reference : Sine or Steps
        x_d(t) and dx_d/dt (aspifmu.reference).
    """

    name: str
    description: str
    plant: Mapping[str, Any]
    controller: Mapping[str, Any]
    step: float
    stop_time: float
    algorithm: str
    reference: Reference

    def to_dict(self) -> Dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "name": self.name,
                "description": self.description, "step": self.step,
                "stop_time": self.stop_time, "algorithm": self.algorithm,
                "reference": self.reference.to_dict(), "plant": dict(self.plant),
                "controller": dict(self.controller)}


def _start_values(data: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected an object of start values by variable name")
    for key, value in data.items():
        if not isinstance(value, (bool, int, float)) or value != value or abs(value) == float("inf"):
            raise ValueError(f"{where}.{key}: expected a finite number or true/false, got {value!r}")
    return MappingProxyType(dict(data))


def _positive(data: Dict[str, Any], key: str) -> float:
    value = data.get(key)
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{key}: expected a number of seconds, got {value!r}") from None
    if not (out > 0.0 and out < float("inf")):
        raise ValueError(f"{key} = {out}: must be finite and > 0 (seconds)")
    return out


def from_dict(data: Dict[str, Any]) -> Preset:
    """A Preset from its JSON object; every field is checked by name (ValueError)."""
    if not isinstance(data, dict):
        raise ValueError(f"preset: expected a JSON object, got {type(data).__name__}")
    unknown = sorted(set(data) - set(_FIELDS))
    if unknown:
        raise ValueError(f"{unknown[0]}: unknown preset field (known: {', '.join(_FIELDS)})")
    if data.get("format", FORMAT) != FORMAT:
        raise ValueError(f"format = {data['format']!r}: not a preset (expected {FORMAT!r})")
    if data.get("version", VERSION) != VERSION:
        raise ValueError(f"version: preset version {data['version']} is not supported "
                         f"(this aspifmu reads version {VERSION})")
    missing = [k for k in ("name", "step", "stop_time", "reference") if k not in data]
    if missing:
        raise ValueError(f"{missing[0]}: missing from the preset")
    algorithm = data.get("algorithm", "gauss-seidel")
    if algorithm not in _ALGORITHMS:
        raise ValueError(f"algorithm = {algorithm!r}: must be one of {', '.join(_ALGORITHMS)}")
    step, stop = _positive(data, "step"), _positive(data, "stop_time")
    if step > stop:
        raise ValueError(f"step = {step:g} s: longer than stop_time = {stop:g} s")
    return Preset(name=str(data["name"]), description=str(data.get("description", "")),
                  plant=_start_values(data.get("plant", {}), "plant"),
                  controller=_start_values(data.get("controller", {}), "controller"),
                  step=step, stop_time=stop, algorithm=algorithm,
                  reference=reference_from_dict(data["reference"]))


def names() -> Tuple[str, ...]:
    """The shipped presets' names, sorted."""
    return tuple(sorted(p.name[:-5] for p in resources.files(__name__).iterdir()
                        if p.name.endswith(".json")))


def load(name: "str | os.PathLike") -> Preset:
    """The shipped preset ``name`` (see names()), or a preset JSON file by path.

    Raises ValueError naming the shipped presets when ``name`` is neither."""
    text = None
    if str(name) in names():
        text = resources.files(__name__).joinpath(f"{name}.json").read_text(encoding="utf-8")
    elif str(name).endswith(".json") or Path(name).is_file():
        text = Path(name).read_text(encoding="utf-8")
    else:
        raise ValueError(f"preset {str(name)!r}: no such preset (shipped: {', '.join(names())}; "
                         "or give the path of a preset JSON file)")
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"preset {str(name)!r}: not valid JSON ({exc})") from None
    return from_dict(data)
