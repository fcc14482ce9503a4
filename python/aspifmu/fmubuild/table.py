"""The model's variable table, read from a compiled library through ctypes."""
from __future__ import annotations

import ctypes
import dataclasses
import os
import re

from .units import unit_definition

__all__ = ["ModelInfo", "Variable", "read_model"]

_TYPES = {0: "Real", 1: "Integer", 2: "Boolean"}
_CAUSALITIES = {0: "parameter", 1: "input", 2: "output", 3: "local"}
_VARIABILITIES = {0: "fixed", 1: "tunable", 2: "discrete", 3: "continuous"}


@dataclasses.dataclass(frozen=True)
class Variable:
    """One row of the table (``ModelVariable`` in ``model.h``)."""

    name: str
    type: str          # "Real", "Integer", "Boolean"
    vr: int
    causality: str     # "parameter", "input", "output", "local"
    variability: str   # "fixed", "tunable", "discrete", "continuous"
    start: float | int | bool
    unit: str
    description: str
    offset: int


@dataclasses.dataclass(frozen=True)
class ModelInfo:
    """The model interface (``ModelInterface`` in ``model.h``) without its functions."""

    identifier: str
    guid: str
    description: str
    data_size: int
    state_version: int
    variables: tuple[Variable, ...]
    default_step: float
    default_stop: float

    def variable(self, name: str) -> Variable:
        """The variable called ``name``; KeyError if there is none."""
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(f"{self.identifier} has no variable {name!r}")


class _CModelVariable(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char_p), ("type", ctypes.c_int), ("vr", ctypes.c_uint),
                ("causality", ctypes.c_int), ("variability", ctypes.c_int), ("start", ctypes.c_double),
                ("unit", ctypes.c_char_p), ("description", ctypes.c_char_p), ("offset", ctypes.c_size_t)]


class _CModelInterface(ctypes.Structure):
    _fields_ = [("identifier", ctypes.c_char_p), ("guid", ctypes.c_char_p), ("description", ctypes.c_char_p),
                ("data_size", ctypes.c_size_t), ("state_version", ctypes.c_uint),
                ("variables", ctypes.POINTER(_CModelVariable)), ("n_variables", ctypes.c_size_t),
                ("default_step", ctypes.c_double), ("default_stop", ctypes.c_double),
                ("reset", ctypes.c_void_p), ("initialize", ctypes.c_void_p), ("do_step", ctypes.c_void_p)]


def _text(b: bytes | None) -> str:
    return "" if b is None else b.decode("utf-8")


def read_model(library: str | os.PathLike) -> ModelInfo:
    """Reads the model interface (identifier, GUID, variable table) of a compiled library
    through its ``aspifmu_model()``.

    Raises
    ------
    RuntimeError
        If the table is inconsistent (see the checks in this module).
    """
    library = str(library)
    lib = ctypes.CDLL(library)
    try:
        fn = lib.aspifmu_model
        fn.restype = ctypes.POINTER(_CModelInterface)
        ptr = fn()
        if not ptr:
            raise RuntimeError(f"{library}: aspifmu_model() returned NULL")
        m = ptr.contents
        variables = []
        for i in range(m.n_variables):
            cv = m.variables[i]
            if cv.type not in _TYPES or cv.causality not in _CAUSALITIES or cv.variability not in _VARIABILITIES:
                raise RuntimeError(f"{library}: variable {i} has an invalid type/causality/variability")
            typ = _TYPES[cv.type]
            start: float | int | bool = cv.start
            if typ == "Integer":
                start = int(cv.start)
            elif typ == "Boolean":
                start = cv.start != 0.0
            variables.append(Variable(_text(cv.name), typ, int(cv.vr), _CAUSALITIES[cv.causality],
                                      _VARIABILITIES[cv.variability], start, _text(cv.unit),
                                      _text(cv.description), int(cv.offset)))
        info = ModelInfo(_text(m.identifier), _text(m.guid), _text(m.description), int(m.data_size),
                         int(m.state_version), tuple(variables), float(m.default_step), float(m.default_stop))
    finally:
        handle = lib._handle
        del lib
        try:
            import _ctypes

            _ctypes.dlclose(handle)
        except Exception:  # pragma: no cover - unloading is only a courtesy
            pass
    _check_model(info)
    return info


def _check_model(info: ModelInfo) -> None:
    """Consistency of the table (the glue checks the same at fmi2Instantiate)."""
    where = info.identifier or "model"
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", info.identifier):
        raise RuntimeError(f"{where}: modelIdentifier {info.identifier!r} is not a C identifier")
    if not re.fullmatch(r"\{[0-9a-fA-F-]{36}\}", info.guid):
        raise RuntimeError(f"{where}: GUID {info.guid!r} is not of the form {{8-4-4-4-12 hex digits}}")
    names: set[str] = set()
    refs: set[tuple[str, int]] = set()
    for v in info.variables:
        if v.name in names:
            raise RuntimeError(f"{where}: variable name {v.name} appears twice")
        if (v.type, v.vr) in refs:
            raise RuntimeError(f"{where}: {v.type} value reference {v.vr} of {v.name} is used twice")
        names.add(v.name)
        refs.add((v.type, v.vr))
        size = 8 if v.type == "Real" else 4
        if v.offset + size > info.data_size:
            raise RuntimeError(f"{where}: variable {v.name} lies outside the model data")
        if v.type != "Real" and v.variability == "continuous":
            raise RuntimeError(f"{where}: {v.type} variable {v.name} cannot be continuous")
        if v.causality == "parameter" and v.variability not in ("fixed", "tunable"):
            raise RuntimeError(f"{where}: parameter {v.name} must be fixed or tunable")
        if v.causality in ("input", "output", "local") and v.variability in ("fixed", "tunable"):
            raise RuntimeError(f"{where}: {v.causality} {v.name} must be discrete or continuous")
        unit_definition(v.unit)  # raises for units it cannot express
