"""The system description: named FMU instances, their connections, external inputs and
start values, checked as they are given (a ``ValueError`` names the variable to fix)."""

from __future__ import annotations

import numbers
import os

import numpy as np

from .fmu import extracted
from .fmu import vtype as _vtype
from .ordering import order_nodes

__all__ = ["System"]


def _split(path):
    if not isinstance(path, str) or "." not in path:
        raise ValueError(f"'{path}': expected '<instance>.<variable>', e.g. 'plant.x'")
    inst, var = path.split(".", 1)
    return inst, var


class System:
    """A set of named FMU instances, their connections and external inputs.

    ``add(name, fmu_path, start_values=None)``, ``connect("a.y", "b.u")``,
    ``set_input("b.w", values)``; then ``simulate(system, ...)`` (or ``system.simulate``).
    The FMU files are read and extracted once per process (``aspifmu.cosim.fmu.extracted``);
    instances are created per simulation.
    """

    def __init__(self):
        self._models = {}          # abs path -> ExtractedFMU
        self.instances = {}        # name -> dict(model, start, intercept)
        self.connections = []      # (src_inst, src_var, dst_inst, dst_var)
        self.inputs = {}           # (inst, var) -> external input spec
        self._fed = {}             # (inst, var) -> description of what feeds it

    # -- context manager (the extracted files are the process's: nothing to release)
    def close(self):
        pass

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
            model = self._models[key] = extracted(key)
        if model.only_once:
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
        """Feed an input from outside: a callable f(t) (given the whole time grid first, see
        ``aspifmu.cosim.inputs``), a scalar, a 1-D array sampled at the communication
        points (length n+1), or an (m, 2) array of (t, value) rows that is linearly
        interpolated."""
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
        """The Gauss-Seidel order (list of instance names), see ``aspifmu.cosim.ordering``."""
        names = list(self.instances)
        fed = {inst for inst, _ in self.inputs}
        # the tie-break: instances fed from outside first, then the order of add()
        key = {n: (0 if n in fed else 1, i) for i, n in enumerate(names)}
        cost = {}  # (a, b) -> price of reading a's outputs one step late in b
        for si, sv, di, _ in self.connections:
            c = self.instances[si]["model"].cut_cost(sv)
            cost[(si, di)] = max(cost.get((si, di), 0), c)
        return order_nodes(names, key, cost)

    def simulate(self, stop_time, step_size, **kwargs):
        """``aspifmu.cosim.simulate(self, stop_time, step_size, **kwargs)``."""
        from .master import simulate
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
