"""Reference signals x_d(t) and their derivatives for the closed loop.

A reference is a small frozen object with vectorised ``xd(t)`` and ``dxd(t)`` (um and
um/s) and a plain-dict form for JSON (presets, parameter files): ``{"kind": "sine", ...}``
or ``{"kind": "steps", ...}``. ``reference_from_dict`` reads that form back and names the
field to fix when something is wrong.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Tuple, Union

import numpy as np

from .run import PAPER

__all__ = ["Sine", "Steps", "Reference", "reference_from_dict"]


def _number(data: Dict[str, Any], key: str, default: Any = None) -> float:
    value = data.get(key, default)
    try:
        out = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"reference.{key}: expected a number, got {value!r}") from None
    if not np.isfinite(out):
        raise ValueError(f"reference.{key} = {out}: must be finite")
    return out


@dataclass(frozen=True)
class Sine:
    """x_d(t) = amplitude sin(omega t), dx_d/dt = amplitude omega cos(omega t).

    Parameters
    ----------
    amplitude : float
        um.
    omega : float
        Angular frequency in rad/s (the paper's reference 5 sin t: omega = 1).
    """

    amplitude: float = PAPER.amplitude
    omega: float = PAPER.omega

    def xd(self, t):
        return self.amplitude * np.sin(self.omega * np.asarray(t, dtype=float))

    def dxd(self, t):
        return self.amplitude * self.omega * np.cos(self.omega * np.asarray(t, dtype=float))

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "sine", "amplitude": self.amplitude, "omega": self.omega}


@dataclass(frozen=True)
class Steps:
    """Piecewise-constant x_d: ``initial`` before ``times[0]``, then ``levels[i]`` from
    ``times[i]`` on; dx_d/dt = 0 (the jumps are not differentiated).

    Parameters
    ----------
    times : tuple of float
        Switching times in s, strictly increasing.
    levels : tuple of float
        um, one per switching time.
    initial : float
        um, the level before the first switch.
    """

    times: Tuple[float, ...]
    levels: Tuple[float, ...]
    initial: float = 0.0

    def __post_init__(self):
        try:
            times = tuple(float(t) for t in self.times)
            levels = tuple(float(x) for x in self.levels)
        except (TypeError, ValueError):
            raise ValueError("reference.times, reference.levels: expected lists of numbers "
                             f"(s and um), got {self.times!r}, {self.levels!r}") from None
        if len(times) != len(levels):
            raise ValueError(f"reference.levels: {len(levels)} levels for {len(times)} times "
                             "(give one level per switching time)")
        if not all(np.isfinite(times + levels)) or np.any(np.diff(times) <= 0):
            raise ValueError("reference.times: must be finite and strictly increasing")
        object.__setattr__(self, "times", times)
        object.__setattr__(self, "levels", levels)
        object.__setattr__(self, "initial", float(self.initial))

    def xd(self, t):
        t = np.asarray(t, dtype=float)
        values = np.array((self.initial,) + self.levels)
        return values[np.searchsorted(np.array(self.times), t, side="right")]

    def dxd(self, t):
        return np.zeros_like(np.asarray(t, dtype=float))

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "steps", "initial": self.initial, "times": list(self.times),
                "levels": list(self.levels)}


Reference = Union[Sine, Steps]
_KINDS = {"sine": (Sine, ("amplitude", "omega")), "steps": (Steps, ("times", "levels", "initial"))}


def reference_from_dict(data: Dict[str, Any]) -> Reference:
    """The reference described by ``data`` (the ``to_dict`` form); ValueError naming the
    field otherwise."""
    if not isinstance(data, dict):
        raise ValueError(f"reference: expected an object with a 'kind', got {data!r}")
    kind = data.get("kind")
    if kind not in _KINDS:
        raise ValueError(f"reference.kind = {kind!r}: known kinds are {', '.join(_KINDS)}")
    cls, fields = _KINDS[kind]
    unknown = sorted(set(data) - set(fields) - {"kind"})
    if unknown:
        raise ValueError(f"reference.{unknown[0]}: unknown field for kind {kind!r} "
                         f"(known: {', '.join(fields)})")
    if cls is Sine:
        return Sine(amplitude=_number(data, "amplitude", 5.0), omega=_number(data, "omega", 1.0))
    for key in ("times", "levels"):
        if not isinstance(data.get(key), (list, tuple)):
            raise ValueError(f"reference.{key}: expected a list of numbers")
    return Steps(times=tuple(data["times"]), levels=tuple(data["levels"]),
                 initial=_number(data, "initial", 0.0))
