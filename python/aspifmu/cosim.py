"""Fixed-step co-simulation of connected FMI 2.0 co-simulation FMUs (a master algorithm on fmpy).

fmpy simulates one FMU at a time. This module connects any number of FMI 2.0 co-simulation
FMUs by variable names and steps them together::

    from aspifmu.cosim import System, simulate, write_csv

    system = System()
    system.add("controller", "AspiController.fmu", start_values={"mode": 1})
    system.add("plant", "AspiActuator.fmu", start_values={"x0": 1.8})
    system.connect("plant.x", "controller.x")
    system.connect("controller.v", "plant.v")
    system.set_input("controller.xd", lambda t: 5 * math.sin(t))
    result = simulate(system, stop_time=45, step_size=1e-3)
    write_csv(result, "closed_loop.csv")

The result is a numpy structured array like the one ``fmpy.simulate_fmu`` returns: a ``time``
column and one column ``"<instance>.<variable>"`` per recorded variable (float64 for Real,
int32 for Integer, bool for Boolean).

Timing semantics (fixed step h, communication points t_k = t0 + k*h, k = 0..n)
-----------------------------------------------------------------------------
* Initialisation. The instances are initialised one after the other in the stepping order
  (below): instantiate, set the start values, setupExperiment(t0, stop), enter initialisation
  mode, set the inputs at t0 (external inputs evaluated at t0; connected inputs from instances
  already initialised), exit initialisation mode, read its outputs. A connected input whose
  source comes later in the order (a connection that closes a loop) keeps its start value
  during initialisation; give it the source's initial value with ``start_values`` if that
  matters (e.g. the controller's ``x`` = the plant's ``x0``).
* Row 0 of the result holds the values read after initialisation, at t0.
* Macro step k, [t_k, t_k+1), Gauss-Seidel (default): the instances are visited in order; each
  gets its inputs -- external inputs at t_k, connected inputs from the latest value of their
  source (the source's output at t_k+1 if the source came earlier in the order and has already
  stepped, at t_k otherwise) -- then ``fmi2DoStep(t_k, h)``, then its outputs are read.
* Macro step k, Jacobi: every instance gets its inputs from the values at t_k (external inputs
  at t_k, connected inputs from the outputs read at the end of step k-1, or after
  initialisation), then every instance steps, then all outputs are read.
* Row k+1 holds what the FMUs report after step k, i.e. the values at t_k+1. For a recorded
  *input* that is the value held over [t_k, t_k+1) (the value the FMU reports at t_k+1).
* External inputs: a callable f(t) is called at each t_k; a 1-D array of length n+1 is sampled,
  value k at t_k; an (m, 2) array of (t, value) rows is linearly interpolated at t_k (held
  constant outside its time range); a scalar is constant. Over a macro step the value at its
  start is held (the FMUs see zero-order hold inputs), also in the sub-steps of a rollback.

Gauss-Seidel order
------------------
A connection A.y -> B.u puts A before B (B then reads y after A has stepped). Where the
connections form a loop (a strongly connected set of instances) some connection must be
read one step late ("cut"): its consumer, stepping first, reads the source's value at t_k.
The master picks, among all orders of the loop's instances, the one whose cut connections
cost least, where cutting a connection from

* a continuous output without direct feedthrough (ModelStructure lists no input among its
  dependencies) costs 1: it is a sample of a state at t_k, e.g. a plant's measured x --
  reading x(t_k) for the step [t_k, t_k+1) is ordinary sample-and-hold;
* a discrete output without direct feedthrough costs 10: a command held over the next step
  would be applied one step late;
* an output with direct feedthrough (or without declared dependencies, which FMI reads as
  "depends on every input") costs 100: an algebraic loop is broken.

Among equally cheap orders, instances fed by external inputs (``set_input``: the loop's
reference, i.e. the controller) come first, then the order of ``add``. In the paper's loop
the plant's x (continuous, no feedthrough) and the controller's v are both cheap to cut, and
the controller, fed with the reference xd, goes first: its command computed from x(t_k)
drives the plant over [t_k, t_k+1) without an extra sample of delay. Instances outside loops
follow the connections (ties: external inputs first, then add order); loops of more than 8
instances are ordered greedily. ``simulate(order=[...])`` overrides the rule;
``System.order()`` shows it.

Step rejection with rollback
----------------------------
With ``rollback=True`` the master saves every instance's state (``fmi2GetFMUstate``) before
each macro step. When an instance returns ``fmi2Discard``, every instance is restored and the
interval is redone as two sweeps of h/2 (each of which may again be halved, up to
``max_retries`` halvings), until the original communication point t_k+1 is reached; only
then is row k+1 recorded. Without rollback a discard raises ``FMUError``.

Errors
------
Unknown instances or variables, connections that are not output -> input or not of the same
type, an input that is fed twice: ``ValueError`` naming the variable. An FMU call that fails:
``FMUError`` (a ``RuntimeError``) naming the instance, the call, the time and the FMU's log.
Every instance is terminated (where allowed) and freed on every path (try/finally);
``open_instances()`` counts the instances currently alive in this process.

The stepping loop lives in ``_run_steps`` alone so that a compiled fast path could replace it
without changing results.
"""

from __future__ import annotations

import collections
import ctypes
import difflib
import itertools
import math
import numbers
import os
import shutil
import sys
import tempfile
import time as _time
import warnings as _warnings
import weakref
from ctypes import byref, c_double, c_int, c_uint, POINTER

import numpy as np

__all__ = [
    "System",
    "simulate",
    "write_csv",
    "read_csv",
    "FMUError",
    "open_instances",
]

_STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
_OK, _WARNING, _DISCARD, _ERROR, _FATAL = 0, 1, 2, 3, 4

# ids of the instances currently instantiated and not yet freed (for leak checks)
_OPEN: set = set()


def open_instances() -> int:
    """Number of FMU instances created by this module and not yet freed."""
    return len(_OPEN)


class FMUError(RuntimeError):
    """An FMU call failed. Attributes: instance, function, status, time, log (list of str)."""

    def __init__(self, instance, function, status, time=None, log=(), hint=""):
        self.instance = instance
        self.function = function
        self.status = status
        self.time = time
        self.log = list(log)
        label = _STATUS[status] if 0 <= status < len(_STATUS) else f"illegal status {status}"
        where = f" at t = {time:.12g}" if time is not None else ""
        msg = f"instance '{instance}': {function}{where} returned fmi2{label}"
        if hint:
            msg += f" ({hint})"
        if self.log:
            msg += "\nFMU log (last messages):\n  " + "\n  ".join(self.log[-10:])
        else:
            msg += "; the FMU logged nothing"
        super().__init__(msg)


# --------------------------------------------------------------------------------------------
# configuration


def _split(path):
    if not isinstance(path, str) or "." not in path:
        raise ValueError(f"'{path}': expected '<instance>.<variable>', e.g. 'plant.x'")
    inst, var = path.split(".", 1)
    return inst, var


class _Model:
    """One extracted FMU (shared by all instances of the same file)."""

    def __init__(self, path, unzip_root):
        import fmpy
        from fmpy import extract, read_model_description

        self.path = os.path.abspath(os.fspath(path))
        if not os.path.isfile(self.path):
            raise ValueError(f"FMU file not found: {self.path}")
        try:
            md = read_model_description(self.path)
        except Exception as exc:  # zipfile, XML and fmpy's validation errors
            raise ValueError(f"{self.path}: not an FMU, or its modelDescription.xml cannot be "
                             f"read ({type(exc).__name__}: {exc})") from None
        if md.fmiVersion != "2.0":
            raise ValueError(f"{self.path}: FMI {md.fmiVersion} is not supported (FMI 2.0 only)")
        if md.coSimulation is None:
            raise ValueError(f"{self.path}: not a co-simulation FMU")
        self.md = md
        self.identifier = md.coSimulation.modelIdentifier
        self.can_rollback = bool(md.coSimulation.canGetAndSetFMUstate)
        self.unzip_dir = extract(self.path, unzipdir=tempfile.mkdtemp(dir=unzip_root))
        binary = os.path.join(self.unzip_dir, "binaries", fmpy.platform,
                              self.identifier + fmpy.sharedLibraryExtension)
        if not os.path.isfile(binary):
            raise ValueError(f"{self.path}: no binary for this platform (expected "
                             f"binaries/{fmpy.platform}/{self.identifier}"
                             f"{fmpy.sharedLibraryExtension}); rebuild it here, e.g. with "
                             "'fmpy compile' when it carries its sources")
        self.variables = {v.name: v for v in md.modelVariables}
        # outputs without direct feedthrough: ModelStructure dependencies list no input
        inputs = {id(v) for v in md.modelVariables if v.causality == "input"}
        self.no_feedthrough = set()
        for u in md.outputs:
            if u.dependencies is not None and not any(id(d) in inputs for d in u.dependencies):
                self.no_feedthrough.add(u.variable.name)

    def cut_cost(self, output):
        """Price of reading this output one communication step late (see the module
        docstring): 1 for a continuous output without direct feedthrough (a sample of a
        state, e.g. a plant's measured x), 10 for a discrete one (a command held over the
        next step), 100 with direct feedthrough (an algebraic loop is broken)."""
        if output not in self.no_feedthrough:
            return 100
        return 1 if self.variables[output].variability == "continuous" else 10

    def var(self, instance, name):
        v = self.variables.get(name)
        if v is None:
            close = difflib.get_close_matches(name, list(self.variables), n=3)
            hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else ""
            raise ValueError(
                f"unknown variable '{instance}.{name}': {self.identifier} has no variable "
                f"'{name}'{hint}")
        if v.type not in ("Real", "Integer", "Boolean", "Enumeration"):
            raise ValueError(f"'{instance}.{name}': {v.type} variables are not supported")
        return v


def _vtype(v):
    return "Integer" if v.type == "Enumeration" else v.type


class System:
    """A set of named FMU instances, their connections and external inputs.

    ``add(name, fmu_path, start_values=None)``, ``connect("a.y", "b.u")``,
    ``set_input("b.w", values)``; then ``simulate(system, ...)`` (or ``system.simulate``).
    The FMU files are extracted once when added; instances are created per simulation.
    """

    def __init__(self):
        self._unzip_root = tempfile.mkdtemp(prefix="aspifmu-cosim-")
        self._finalizer = weakref.finalize(self, shutil.rmtree, self._unzip_root, True)
        self._models = {}          # abs path -> _Model
        self.instances = {}        # name -> dict(model, start, intercept)
        self.connections = []      # (src_inst, src_var, dst_inst, dst_var)
        self.inputs = {}           # (inst, var) -> external input spec
        self._fed = {}             # (inst, var) -> description of what feeds it

    # -- context manager: remove the extracted files early
    def close(self):
        self._finalizer()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def add(self, name, fmu_path, start_values=None, intercept=None):
        """Add an instance ``name`` of the FMU at ``fmu_path``.

        start_values: {variable name: value} for parameters and inputs.
        intercept: optional f(do_step) -> do_step', wrapping this instance's raw fmi2DoStep
        (signature (component, t, h, noSetFMUStatePriorToCurrentPoint) -> status); meant for
        fault injection in tests.
        """
        if not isinstance(name, str) or not name or "." in name:
            raise ValueError(f"instance name {name!r}: must be a non-empty string without '.'")
        if name in self.instances:
            raise ValueError(f"instance '{name}' already exists")
        key = os.path.abspath(os.fspath(fmu_path))
        model = self._models.get(key)
        if model is None:
            model = self._models[key] = _Model(key, self._unzip_root)
        if model.md.coSimulation.canBeInstantiatedOnlyOncePerProcess:
            same = [n for n, cfg in self.instances.items() if cfg["model"] is model]
            if same:
                raise ValueError(f"{model.path}: this FMU can be instantiated only once per "
                                 f"process and is already instance '{same[0]}'")
        self.instances[name] = {"model": model, "start": {}, "intercept": intercept}
        for var, value in (start_values or {}).items():
            self.set_start(f"{name}.{var}", value)
        return self

    def _var(self, path):
        inst, name = _split(path)
        if inst not in self.instances:
            known = ", ".join(repr(n) for n in self.instances) or "none"
            raise ValueError(f"unknown instance '{inst}' in '{path}' (instances: {known})")
        return inst, self.instances[inst]["model"].var(inst, name)

    def set_start(self, path, value):
        """Start value of a parameter or input, e.g. ``set_start("plant.tau", 0.05)``."""
        inst, v = self._var(path)
        if v.causality not in ("parameter", "input") and not (
                v.causality == "local" and v.variability in ("fixed", "tunable")):
            raise ValueError(f"'{path}' is an {v.causality}: start values can only be given "
                             "to parameters and inputs")
        self.instances[inst]["start"][v.name] = _coerce(path, _vtype(v), value)

    def _feed(self, inst, v, what):
        key = (inst, v.name)
        if key in self._fed:
            raise ValueError(f"input '{inst}.{v.name}' is already fed by {self._fed[key]}; "
                             f"cannot also feed it by {what}")
        self._fed[key] = what

    def connect(self, source, destination):
        """Connect an output to an input of the same type: ``connect("plant.x", "ctrl.x")``."""
        si, sv = self._var(source)
        di, dv = self._var(destination)
        if sv.causality != "output":
            raise ValueError(f"cannot connect from '{source}': it is an {sv.causality}, "
                             "connections go from an output to an input")
        if dv.causality != "input":
            raise ValueError(f"cannot connect to '{destination}': it is an {dv.causality}, "
                             "connections go from an output to an input")
        if _vtype(sv) != _vtype(dv):
            raise ValueError(f"type mismatch: '{source}' is {sv.type}, '{destination}' is "
                             f"{dv.type}")
        if si == di:
            raise ValueError(f"'{source}' -> '{destination}': an instance cannot feed itself")
        self._feed(di, dv, f"connection from '{source}'")
        self.connections.append((si, sv.name, di, dv.name))
        return self

    def set_input(self, destination, values):
        """Feed an input from outside: a callable f(t), a scalar, a 1-D array sampled at the
        communication points (length n+1), or an (m, 2) array of (t, value) rows that is
        linearly interpolated."""
        di, dv = self._var(destination)
        if dv.causality != "input":
            raise ValueError(f"'{destination}' is an {dv.causality}, not an input")
        if not callable(values):
            arr = np.asarray(values, dtype=float)
            if arr.ndim > 2 or (arr.ndim == 2 and arr.shape[1] != 2):
                raise ValueError(f"input '{destination}': expected a callable, a scalar, a 1-D "
                                 f"array or (t, value) rows, got shape {arr.shape}")
            if arr.ndim == 2 and np.any(np.diff(arr[:, 0]) < 0):
                raise ValueError(f"input '{destination}': the table's times must not decrease")
            values = arr
        self._feed(di, dv, "an external input")
        self.inputs[(di, dv.name)] = values
        return self

    # -- ordering
    def order(self):
        """The Gauss-Seidel order (list of instance names), see the module docstring."""
        names = list(self.instances)
        fed = {inst for inst, _ in self.inputs}
        # the tie-break: instances fed from outside first, then the order of add()
        key = {n: (0 if n in fed else 1, i) for i, n in enumerate(names)}
        cost = {}  # (a, b) -> price of reading a's outputs one step late in b
        for si, sv, di, _ in self.connections:
            c = self.instances[si]["model"].cut_cost(sv)
            cost[(si, di)] = max(cost.get((si, di), 0), c)
        return _order(names, key, cost)

    def simulate(self, stop_time, step_size, **kwargs):
        return simulate(self, stop_time, step_size, **kwargs)


def _coerce(path, vtype, value):
    if vtype == "Real":
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ValueError(f"'{path}' is Real, got {value!r}") from None
    if vtype == "Boolean":
        if isinstance(value, (bool, np.bool_)) or value in (0, 1):
            return bool(value)
        raise ValueError(f"'{path}' is Boolean, got {value!r}")
    if isinstance(value, numbers.Integral) or (
            isinstance(value, numbers.Real) and float(value).is_integer()):
        return int(value)
    raise ValueError(f"'{path}' is Integer, got {value!r}")


def _sccs(nodes, succ):
    """Strongly connected components (Tarjan), each as a list of nodes."""
    index, low, stack, on, out = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in succ.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            out.append(comp)

    for v in nodes:
        if v not in index:
            visit(v)
    return out


def _order(nodes, key, cost, brute_force_max=8):
    """Order nodes so that edge (a, b) puts a before b where possible; inside a loop
    (strongly connected component) choose the order whose backward ("cut") edges cost
    least, ties broken by comparing the members' keys position by position."""
    succ = {}
    for a, b in cost:
        succ.setdefault(a, []).append(b)
    comps = _sccs(nodes, succ)
    comp_of = {n: i for i, c in enumerate(comps) for n in c}
    # order inside each component
    inner = []
    for comp in comps:
        if len(comp) == 1:
            inner.append(comp)
            continue
        members = set(comp)
        edges = {e: c for e, c in cost.items() if e[0] in members and e[1] in members}
        if len(comp) <= brute_force_max:
            def score(perm):
                pos = {n: i for i, n in enumerate(perm)}
                back = sum(c for (a, b), c in edges.items() if pos[a] > pos[b])
                return (back, [key[n] for n in perm])
            inner.append(list(min(itertools.permutations(sorted(comp, key=key.get)),
                                  key=score)))
        else:  # greedy: next the node whose still-unplaced feeders cost least to cut
            left, perm = set(comp), []
            while left:
                n = min(left, key=lambda m: (sum(c for (a, b), c in edges.items()
                                                 if b == m and a in left and a != m), key[m]))
                perm.append(n)
                left.discard(n)
            inner.append(perm)
    # components in topological order (Kahn), ties by their best key
    dag = {(comp_of[a], comp_of[b]) for a, b in cost if comp_of[a] != comp_of[b]}
    indeg = {i: 0 for i in range(len(comps))}
    for _, j in dag:
        indeg[j] += 1
    ckey = {i: min(key[n] for n in comps[i]) for i in range(len(comps))}
    ready = sorted((i for i in indeg if indeg[i] == 0), key=ckey.get)
    out = []
    while ready:
        i = ready.pop(0)
        out += inner[i]
        for a, b in sorted(dag):
            if a == i:
                indeg[b] -= 1
                if indeg[b] == 0:
                    ready.append(b)
                    ready.sort(key=ckey.get)
    return out


# --------------------------------------------------------------------------------------------
# instances


class _Slave:
    """One live FMU instance: fmpy's FMU2Slave plus the raw C functions for the hot loop."""

    def __init__(self, name, model, intercept=None, debug_logging=False):
        from fmpy.fmi2 import (FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE,
                               fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE)
        from fmpy import calloc, free

        self.name = name
        self.model = model
        self.log = collections.deque(maxlen=200)
        self.initialized = False
        self.last_status = _OK
        self.fmu = FMU2Slave(guid=model.md.guid, unzipDirectory=model.unzip_dir,
                             modelIdentifier=model.identifier, instanceName=name)
        self.component = None
        f = self.fmu._functions
        self.fns = f
        self.doStep = f["fmi2DoStep"] if intercept is None else intercept(f["fmi2DoStep"])
        self.setters = {"Real": f["fmi2SetReal"], "Integer": f["fmi2SetInteger"],
                        "Boolean": f["fmi2SetBoolean"]}
        self.getters = {"Real": f["fmi2GetReal"], "Integer": f["fmi2GetInteger"],
                        "Boolean": f["fmi2GetBoolean"]}
        log = self.log

        def logger(env, instance_name, status, category, message):
            label = _STATUS[status] if 0 <= status < len(_STATUS) else str(status)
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
        # by default log warnings and errors only: the categories the FMU declares whose
        # name says so (debug_logging=True: every category)
        cats = [c.name for c in model.md.logCategories
                if "warn" in c.name.lower() or "error" in c.name.lower()]
        try:
            self.fmu.instantiate(callbacks=cb, loggingOn=bool(debug_logging or cats))
        except Exception:
            self.fmu.freeLibrary()
            raise FMUError(name, "fmi2Instantiate", _ERROR, log=self.log,
                           hint="the FMU returned NULL") from None
        self.component = self.fmu.component
        _OPEN.add(id(self))
        self.states = None
        if cats and not debug_logging:
            arr = (ctypes.c_char_p * len(cats))(*[c.encode() for c in cats])
            self.fns["fmi2SetDebugLogging"](self.component, 1, len(cats), arr)

    def warnings(self):
        return [m for m in self.log if m.startswith("[Warning]")]

    def check(self, function, status, t=None, hint=""):
        self.last_status = status
        if status > _WARNING:
            raise FMUError(self.name, function, status, t, self.log, hint)

    def call(self, fname, *args, t=None):
        """Call an fmi2 function by name (raw, status checked)."""
        self.check(fname, self.fns[fname](self.component, *args), t)

    def set_values(self, vtype, names, values, t=None):
        """Set start values one by one, so that a refusal names its variable."""
        ctype = c_double if vtype == "Real" else c_int
        for name, value in zip(names, values):
            vr = (c_uint * 1)(self.model.variables[name].valueReference)
            status = self.setters[vtype](self.component, vr, 1, (ctype * 1)(ctype(value)))
            if status > _WARNING:
                self.check(f"fmi2Set{vtype}({name} = {value!r})", status, t)

    def free(self):
        """Terminate (when allowed) and free; never raises."""
        if self.component is None:
            return
        try:
            if self.states is not None:
                for st in self.states:
                    if st.value:
                        self.fns["fmi2FreeFMUstate"](self.component, byref(st))
            if self.initialized and self.last_status <= _WARNING:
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
                    self.fmu.freeLibrary()
                except Exception:  # pragma: no cover
                    pass


class _IO:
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


# --------------------------------------------------------------------------------------------
# external inputs


def _ext_values(path, spec, times):
    """Values of an external input at the communication points."""
    if callable(spec):
        return np.array([float(spec(t)) for t in times], dtype=float)
    if spec.ndim == 0:
        return np.full(len(times), float(spec))
    if spec.ndim == 1:
        if len(spec) != len(times):
            raise ValueError(
                f"input '{path}': a sampled array must have one value per communication "
                f"point ({len(times)} for this run), got {len(spec)}; or give (t, value) rows")
        return spec.astype(float)
    return np.interp(times, spec[:, 0], spec[:, 1])


# --------------------------------------------------------------------------------------------
# simulation


def simulate(system, stop_time, step_size, start_time=0.0, algorithm="gauss-seidel",
             order=None, outputs=None, rollback=False, max_retries=8, progress=None,
             debug_logging=False, stats=None):
    """Run a fixed-step co-simulation of ``system`` from start_time to stop_time.

    algorithm: "gauss-seidel" (default) or "jacobi"; order: explicit Gauss-Seidel order
    (list of instance names; default ``system.order()``); outputs: list of
    "<instance>.<variable>" to record (default: every output of every instance, in the order
    the instances were added); rollback/max_retries: step rejection on fmi2Discard (see the
    module docstring); progress: True/False, or None = a tqdm bar on a terminal when the run
    is expected to take longer than about 3 s; debug_logging: log every category of the
    FMUs (default: only their warning and error categories; warnings logged during the run
    are repeated as one Python RuntimeWarning at the end);
    stats: optional dict that receives run statistics (order, steps, retries, substeps,
    wall_time) and ``log``: {instance: the FMU's log messages, e.g. its warnings}.

    Returns a numpy structured array with a ``time`` column and one column per recorded
    variable; row k holds the values at t_k = start_time + k*step_size.
    """
    if not isinstance(system, System):
        raise TypeError("simulate: the first argument must be a System")
    if not system.instances:
        raise ValueError("the system has no instances")
    algorithm = str(algorithm).lower().replace("_", "-")
    if algorithm in ("gs", "gaussseidel"):
        algorithm = "gauss-seidel"
    if algorithm not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"algorithm {algorithm!r}: use 'gauss-seidel' or 'jacobi'")
    h = float(step_size)
    t0, tend = float(start_time), float(stop_time)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"step_size = {step_size!r}: must be a positive number")
    if not (math.isfinite(t0) and math.isfinite(tend) and tend > t0):
        raise ValueError(f"stop_time = {stop_time!r} must be greater than start_time = "
                         f"{start_time!r}")
    n = int(round((tend - t0) / h))
    if n < 1 or abs(n * h - (tend - t0)) > 1e-9 * max(1.0, abs(tend - t0)):
        raise ValueError(f"stop_time - start_time = {tend - t0!r} is not a multiple of "
                         f"step_size = {h!r}")

    names = list(system.instances)
    if order is None:
        order = system.order()
    else:
        order = list(order)
        if sorted(order) != sorted(names):
            raise ValueError(f"order={order}: must list every instance once ({names})")
    if rollback:
        for nm in names:
            if not system.instances[nm]["model"].can_rollback:
                raise ValueError(f"rollback=True: instance '{nm}' "
                                 f"({system.instances[nm]['model'].identifier}) cannot get "
                                 "and set its FMU state")

    # recorded variables
    if outputs is None:
        rec = [(nm, v.name) for nm in names
               for v in system.instances[nm]["model"].md.modelVariables
               if v.causality == "output" and _vtype(v) in ("Real", "Integer", "Boolean")]
    else:
        rec = []
        for p in ([outputs] if isinstance(outputs, str) else outputs):
            inst, v = system._var(p)
            rec.append((inst, v.name))
    if len(set(rec)) != len(rec):
        raise ValueError("outputs: a variable is listed twice")
    # the result (and the external inputs) are held in memory: refuse what cannot fit
    # before instantiating anything (a typo in the step size, e.g. 1e-9 for 1e-3)
    need = 8.0 * (n + 1) * (len(rec) + len(system.inputs) + 2)
    avail = _physical_memory()
    if avail is not None and need > 0.5 * avail:
        raise ValueError(
            f"{n} steps of {h:g} s recording {len(rec)} variables need about "
            f"{need / 2**30:.3g} GiB, more than half of this machine's memory "
            f"({avail / 2**30:.3g} GiB): use a larger step_size, a shorter run or fewer "
            "outputs")
    times = t0 + h * np.arange(n + 1)

    # value slots: every variable that is recorded, connected or fed from outside
    slot = {}

    def slot_of(key):
        if key not in slot:
            slot[key] = len(slot)
        return slot[key]

    for key in rec:
        slot_of(key)
    for si, sv, di, dv in system.connections:
        slot_of((si, sv))
    ext_keys = sorted(system.inputs, key=lambda k: (names.index(k[0]), k[1]))
    ext_slots = np.array([slot_of(k) for k in ext_keys], dtype=np.intp)
    ext_vals = []
    for key in ext_keys:
        vals = _ext_values(f"{key[0]}.{key[1]}", system.inputs[key], times)
        v = system.instances[key[0]]["model"].variables[key[1]]
        ext_vals.append(vals if _vtype(v) == "Real" else np.round(vals))
    ext = np.column_stack(ext_vals) if ext_vals else np.zeros((n + 1, 0))

    slaves = {}
    t_wall = _time.perf_counter()
    try:
        # instantiate in add order
        for nm in names:
            cfg = system.instances[nm]
            slaves[nm] = _Slave(nm, cfg["model"], cfg["intercept"], debug_logging)
        plans = {}
        fed = set(system.inputs) | {(c[2], c[3]) for c in system.connections}
        rec_set = set(rec)
        for nm in names:
            s = slaves[nm]
            model = s.model
            sets, gets = {}, {}
            for si, sv, di, dv in system.connections:
                if di == nm:
                    v = model.variables[dv]
                    sets.setdefault(_vtype(v), []).append((v, slot[(si, sv)]))
            for key in ext_keys:
                if key[0] == nm:
                    v = model.variables[key[1]]
                    sets.setdefault(_vtype(v), []).append((v, slot[key]))
            for key, sl in slot.items():
                # outputs (and other read-only variables) are read after each step; fed
                # inputs are set, and read back only when recorded
                if key[0] == nm and (key not in fed or key in rec_set):
                    v = model.variables[key[1]]
                    gets.setdefault(_vtype(v), []).append((v, sl))
            plans[nm] = (
                [_IO(s.setters[t], t, [a for a, _ in l], [b for _, b in l])
                 for t, l in sets.items()],
                [_IO(s.getters[t], t, [a for a, _ in l], [b for _, b in l])
                 for t, l in gets.items()],
            )
        vals = np.zeros(len(slot))
        # start values of connected inputs' sources are unknown until initialised: use the
        # destinations' own start values meanwhile
        for si, sv, di, dv in system.connections:
            st = system.instances[di]["start"].get(dv)
            if st is None:
                st = system.instances[di]["model"].variables[dv].start
            try:
                vals[slot[(si, sv)]] = float(st) if st is not None else 0.0
            except ValueError:
                vals[slot[(si, sv)]] = float(st.lower() == "true")
        vals[ext_slots] = ext[0]

        # initialise in the stepping order
        for nm in order:
            s = slaves[nm]
            cfg = system.instances[nm]
            by_type = {}
            for var, value in cfg["start"].items():
                by_type.setdefault(_vtype(s.model.variables[var]), []).append((var, value))
            for vtype, items in by_type.items():
                s.set_values(vtype, [a for a, _ in items], [b for _, b in items])
            s.call("fmi2SetupExperiment", 0, c_double(0.0), c_double(t0), 1, c_double(tend),
                   t=t0)
            s.call("fmi2EnterInitializationMode", t=t0)
            s.initialized = True
            for io in plans[nm][0]:
                _set(s, io, vals, t0)
            s.call("fmi2ExitInitializationMode", t=t0)
            for io in plans[nm][1]:
                _get(s, io, vals, t0)

        rec_slots = np.array([slot[k] for k in rec], dtype=np.intp)
        out = np.empty((n + 1, len(rec)))
        out[0] = vals[rec_slots]
        seq = [(slaves[nm], plans[nm][0], plans[nm][1]) for nm in order]
        info = {"order": list(order), "steps": n, "retries": 0, "substeps": 0}
        _run_steps(seq, vals, out, rec_slots, ext, ext_slots, times, h,
                   algorithm == "jacobi", rollback, int(max_retries), progress, info)
        info["wall_time"] = _time.perf_counter() - t_wall
        if stats is not None:
            stats.update(info)
    finally:
        for nm in reversed(names):
            if nm in slaves:
                slaves[nm].free()
        if stats is not None:
            stats["log"] = {nm: list(sl.log) for nm, sl in slaves.items()}
    warned = [(nm, sl.warnings()) for nm, sl in slaves.items() if sl.warnings()]
    if warned:
        _warnings.warn("FMU warnings during the co-simulation: " + "; ".join(
            f"instance '{nm}': {w[0]}" + (f" (and {len(w) - 1} more)" if len(w) > 1 else "")
            for nm, w in warned), RuntimeWarning, stacklevel=2)

    # structured result
    dtypes = [("time", np.float64)]
    for inst, var in rec:
        vt = _vtype(system.instances[inst]["model"].variables[var])
        dtypes.append((f"{inst}.{var}", {"Real": np.float64, "Integer": np.int32,
                                         "Boolean": np.bool_}[vt]))
    result = np.empty(n + 1, dtype=dtypes)
    result["time"] = times
    for j, (inst, var) in enumerate(rec):
        col = out[:, j]
        result[f"{inst}.{var}"] = col if dtypes[j + 1][1] is np.float64 else (
            col != 0 if dtypes[j + 1][1] is np.bool_ else np.round(col))
    return result


def _physical_memory():
    """Bytes of physical memory, or None where the OS does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return None


def _set(s, io, vals, t):
    io.buf[:] = vals[io.slots]
    st = io.fn(s.component, io.vr, io.n, io.ptr)
    if st > _WARNING:
        s.check(f"fmi2Set{io.vtype}({', '.join(io.names)})", st, t)


def _get(s, io, vals, t):
    st = io.fn(s.component, io.vr, io.n, io.ptr)
    if st > _WARNING:
        s.check(f"fmi2Get{io.vtype}({', '.join(io.names)})", st, t)
    vals[io.slots] = io.buf


class _Discard(Exception):
    def __init__(self, slave, t, h):
        self.slave, self.t, self.h = slave, t, h


def _run_steps(seq, vals, out, rec_slots, ext, ext_slots, times, h, jacobi, rollback,
               max_retries, progress, info):
    """The stepping loop (the only place where time advances). seq: [(slave, sets, gets)] in
    order; vals: current value of every slot; out[k] receives vals[rec_slots] at t_k."""
    n = len(times) - 1
    tlist = times.tolist()
    no_prior = 0 if rollback else 1
    bar = None
    auto = progress is None
    if progress is True:
        bar = _make_bar(n, 0)
    wall0 = _time.perf_counter()
    next_check = 256

    # Gauss-Seidel: each instance is one group (set, step, get, then the next instance);
    # Jacobi: all instances form one group (all set from the values at t, all step, all get).
    groups = [seq] if jacobi else [[entry] for entry in seq]

    def sweep(t, hh):
        """One sweep over [t, t + hh) with the current slot values."""
        for group in groups:
            for s, sets, gets in group:
                for io in sets:
                    io.buf[:] = vals[io.slots]
                    st = io.fn(s.component, io.vr, io.n, io.ptr)
                    if st > 1:
                        s.check(f"fmi2Set{io.vtype}({', '.join(io.names)})", st, t)
            for s, sets, gets in group:
                st = s.doStep(s.component, t, hh, no_prior)
                if st > 1:
                    if st == 2 and rollback:
                        raise _Discard(s, t, hh)
                    s.check("fmi2DoStep", st, t, _hint(st, t, hh))
            for s, sets, gets in group:
                for io in gets:
                    st = io.fn(s.component, io.vr, io.n, io.ptr)
                    if st > 1:
                        s.check(f"fmi2Get{io.vtype}({', '.join(io.names)})", st, t + hh)
                    vals[io.slots] = io.buf

    if rollback:
        from fmpy.fmi2 import fmi2FMUstate
        for s, _, _ in seq:
            s.states = [fmi2FMUstate() for _ in range(max_retries + 1)]

    def save(level, t):
        for s, _, _ in seq:
            s.call("fmi2GetFMUstate", byref(s.states[level]), t=t)
        return vals.copy()

    def restore(level, saved, t):
        for s, _, _ in seq:
            s.call("fmi2SetFMUstate", s.states[level], t=t)
        vals[:] = saved

    def refine(t, hh, level):
        """Redo [t, t + hh) as two halves, each halved again on discard. The external
        inputs keep the macro step's values (zero-order hold over the macro step)."""
        if level > max_retries:
            raise _Discard(None, t, hh)
        half = hh / 2
        for j in range(2):
            ts = t + j * half
            saved = save(level, ts)
            info["substeps"] += 1
            try:
                sweep(ts, half)
            except _Discard:
                info["retries"] += 1
                restore(level, saved, ts)
                refine(ts, half, level + 1)

    try:
        for k in range(n):
            t = tlist[k]
            if len(ext_slots):
                vals[ext_slots] = ext[k]
            if rollback:
                saved = save(0, t)
                try:
                    sweep(t, h)
                except _Discard as d:
                    info["retries"] += 1
                    restore(0, saved, t)
                    try:
                        refine(t, h, 1)
                    except _Discard as d2:
                        s = d.slave
                        raise FMUError(s.name, "fmi2DoStep", _DISCARD, d2.t, s.log,
                                       f"still discarded with step {d2.h:.3g} after "
                                       f"{max_retries} halvings of {h:.3g}") from None
            else:
                sweep(t, h)
            out[k + 1] = vals[rec_slots]
            if k == next_check:
                next_check += 256
                if bar is not None:
                    bar.update(k + 1 - bar.n)
                elif auto:
                    elapsed = _time.perf_counter() - wall0
                    if elapsed * n / (k + 1) > 3.0 and sys.stderr.isatty():
                        bar = _make_bar(n, k + 1)
                        auto = False
        if bar is not None:
            bar.update(n - bar.n)
    finally:
        if bar is not None:
            bar.close()


def _hint(status, t, h):
    if status == _DISCARD:
        return "the FMU rejected the step; simulate(..., rollback=True) retries it with smaller steps"
    return f"step [{t:.12g}, {t + h:.12g})"


def _make_bar(total, initial):
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, unit="step", desc="co-simulation",
                leave=False, mininterval=0.5)


# --------------------------------------------------------------------------------------------
# CSV


def write_csv(result, path):
    """Write a structured result array as CSV: a header row of quoted names, then one row
    per sample; floats in their shortest round-trip form, booleans as 0/1."""
    names = result.dtype.names
    cols = []
    for nm in names:
        col = result[nm]
        if col.dtype == np.bool_ or np.issubdtype(col.dtype, np.integer):
            cols.append(col.astype(np.int64).tolist())
        else:
            cols.append(col.astype(np.float64).tolist())
    with open(path, "w", newline="") as f:
        f.write(",".join(f'"{nm}"' for nm in names) + "\n")
        f.writelines(",".join(map(str, row)) + "\n" for row in zip(*cols))
    return path


def read_csv(path):
    """Read a CSV with a header row into a structured float array (names unquoted)."""
    with open(path) as f:
        header = f.readline().strip()
    names = [h.strip().strip('"') for h in header.split(",")]
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", UserWarning)  # "input contained no data": below
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        raise ValueError(f"{path}: no data rows after the header")
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {len(names)} header names but {data.shape[1]} columns")
    out = np.empty(len(data), dtype=[(nm, np.float64) for nm in names])
    for j, nm in enumerate(names):
        out[nm] = data[:, j]
    return out
