"""The adapter to FMU files and binaries: the only module of the master (with `fmu3`, its
FMI 3.0 binding) that touches fmpy or calls FMI functions.

``ExtractedFMU`` is one FMU file, read and extracted once (shared by all instances of it);
``extracted(path)`` keeps one per file and process, with its binary loaded (a sweep's runs
share them; every run still has instances of its own);
``Instance`` is one live FMU instance with the raw fmi2 functions of its binary; ``IOBatch``
moves a batch of same-typed variables of one instance in one fmi2Set/Get call.
"""

from __future__ import annotations

import collections
import ctypes
import difflib
import os
import pathlib
import tempfile
from ctypes import CFUNCTYPE, POINTER, c_char_p, c_double, c_int, c_size_t, c_uint, c_void_p

import numpy as np

from .fmu3 import FMI3_TYPES, STATUS, binary_path, bind_fmi3, load_library

__all__ = ["FMUError", "open_instances", "ExtractedFMU", "extracted", "Instance", "IOBatch", "vtype",
           "address", "DoStepFunction", "STATUS", "OK", "WARNING", "DISCARD", "ERROR", "FATAL"]

OK, WARNING, DISCARD, ERROR, FATAL = 0, 1, 2, 3, 4
_CO_SIMULATION = 1  # fmi2Type
_POINTER_SIZE = ctypes.sizeof(c_void_p)

# ids of the instances currently instantiated and not yet freed (for leak checks)
_OPEN: set = set()


def open_instances() -> int:
    """Number of FMU instances created by this package and not yet freed."""
    return len(_OPEN)


class FMUError(RuntimeError):
    """An FMU call failed. Attributes: instance, function, status, time, log (list of str)."""

    def __init__(self, instance, function, status, time=None, log=(), hint=""):
        self.instance = instance
        self.function = function
        self.status = status
        self.time = time
        self.log = list(log)
        label = STATUS[status] if 0 <= status < len(STATUS) else f"illegal status {status}"
        where = f" at t = {time:.12g}" if time is not None else ""
        msg = f"instance '{instance}': {function}{where} returned fmi2{label}"
        if hint:
            msg += f" ({hint})"
        if self.log:
            msg += "\nFMU log (last messages):\n  " + "\n  ".join(self.log[-10:])
        else:
            msg += "; the FMU logged nothing"
        super().__init__(msg)


def vtype(v):
    """The fmi2 type a variable is moved with (Enumerations travel as Integer, FMI 3.0's
    Float64 as Real and Int32 as Integer)."""
    return FMI3_TYPES.get(v.type, v.type)


class ExtractedFMU:
    """One FMU file, its model description read and its archive extracted under
    ``unzip_root`` (shared by all instances of the same file)."""

    def __init__(self, path, unzip_root):
        from fmpy import extract, read_model_description

        self.path = os.path.abspath(os.fspath(path))
        if not os.path.isfile(self.path):
            raise ValueError(f"FMU file not found: {self.path}")
        try:
            md = read_model_description(self.path)
        except Exception as exc:  # zipfile, XML and fmpy's validation errors
            raise ValueError(f"{self.path}: not an FMU, or its modelDescription.xml cannot be "
                             f"read ({type(exc).__name__}: {exc})") from None
        if md.fmiVersion not in ("2.0", "3.0"):
            raise ValueError(f"{self.path}: FMI {md.fmiVersion} is not supported (FMI 2.0 and 3.0)")
        self.fmi_version = int(md.fmiVersion[0])
        if md.coSimulation is None:
            raise ValueError(f"{self.path}: not a co-simulation FMU")
        self.md = md
        self.identifier = md.coSimulation.modelIdentifier
        self.can_rollback = bool(md.coSimulation.canGetAndSetFMUstate)
        self.only_once = bool(md.coSimulation.canBeInstantiatedOnlyOncePerProcess)
        self.unzip_dir = extract(self.path, unzipdir=tempfile.mkdtemp(dir=unzip_root))
        binary = self.binary_path()
        if not os.path.isfile(binary):
            raise ValueError(f"{self.path}: no binary for this platform (expected "
                             f"{os.path.relpath(binary, self.unzip_dir)}); rebuild it here, e.g. with "
                             "'fmpy compile' when it carries its sources")
        self.variables = {v.name: v for v in md.modelVariables}
        # outputs without direct feedthrough: ModelStructure dependencies list no input
        inputs = {id(v) for v in md.modelVariables if v.causality == "input"}
        self.no_feedthrough = set()
        for u in md.outputs:
            if u.dependencies is not None and not any(id(d) in inputs for d in u.dependencies):
                self.no_feedthrough.add(u.variable.name)

    def binary_path(self):
        """The binary of this machine: binaries/linux64/... (FMI 2.0), binaries/x86_64-linux/... (3.0)."""
        import fmpy

        if self.fmi_version == 3:
            return binary_path(self)
        return os.path.join(self.unzip_dir, "binaries", fmpy.platform, self.identifier + fmpy.sharedLibraryExtension)

    def cut_cost(self, output):
        """Price of reading this output one communication step late (see
        ``aspifmu.cosim.ordering``): 1 for a continuous output without direct feedthrough (a
        sample of a state, e.g. a plant's measured x), 10 for a discrete one (a command held
        over the next step), 100 with direct feedthrough (an algebraic loop is broken)."""
        if output not in self.no_feedthrough:
            return 100
        return 1 if self.variables[output].variability == "continuous" else 10

    def var(self, instance, name):
        """The model variable ``name``; ValueError naming ``instance.name`` if unknown or of
        an unsupported type."""
        v = self.variables.get(name)
        if v is None:
            close = difflib.get_close_matches(name, list(self.variables), n=3)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise ValueError(
                f"unknown variable '{instance}.{name}': {self.identifier} has no variable "
                f"'{name}'{hint}")
        if vtype(v) not in ("Real", "Integer", "Boolean"):
            raise ValueError(f"'{instance}.{name}': {v.type} variables are not supported")
        if getattr(v, "dimensions", None):
            raise ValueError(f"'{instance}.{name}': an FMI 3.0 array variable; the master moves scalars only "
                             "(give the array's start values in the FMU, or use its FMI 2.0 build, whose "
                             f"elements are scalars {name}[1], ...)")
        return v

    def recordable_outputs(self):
        """Names of the outputs a result records by default."""
        return [v.name for v in self.md.modelVariables
                if v.causality == "output" and vtype(v) in ("Real", "Integer", "Boolean")
                and not getattr(v, "dimensions", None)]


_CACHE: dict = {}      # (path, size, mtime) -> ExtractedFMU, see extracted()
_CACHE_ROOT: list = []  # the process's unzip folder, made on first use


def extracted(path):
    """The FMU file at `path` read, extracted and its binary loaded once per process (again
    when the file changes: the key is its path, size and modification time).

    What is shared is what no run changes: the model description, the extracted files and
    the loaded library (the project's FMUs keep no global state; every instance is
    instantiated and freed by its own run). The folder is removed at exit.
    """
    key_path = os.path.abspath(os.fspath(path))
    try:
        st = os.stat(key_path)
    except OSError:
        raise ValueError(f"FMU file not found: {key_path}") from None
    key = (key_path, st.st_size, st.st_mtime_ns)
    model = _CACHE.get(key)
    if model is None:
        if not _CACHE_ROOT:
            import atexit
            import shutil

            _CACHE_ROOT.append(tempfile.mkdtemp(prefix="aspifmu-fmus-"))
            atexit.register(shutil.rmtree, _CACHE_ROOT[0], True)
        for old in [k for k in _CACHE if k[0] == key_path]:  # the file changed
            del _CACHE[old]
        model = ExtractedFMU(key_path, _CACHE_ROOT[0])
        model.resident = load_library(model.binary_path())  # loaded until the process ends
        if model.fmi_version == 2:  # its functions with their prototypes, for every instance
            model.binding = _load_binary(model)
        _CACHE[key] = model
    return model


# the fmi2 functions the master calls: name -> (restype, argtypes after the component)
_VR = POINTER(c_uint)
_PROTOTYPES = {
    "fmi2SetDebugLogging": (c_int, [c_int, c_size_t, POINTER(c_char_p)]),
    "fmi2SetupExperiment": (c_int, [c_int, c_double, c_double, c_int, c_double]),
    "fmi2EnterInitializationMode": (c_int, []),
    "fmi2ExitInitializationMode": (c_int, []),
    "fmi2Terminate": (c_int, []),
    "fmi2FreeInstance": (None, []),
    "fmi2SetReal": (c_int, [_VR, c_size_t, POINTER(c_double)]),
    "fmi2SetInteger": (c_int, [_VR, c_size_t, POINTER(c_int)]),
    "fmi2SetBoolean": (c_int, [_VR, c_size_t, POINTER(c_int)]),
    "fmi2GetReal": (c_int, [_VR, c_size_t, POINTER(c_double)]),
    "fmi2GetInteger": (c_int, [_VR, c_size_t, POINTER(c_int)]),
    "fmi2GetBoolean": (c_int, [_VR, c_size_t, POINTER(c_int)]),
    "fmi2DoStep": (c_int, [c_double, c_double, c_int]),
    "fmi2GetFMUstate": (c_int, [c_void_p]),   # fmi2FMUstate*, an address in states
    "fmi2SetFMUstate": (c_int, [c_void_p]),
    "fmi2FreeFMUstate": (c_int, [c_void_p]),  # fmi2FMUstate*
}
_ROLLBACK_FUNCTIONS = ("fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate")
# the C signature of fmi2DoStep, for an intercept handed to compiled code
DoStepFunction = CFUNCTYPE(c_int, c_void_p, c_double, c_double, c_int)


def _load_binary(model):
    """ctypes handle of the FMU's shared library and its fmi2 functions with prototypes."""
    lib = load_library(model.binary_path())
    fns = {}
    for name, (restype, args) in _PROTOTYPES.items():
        try:
            fn = getattr(lib, name)
        except AttributeError:
            if name in _ROLLBACK_FUNCTIONS and not model.can_rollback:
                continue
            _unload(lib)
            raise ValueError(f"{model.path}: its binary does not export {name}") from None
        fn.restype = restype
        fn.argtypes = [c_void_p] + args
        fns[name] = fn
    inst = lib.fmi2Instantiate
    inst.restype = c_void_p
    inst.argtypes = [c_char_p, c_int, c_char_p, c_char_p, c_void_p, c_int, c_int]
    fns["fmi2Instantiate"] = inst
    return lib, fns


def _unload(lib):
    from fmpy import freeLibrary
    freeLibrary(lib._handle)


def address(fn):
    """The address of a ctypes function (for compiled code calling it directly)."""
    return ctypes.cast(fn, c_void_p).value


class Instance:
    """One live FMU instance and the fmi2 functions of its binary.

    intercept: optional f(do_step) -> do_step' wrapping the raw fmi2DoStep (for fault
    injection); ``do_step_address`` is then the address of a C callback into it.
    """

    def __init__(self, name, model, intercept=None, debug_logging=False):
        self.name = name
        self.model = model
        self.log = collections.deque(maxlen=200)
        self.initialized = False
        self.last_status = OK
        self.component = None
        self.states = None
        # by default log warnings and errors only: the categories the FMU declares whose
        # name says so (debug_logging=True: every category)
        cats = [c.name for c in model.md.logCategories
                if "warn" in c.name.lower() or "error" in c.name.lower()]
        logging_on = bool(debug_logging or cats)
        if model.fmi_version == 3:
            self._lib, f, component, self._callbacks = bind_fmi3(name, model, self.log, logging_on)
            instantiate = "fmi3InstantiateCoSimulation"
        else:
            shared = getattr(model, "binding", None)  # extracted(): the library stays loaded
            self._own_lib = shared is None
            self._lib, f = _load_binary(model) if shared is None else (shared[0], dict(shared[1]))
            component = self._instantiate2(f, logging_on)
            instantiate = "fmi2Instantiate"
        if not component:
            if getattr(self, "_own_lib", True):
                _unload(self._lib)
            raise FMUError(name, instantiate, ERROR, log=self.log, hint="the FMU returned NULL")
        self.fns = f
        if intercept is None:
            self.doStep = f["fmi2DoStep"]
            self._do_step_callback = None
        else:
            self.doStep = intercept(f["fmi2DoStep"])
            self._do_step_callback = DoStepFunction(self.doStep)
        self.setters = {"Real": f["fmi2SetReal"], "Integer": f["fmi2SetInteger"],
                        "Boolean": f["fmi2SetBoolean"]}
        self.getters = {"Real": f["fmi2GetReal"], "Integer": f["fmi2GetInteger"],
                        "Boolean": f["fmi2GetBoolean"]}
        self.component = component
        _OPEN.add(id(self))
        if cats and not debug_logging:
            arr = (c_char_p * len(cats))(*[c.encode() for c in cats])
            self.fns["fmi2SetDebugLogging"](self.component, 1, len(cats), arr)

    def _instantiate2(self, f, logging_on):
        """fmi2Instantiate with this instance's logger; the component or None."""
        from fmpy import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        log = self.log

        def logger(env, instance_name, status, category, message):
            label = STATUS[status] if 0 <= status < len(STATUS) else str(status)
            cat = category.decode("utf-8", "replace") if category else ""
            msg = message.decode("utf-8", "replace").replace("%%", "%") if message else ""
            log.append(f"[{label}] {cat}: {msg}" if cat else f"[{label}] {msg}")

        # One logger per instance, taking the message as the FMU passes it. (fmpy's
        # addLoggerProxy, which would expand printf arguments passed as varargs, keeps a
        # single process-wide target, so messages of several instances would mix; this
        # project's FMUs pass formatted messages with '%' escaped as '%%'.)
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._callbacks = (cb, logger)
        resources = pathlib.Path(self.model.unzip_dir, "resources").as_uri()
        return f["fmi2Instantiate"](self.name.encode("utf-8"), _CO_SIMULATION, self.model.md.guid.encode("utf-8"),
                                    resources.encode("utf-8"), ctypes.addressof(cb), 0, int(logging_on))

    @property
    def do_step_address(self):
        """Address of the fmi2DoStep the master calls (the intercept's callback if any)."""
        if self._do_step_callback is not None:
            return address(self._do_step_callback)
        return address(self.fns["fmi2DoStep"])

    def warnings(self):
        return [m for m in self.log if m.startswith("[Warning]")]

    def check(self, function, status, t=None, hint=""):
        self.last_status = status
        if status > WARNING:
            raise FMUError(self.name, function, status, t, self.log, hint)

    def call(self, fname, *args, t=None):
        """Call an fmi2 function by name (raw, status checked)."""
        self.check(fname, self.fns[fname](self.component, *args), t)

    def set_values(self, vtype, names, values, t=None):
        """Set start values one by one, so that a refusal names its variable."""
        ctype = c_double if vtype == "Real" else c_int
        for name, value in zip(names, values, strict=False):
            vr = (c_uint * 1)(self.model.variables[name].valueReference)
            status = self.setters[vtype](self.component, vr, 1, (ctype * 1)(ctype(value)))
            if status > WARNING:
                self.check(f"fmi2Set{vtype}({name} = {value!r})", status, t)

    def setup(self, t0, tend):
        """fmi2SetupExperiment (no tolerance, stop time defined) and enter initialisation."""
        self.call("fmi2SetupExperiment", 0, 0.0, t0, 1, tend, t=t0)
        self.call("fmi2EnterInitializationMode", t=t0)
        self.initialized = True

    def exit_initialization(self, t0):
        self.call("fmi2ExitInitializationMode", t=t0)

    def allocate_states(self, count):
        """Room for ``count`` saved FMU states (rollback levels), freed by ``free``."""
        self.states = (c_void_p * count)()

    def save_state(self, level, t):
        self.call("fmi2GetFMUstate", self.state_address(level), t=t)

    def state_address(self, level):
        """Address of the saved-state pointer of rollback level ``level``."""
        return ctypes.addressof(self.states) + level * _POINTER_SIZE

    def restore_state(self, level, t):
        self.call("fmi2SetFMUstate", self.states[level], t=t)

    def batch(self, direction, vtype, variables, slots):
        """An IOBatch moving ``variables`` (all of fmi2 type ``vtype``) between this
        instance and the value slots ``slots``; direction "set" or "get"."""
        fns = self.setters if direction == "set" else self.getters
        return IOBatch(fns[vtype], vtype, variables, slots)

    def free(self):
        """Terminate (when allowed) and free; never raises."""
        if self.component is None:
            return
        try:
            if self.states is not None:
                for level in range(len(self.states)):
                    if self.states[level]:
                        self.fns["fmi2FreeFMUstate"](self.component,
                                                     self.state_address(level))
            if self.initialized and self.last_status <= WARNING:
                self.fns["fmi2Terminate"](self.component)
        except Exception:  # pragma: no cover
            pass
        finally:
            try:
                self.fns["fmi2FreeInstance"](self.component)
            finally:
                self.component = None
                _OPEN.discard(id(self))
                try:
                    if getattr(self, "_own_lib", True):
                        _unload(self._lib)
                except Exception:  # pragma: no cover
                    pass


class IOBatch:
    """A batch of same-typed variables of one instance moved in one set/get call."""

    __slots__ = ("fn", "vr", "n", "buf", "ptr", "slots", "names", "vtype")

    def __init__(self, fn, vtype, vars_, slots):
        self.fn = fn
        self.vtype = vtype
        self.names = [v.name for v in vars_]
        self.n = len(vars_)
        self.vr = (c_uint * self.n)(*[v.valueReference for v in vars_])
        dtype = np.float64 if vtype == "Real" else np.int32
        self.buf = np.zeros(self.n, dtype=dtype)
        self.ptr = self.buf.ctypes.data_as(POINTER(c_double if vtype == "Real" else c_int))
        self.slots = np.asarray(slots, dtype=np.intp)

    def label(self, direction):
        return f"fmi2{direction}{self.vtype}({', '.join(self.names)})"

    def set(self, inst, vals, t):
        """Send vals[slots] to the instance."""
        self.buf[:] = vals[self.slots]
        st = self.fn(inst.component, self.vr, self.n, self.ptr)
        if st > WARNING:
            inst.check(self.label("Set"), st, t)

    def get(self, inst, vals, t):
        """Read the variables into vals[slots]."""
        st = self.fn(inst.component, self.vr, self.n, self.ptr)
        if st > WARNING:
            inst.check(self.label("Get"), st, t)
        vals[self.slots] = self.buf
