"""ASPI model parameters (docs/model.md §2): validation, JSON, FMU start values.

The mathematical checks (signs, ordering, finiteness, p0 > 0, c > 0, R1 > 0) are the C
core's aspi_params_check, the same function the FMUs call, so there is one
implementation; this module adds only the shape checks the C struct cannot see.
"""
from __future__ import annotations

import dataclasses
import json
import os
from dataclasses import dataclass, field
from typing import Any, Dict

import numpy as np

from . import _core

MAX_PLAY: int = _core.MAX_PLAY
MAX_SHIFT: int = _core.MAX_SHIFT

_ARRAY_FIELDS = ("p", "r", "q", "c")
_SCALAR_FIELDS = ("p0", "g1", "g2", "R1")
_FIELD_ORDER = ("p0", "p", "r", "q", "c", "g1", "g2", "R1")
JSON_FORMAT = "aspifmu.AspiParameters"
JSON_VERSION = 1


def _as_vector(value: Any, name: str) -> np.ndarray:
    if value is None:
        raise ValueError(f"{name}: expected a sequence of numbers, got None")
    if np.iscomplexobj(value):  # np.array(..., float64) would drop the imaginary part
        raise ValueError(f"{name}: expected real numbers, got complex values")
    try:
        a = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected a sequence of numbers ({exc})") from None
    if a.ndim > 1:
        raise ValueError(f"{name}: expected a 1-D sequence of numbers, got shape {a.shape}")
    a = a.reshape(-1)
    a.setflags(write=False)
    return a


def _as_scalar(value: Any, name: str) -> float:
    try:
        return float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name}: expected a number, got {value!r}") from None


@dataclass(frozen=True, eq=False)
class AspiParameters:
    """One ASPI hysteresis model, validated on construction (ValueError naming the field).

    p0: weight of the linear term F_0[v] = v (um/A, > 0); p, r: play weights (>= 0) and
    thresholds (A, >= 0, non-decreasing), at most 16; q, c: shift weights (>= 0) and
    slopes (> 0; c > 1 is a left shift), at most 8; g1, g2 (>= 0): g(v) = -g1 v^2 + g2;
    R1 (> 0): saturation bound of H. Arrays are read-only float64 copies; use
    dataclasses.replace() to derive a changed (and re-validated) model.
    """

    p0: float
    p: np.ndarray
    r: np.ndarray
    q: np.ndarray = field(default_factory=lambda: np.zeros(0))
    c: np.ndarray = field(default_factory=lambda: np.zeros(0))
    g1: float = 0.0
    g2: float = 0.0
    R1: float = 100.0

    def __post_init__(self):
        for name in _SCALAR_FIELDS:
            object.__setattr__(self, name, _as_scalar(getattr(self, name), name))
        for name in _ARRAY_FIELDS:
            object.__setattr__(self, name, _as_vector(getattr(self, name), name))
        if self.r.size != self.p.size:
            raise ValueError(f"r: {self.r.size} thresholds for {self.p.size} play weights p "
                             "(give one threshold per play weight)")
        if self.c.size != self.q.size:
            raise ValueError(f"c: {self.c.size} slopes for {self.q.size} shift weights q "
                             "(give one slope per shift weight)")
        if self.p.size > MAX_PLAY:
            raise ValueError(f"p: {self.p.size} play operators exceed the capacity of {MAX_PLAY}")
        if self.q.size > MAX_SHIFT:
            raise ValueError(f"q: {self.q.size} shift operators exceed the capacity of {MAX_SHIFT}")
        msg = self.core().check()
        if msg is not None:
            raise ValueError(f"invalid ASPI parameters: {msg}")

    # -- views -------------------------------------------------------------------------
    @property
    def n_play(self) -> int:
        return int(self.p.size)

    @property
    def n_shift(self) -> int:
        return int(self.q.size)

    def core(self) -> "_core.AspiParamsStruct":
        """The C struct view used by the extension functions."""
        return _core.AspiParamsStruct(self.p0, self.p, self.r, self.q, self.c, self.g1, self.g2, self.R1)

    def to_dict(self) -> Dict[str, Any]:
        """Plain-Python dict (lists for the arrays) of the eight fields."""
        out: Dict[str, Any] = {}
        for name in _FIELD_ORDER:
            value = getattr(self, name)
            out[name] = value.tolist() if isinstance(value, np.ndarray) else float(value)
        return out

    @classmethod
    def from_dict(cls, data: Dict[str, Any]) -> "AspiParameters":
        if not isinstance(data, dict):
            raise ValueError(f"expected a JSON object of parameters, got {type(data).__name__}")
        missing = [name for name in ("p0", "p", "r") if name not in data]
        if missing:
            raise ValueError(f"{missing[0]}: missing from the parameter data "
                             f"(needed: p0, p, r; optional: q, c, g1, g2, R1)")
        unknown = sorted(set(data) - set(_FIELD_ORDER) - {"format", "version"})
        if unknown:
            raise ValueError(f"{unknown[0]}: unknown parameter field (known: {', '.join(_FIELD_ORDER)})")
        return cls(**{name: data[name] for name in _FIELD_ORDER if name in data})

    def to_json(self, indent: int = 2) -> str:
        payload = {"format": JSON_FORMAT, "version": JSON_VERSION, **self.to_dict()}
        return json.dumps(payload, indent=indent)

    @classmethod
    def from_json(cls, text: str) -> "AspiParameters":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"parameter JSON is not valid JSON: {exc}") from None
        if isinstance(data, dict) and data.get("version", JSON_VERSION) != JSON_VERSION:
            raise ValueError(f"version: parameter file version {data['version']} is not "
                             f"supported (this aspifmu reads version {JSON_VERSION})")
        return cls.from_dict(data)

    def save(self, path: "str | os.PathLike") -> None:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(self.to_json() + "\n")

    @classmethod
    def load(cls, path: "str | os.PathLike") -> "AspiParameters":
        with open(path, encoding="utf-8") as fh:
            return cls.from_json(fh.read())

    def replace(self, **changes: Any) -> "AspiParameters":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    # -- comparison ----------------------------------------------------------------------
    def __eq__(self, other: object) -> bool:
        if not isinstance(other, AspiParameters):
            return NotImplemented
        return all(np.array_equal(getattr(self, n), getattr(other, n)) for n in _FIELD_ORDER)

    __hash__ = None  # type: ignore[assignment]  (mutable-looking arrays: not hashable)

    def __repr__(self) -> str:
        body = ", ".join(f"{n}={getattr(self, n).tolist() if n in _ARRAY_FIELDS else getattr(self, n)!r}"
                         for n in _FIELD_ORDER)
        return f"AspiParameters({body})"


def paper_parameters() -> AspiParameters:
    """The identified actuator of Sec. 6.2 (docs/model.md §2), from the C core's
    aspi_params_paper(), the same defaults the FMUs start from."""
    return AspiParameters(**_core.AspiParamsStruct.paper().fields())


def start_values(params: AspiParameters) -> Dict[str, Any]:
    """FMU start values for the hysteresis parameters of either FMU (AspiActuator's plant
    model or AspiController's estimated model): {"p0", "p[i]", "r[i]", "nPlay", "q[j]",
    "c[j]", "nShift", "g1", "g2", "R1"}; arrays 1-based, only the entries in use."""
    if not isinstance(params, AspiParameters):
        raise ValueError(f"start_values: expected AspiParameters, got {type(params).__name__}")
    out: Dict[str, Any] = {"p0": float(params.p0)}
    for i, (p, r) in enumerate(zip(params.p, params.r, strict=False), start=1):
        out[f"p[{i}]"] = float(p)
        out[f"r[{i}]"] = float(r)
    out["nPlay"] = params.n_play
    for j, (q, c) in enumerate(zip(params.q, params.c, strict=False), start=1):
        out[f"q[{j}]"] = float(q)
        out[f"c[{j}]"] = float(c)
    out["nShift"] = params.n_shift
    out["g1"] = float(params.g1)
    out["g2"] = float(params.g2)
    out["R1"] = float(params.R1)
    return out
