"""The C floor: ``cloop.c`` and the closed loop it runs (``fmi2_loop.c``, the loop of
every C host of the project) compiled at benchmark time and run through ctypes on the
README's closed loop, making the fmi2 calls ``aspifmu.cosim`` makes and recording every
output; its loop time is measured in C with the monotonic clock."""
from __future__ import annotations

import ctypes
import os
import pathlib
from ctypes import POINTER, c_char_p, c_double, c_int, c_size_t, c_uint
from typing import Dict, List, Tuple

import numpy as np

__all__ = ["LOOP_SOURCE", "compile_cloop", "LoopSide", "run_cloop"]

# The closed loop of every C host (fmi2_loop.h beside it): package data of aspifmu.bench
# (pyproject.toml), so that the installed benchmark finds it; the test and tool hosts
# compile it from here too.
LOOP_SOURCE = pathlib.Path(__file__).with_name("fmi2_loop.c")
_SOURCES = [LOOP_SOURCE.with_name("cloop.c"), LOOP_SOURCE]


class _Fmu(ctypes.Structure):
    """fmi2_loop_fmu of fmi2_loop.h."""
    _fields_ = [("library", c_char_p), ("guid", c_char_p), ("resources", c_char_p),
                ("name", c_char_p),
                ("n_start", c_size_t), ("start_vr", POINTER(c_uint)),
                ("start_type", POINTER(c_int)), ("start_value", POINTER(c_double)),
                ("n_in", c_size_t), ("in_vr", POINTER(c_uint)),
                ("n_real", c_size_t), ("n_int", c_size_t), ("n_bool", c_size_t),
                ("real_vr", POINTER(c_uint)), ("int_vr", POINTER(c_uint)),
                ("bool_vr", POINTER(c_uint))]


def compile_cloop(out_dir: str):
    """cloop.c and fmi2_loop.c compiled with the project's C flags into a shared library
    in out_dir; returns (ctypes library, None) or (None, why it could not be built)."""
    import fmpy

    from ..fmubuild import fmi_include_dir
    from ..fmubuild.compiler import native_compiler
    lib = os.path.join(out_dir, "cloop" + fmpy.sharedLibraryExtension)
    try:
        native_compiler().shared_library(_SOURCES, [fmi_include_dir()], lib, "cloop.c",
                                         libraries=[] if os.name == "nt" else ["-ldl"])
    except RuntimeError as exc:
        return None, str(exc)[:300]
    dll = ctypes.CDLL(lib)
    dll.cloop_closed_loop.restype = c_int
    dll.cloop_closed_loop.argtypes = [POINTER(_Fmu), POINTER(_Fmu), c_size_t, c_size_t,
                                      c_double, c_size_t, c_double, POINTER(c_double),
                                      POINTER(c_double), POINTER(c_double), POINTER(c_double),
                                      c_char_p, c_size_t]
    return dll, None


def _array(ctype, values):
    return (ctype * max(1, len(values)))(*values)


class LoopSide:
    """One FMU of the C loop: its extracted file (``aspifmu.cosim.fmu.ExtractedFMU``),
    start values, the Real inputs set each step and every output, read in the model
    description's order (Reals, Integers, Booleans)."""

    def __init__(self, name: str, model, start: Dict[str, float], inputs: List[str]):
        import fmpy
        self.name = name
        self.outputs = {"Real": [], "Integer": [], "Boolean": []}
        for var in model.recordable_outputs():
            v = model.variables[var]
            self.outputs["Integer" if v.type == "Enumeration" else v.type].append(var)
        kinds = {"Real": 0, "Integer": 1, "Enumeration": 1, "Boolean": 2}
        vr = {nm: v.valueReference for nm, v in model.variables.items()}
        self._keep = []   # what the structure points into

        def arr(ctype, values):
            a = _array(ctype, values)
            self._keep.append(a)
            return a
        lib = os.path.join(model.unzip_dir, "binaries", fmpy.platform,
                           model.identifier + fmpy.sharedLibraryExtension)
        texts = [lib.encode(), model.md.guid.encode(),
                 pathlib.Path(model.unzip_dir, "resources").as_uri().encode(), name.encode()]
        self._keep.extend(texts)
        self.struct = _Fmu(
            *texts, len(start), arr(c_uint, [vr[k] for k in start]),
            arr(c_int, [kinds[model.variables[k].type] for k in start]),
            arr(c_double, [float(x) for x in start.values()]),
            len(inputs), arr(c_uint, [vr[k] for k in inputs]),
            len(self.outputs["Real"]), len(self.outputs["Integer"]),
            len(self.outputs["Boolean"]),
            arr(c_uint, [vr[k] for k in self.outputs["Real"]]),
            arr(c_uint, [vr[k] for k in self.outputs["Integer"]]),
            arr(c_uint, [vr[k] for k in self.outputs["Boolean"]]))

    def columns(self) -> List[str]:
        """The record's column names of this side, in order."""
        return [f"{self.name}.{v}" for kind in ("Real", "Integer", "Boolean")
                for v in self.outputs[kind]]


def run_cloop(dll, ctrl: LoopSide, plant: LoopSide, x0: float, h: float,
              xd: np.ndarray, dxd: np.ndarray) -> Tuple[float, Dict[str, np.ndarray]]:
    """One run over len(xd) - 1 steps; returns (loop time in s, {column: values})."""
    n = len(xd) - 1
    cols = ctrl.columns() + plant.columns()
    record = np.empty((n + 1, len(cols)))
    seconds = c_double()
    err = ctypes.create_string_buffer(512)
    dptr = lambda a: a.ctypes.data_as(POINTER(c_double))  # noqa: E731
    xd, dxd = np.ascontiguousarray(xd, float), np.ascontiguousarray(dxd, float)
    rc = dll.cloop_closed_loop(ctypes.byref(ctrl.struct), ctypes.byref(plant.struct),
                               ctrl.outputs["Real"].index("v"), plant.outputs["Real"].index("x"),
                               x0, n, h, dptr(xd), dptr(dxd), dptr(record),
                               ctypes.byref(seconds), err, len(err))
    if rc != 0:
        raise RuntimeError(f"the C loop failed: {err.value.decode()}")
    return seconds.value, {c: record[:, j] for j, c in enumerate(cols)}

