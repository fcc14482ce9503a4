"""The model's variable table, read through ctypes from a table-reader library.

The FMU binaries export the fmi2 functions only, so the build compiles each model a
second time for the host, with ``table_reader.c``, into a library that is never shipped
(`build_table_reader`). Its ``aspifmu_table_abi_version()`` and struct sizes are checked
against the ctypes mirror below before the table is read.
"""
from __future__ import annotations

import contextlib
import ctypes
import dataclasses
import os
import re
import tempfile
from pathlib import Path

from .compiler import host_system, native_compiler
from .sources import c_sources, fmu_src_dir, include_dirs
from .units import unit_definition

__all__ = ["TABLE_ABI_VERSION", "ModelInfo", "Variable", "build_table_reader", "model_table",
           "open_table", "read_model"]

# ASPIFMU_MODEL_ABI_VERSION of model.h that _CModelVariable and _CModelInterface mirror
TABLE_ABI_VERSION = 1
_READER_SOURCE = Path(__file__).with_name("table_reader.c")
_LIBRARY_SUFFIX = {"linux": ".so", "macos": ".dylib", "windows": ".dll"}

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
                ("reset", ctypes.c_void_p), ("initialize", ctypes.c_void_p), ("do_step", ctypes.c_void_p),
                ("validate_state", ctypes.c_void_p)]


def _text(b: bytes | None) -> str:
    return "" if b is None else b.decode("utf-8")


@contextlib.contextmanager
def open_table(library: str | os.PathLike):
    """Loads a table-reader library and yields ``(lib, interface)``: the ctypes library
    and its ``ModelInterface``, valid until the block ends (the library is unloaded).

    Raises
    ------
    RuntimeError
        If the library is not a table reader or its ABI differs from this reader's.
    """
    library = str(library)
    lib = ctypes.CDLL(library)
    try:
        try:
            version_fn, size_fn, table_fn = (lib.aspifmu_table_abi_version, lib.aspifmu_table_struct_size,
                                             lib.aspifmu_table)
        except AttributeError:
            raise RuntimeError(f"{library} is not a table-reader library (no aspifmu_table_abi_version); "
                               "FMU binaries do not export the table, use build_table_reader") from None
        version_fn.restype = ctypes.c_uint
        size_fn.restype, size_fn.argtypes = ctypes.c_size_t, [ctypes.c_int]
        table_fn.restype = ctypes.POINTER(_CModelInterface)
        version = int(version_fn())
        sizes = (int(size_fn(0)), int(size_fn(1)))
        expected = (ctypes.sizeof(_CModelVariable), ctypes.sizeof(_CModelInterface))
        if version != TABLE_ABI_VERSION or sizes != expected:
            raise RuntimeError(
                f"{library}: model.h's ASPIFMU_MODEL_ABI_VERSION is {version} (struct sizes {sizes}), "
                f"this reader mirrors version {TABLE_ABI_VERSION} (sizes {expected}): update "
                f"_CModelVariable/_CModelInterface and TABLE_ABI_VERSION in {__file__} to model.h")
        ptr = table_fn()
        if not ptr:
            raise RuntimeError(f"{library}: aspifmu_model() returned NULL")
        yield lib, ptr.contents
    finally:
        handle = lib._handle
        del lib
        try:
            import _ctypes

            _ctypes.dlclose(handle)
        except Exception:  # pragma: no cover - unloading is only a courtesy (no dlclose on Windows)
            pass


def read_model(library: str | os.PathLike) -> ModelInfo:
    """Reads the model interface (identifier, GUID, variable table) of a table-reader
    library (`build_table_reader`).

    Raises
    ------
    RuntimeError
        If the ABI differs or the table is inconsistent (see the checks in this module).
    """
    with open_table(library) as (_lib, m):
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
    _check_model(info)
    return info


def build_table_reader(src: Path, model_id: str, out_dir: Path) -> Path:
    """Compiles the model with ``table_reader.c`` for the host into ``out_dir``.

    Returns
    -------
    Path
        The library, for `read_model` and `open_table`.
    """
    out = Path(out_dir) / f"aspifmu_table_{model_id}{_LIBRARY_SUFFIX[host_system()]}"
    native_compiler().shared_library(c_sources(src, model_id) + [_READER_SOURCE], include_dirs(src, model_id),
                                     out, model_id)
    return out


def model_table(model_id: str, src: Path | None = None) -> ModelInfo:
    """The variable table of ``fmu_src/<model_id>``, compiled and read in a temporary folder."""
    src = fmu_src_dir() if src is None else Path(src)
    with tempfile.TemporaryDirectory(prefix=f"aspifmu-table-{model_id}-") as tmp:
        return read_model(build_table_reader(src, model_id, Path(tmp)))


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
