"""FMI 3.0 co-simulation instances for the master, behind the same fmi2-shaped interface as
FMI 2.0 ones (``aspifmu.cosim.fmu.Instance``), so that both stepping loops and everything
above them drive a system of FMI 2.0 and FMI 3.0 FMUs alike.

The hot functions (``fmi2DoStep``, the Real/Integer/Boolean get and set, the FMU-state
functions) are the C shims of ``_fmi3_shim.h`` compiled into ``aspifmu.cosim._loop``: they
take an ``AspiFmi3Shim`` (the ``_Shim`` below) as their component and call the FMU's fmi3
functions, so the compiled loop calls them by address and the Python loop through ctypes,
with the same arithmetic. The others (initialisation, terminate, free, logging) are
Python adapters. The master moves scalar variables: an FMI 3.0 array variable is refused
when named (set its elements' start values in the FMU, or use FMI 2.0's scalar rows).
"""

from __future__ import annotations

import ctypes
import os
import sys
from ctypes import CFUNCTYPE, POINTER, c_bool, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

__all__ = ["FMI3_TYPES", "STATUS", "bind_fmi3", "binary_path", "load_library"]

#: status names by value, the same in FMI 2.0 (fmi2Status) and 3.0 (fmi3Status)
STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]

#: FMI 3.0 variable types -> the fmi2 type the master moves them as
FMI3_TYPES = {"Float64": "Real", "Int32": "Integer", "Boolean": "Boolean", "Enumeration": "Integer"}

_VR = POINTER(c_uint)
# the FMU's fmi3 functions in _Shim, in its field order: name -> (restype, argtypes)
_SHIM_FUNCTIONS = {
    "fmi3DoStep": (c_int, [c_void_p, c_double, c_double, c_bool, POINTER(c_bool), POINTER(c_bool),
                           POINTER(c_bool), POINTER(c_double)]),
    "fmi3SetFloat64": (c_int, [c_void_p, _VR, c_size_t, POINTER(c_double), c_size_t]),
    "fmi3GetFloat64": (c_int, [c_void_p, _VR, c_size_t, POINTER(c_double), c_size_t]),
    "fmi3SetInt32": (c_int, [c_void_p, _VR, c_size_t, POINTER(ctypes.c_int32), c_size_t]),
    "fmi3GetInt32": (c_int, [c_void_p, _VR, c_size_t, POINTER(ctypes.c_int32), c_size_t]),
    "fmi3SetBoolean": (c_int, [c_void_p, _VR, c_size_t, POINTER(c_bool), c_size_t]),
    "fmi3GetBoolean": (c_int, [c_void_p, _VR, c_size_t, POINTER(c_bool), c_size_t]),
    "fmi3GetFMUState": (c_int, [c_void_p, c_void_p]),
    "fmi3SetFMUState": (c_int, [c_void_p, c_void_p]),
    "fmi3FreeFMUState": (c_int, [c_void_p, c_void_p]),
}
_OTHER_FUNCTIONS = {
    "fmi3SetDebugLogging": (c_int, [c_void_p, c_bool, c_size_t, POINTER(c_char_p)]),
    "fmi3EnterInitializationMode": (c_int, [c_void_p, c_bool, c_double, c_double, c_bool, c_double]),
    "fmi3ExitInitializationMode": (c_int, [c_void_p]),
    "fmi3Terminate": (c_int, [c_void_p]),
    "fmi3FreeInstance": (None, [c_void_p]),
}
_ROLLBACK = ("fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState")
_LOG_MESSAGE = CFUNCTYPE(None, c_void_p, c_int, c_char_p, c_char_p)
_SHIM_SIGNATURES = {  # the fmi2 signatures of the shims
    "fmi2DoStep": CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int),
    "fmi2SetReal": CFUNCTYPE(c_int, c_void_p, _VR, c_size_t, POINTER(c_double)),
    "fmi2GetReal": CFUNCTYPE(c_int, c_void_p, _VR, c_size_t, POINTER(c_double)),
    "fmi2SetInteger": CFUNCTYPE(c_int, c_void_p, _VR, c_size_t, POINTER(c_int)),
    "fmi2GetInteger": CFUNCTYPE(c_int, c_void_p, _VR, c_size_t, POINTER(c_int)),
    "fmi2SetBoolean": CFUNCTYPE(c_int, c_void_p, _VR, c_size_t, POINTER(c_int)),
    "fmi2GetBoolean": CFUNCTYPE(c_int, c_void_p, _VR, c_size_t, POINTER(c_int)),
    "fmi2GetFMUstate": CFUNCTYPE(c_int, c_void_p, c_void_p),
    "fmi2SetFMUstate": CFUNCTYPE(c_int, c_void_p, c_void_p),
    "fmi2FreeFMUstate": CFUNCTYPE(c_int, c_void_p, c_void_p),
}


class _Shim(ctypes.Structure):
    """ctypes mirror of AspiFmi3Shim (_fmi3_shim.h)."""

    _fields_ = [("instance", c_void_p)] + [(name, c_void_p) for name in _SHIM_FUNCTIONS]


def binary_path(model) -> str:
    """The FMU binary of this machine in FMI 3.0's layout (``binaries/x86_64-linux/...``)."""
    import fmpy

    return os.path.join(model.unzip_dir, "binaries", fmpy.platform_tuple,
                        model.identifier + fmpy.sharedLibraryExtension)


def load_library(path):
    """ctypes handle of an FMU binary (on Windows its DLL dependencies may sit next to it)."""
    if sys.platform == "win32":
        with os.add_dll_directory(os.path.dirname(path)):
            return ctypes.CDLL(path)
    return ctypes.CDLL(path)


def _load(model):
    lib = load_library(binary_path(model))
    fns = {}
    for name, (restype, args) in {**_SHIM_FUNCTIONS, **_OTHER_FUNCTIONS}.items():
        try:
            fn = getattr(lib, name)
        except AttributeError:
            if name in _ROLLBACK and not model.can_rollback:
                continue
            raise ValueError(f"{model.path}: its binary does not export {name}") from None
        fn.restype, fn.argtypes = restype, args
        fns[name] = fn
    inst = lib.fmi3InstantiateCoSimulation
    inst.restype = c_void_p
    inst.argtypes = [c_char_p, c_char_p, c_char_p, c_bool, c_bool, c_bool, c_bool, _VR, c_size_t, c_void_p,
                     _LOG_MESSAGE, c_void_p]
    return lib, fns, inst


def bind_fmi3(name, model, log, logging_on):
    """Loads an FMI 3.0 FMU's binary and instantiates it.

    Returns
    -------
    tuple
        ``(lib, fns, component, keep)``: the ctypes library; the functions by their fmi2
        names with fmi2 signatures (the component argument is the shim); the shim's
        address, or None when instantiation failed; objects to keep alive with the instance.
    """
    from . import _loop

    lib, f3, instantiate = _load(model)
    shim = _Shim()
    for field in _SHIM_FUNCTIONS:
        setattr(shim, field, ctypes.cast(f3[field], c_void_p).value if field in f3 else None)

    def log_message(env, status, category, message):
        label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
        cat = category.decode("utf-8", "replace") if category else ""
        msg = message.decode("utf-8", "replace") if message else ""
        log.append(f"[{label}] {cat}: {msg}" if cat else f"[{label}] {msg}")

    callback = _LOG_MESSAGE(log_message)
    resources = os.path.join(model.unzip_dir, "resources") + os.sep
    shim.instance = instantiate(name.encode("utf-8"), model.md.guid.encode("utf-8"), resources.encode("utf-8"),
                                False, bool(logging_on), False, False, None, 0, None, callback, None)
    shims = _loop.fmi3_shims()
    fns = {k: sig(shims[k]) for k, sig in _SHIM_SIGNATURES.items()}
    experiment = {}

    def set_debug_logging(_c, on, n, categories):
        return f3["fmi3SetDebugLogging"](shim.instance, bool(on), n, categories)

    def setup_experiment(_c, tol_defined, tol, t0, stop_defined, t_end):
        experiment.update(args=(bool(tol_defined), tol, t0, bool(stop_defined), t_end))
        return 0

    def enter_initialization(_c):
        return f3["fmi3EnterInitializationMode"](shim.instance, *experiment["args"])

    fns.update({
        "fmi2SetDebugLogging": set_debug_logging,
        "fmi2SetupExperiment": setup_experiment,
        "fmi2EnterInitializationMode": enter_initialization,
        "fmi2ExitInitializationMode": lambda _c: f3["fmi3ExitInitializationMode"](shim.instance),
        "fmi2Terminate": lambda _c: f3["fmi3Terminate"](shim.instance),
        "fmi2FreeInstance": lambda _c: f3["fmi3FreeInstance"](shim.instance),
    })
    component = ctypes.addressof(shim) if shim.instance else None
    return lib, fns, component, (shim, callback, log_message, f3)
