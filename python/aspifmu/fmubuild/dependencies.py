"""Which inputs each output depends on at initialisation, found by running the model.

FMI 2.0 ``<InitialUnknowns>`` without ``dependencies`` means "depends on every known",
which makes an importer see an algebraic loop wherever two FMUs feed each other (the
plant's x feeds the controller, whose v feeds the plant). The dependencies are read off
the model itself: its ``initialize`` (through the table-reader library) is evaluated at
start values and at several pseudo-random input points, each input is moved in turn,
and an output that changes depends on that input. An input whose move makes
``initialize`` refuse is counted as a dependency of every output (conservative). The
parameters (the knowns with ``initial="exact"``) are all listed, without probing: a
dependency that is declared but absent is harmless, a missing one is not.
"""
from __future__ import annotations

import ctypes
import math
import os
import random

from .table import ModelInfo, Variable, open_table

__all__ = ["initial_dependencies"]

_RESET = ctypes.CFUNCTYPE(None, ctypes.c_void_p)
_INITIALIZE = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.c_void_p, ctypes.c_double, ctypes.c_char_p, ctypes.c_size_t)
_CTYPE = {"Real": ctypes.c_double, "Integer": ctypes.c_int, "Boolean": ctypes.c_int}
_N_POINTS = 8      # input points besides the start values
_MSG_SIZE = 512


class _Model:
    """A data block of the model and its reset/initialize, as the glue drives them."""

    def __init__(self, interface, info: ModelInfo):
        self.info = info
        self.reset = _RESET(interface.reset)
        self.initialize = _INITIALIZE(interface.initialize)
        self.data = ctypes.create_string_buffer(info.data_size)
        self.msg = ctypes.create_string_buffer(_MSG_SIZE)

    def _cell(self, v: Variable):
        return _CTYPE[v.type].from_buffer(self.data, v.offset)

    def outputs(self, inputs: dict[str, float]) -> tuple | None:
        """The outputs after initialisation with ``inputs`` (the rest at start values),
        or None when initialize refuses."""
        ctypes.memset(self.data, 0, self.info.data_size)
        for v in self.info.variables:
            self._cell(v).value = v.start if v.type == "Real" else int(v.start)
        self.reset(self.data)
        for v in self.info.variables:
            if v.name in inputs:
                self._cell(v).value = inputs[v.name]
        if self.initialize(self.data, 0.0, self.msg, _MSG_SIZE) == 2:
            return None
        return tuple(self._cell(v).value for v in self.info.variables if v.causality == "output")


def _same(a, b) -> bool:
    return a == b or (isinstance(a, float) and isinstance(b, float) and math.isnan(a) and math.isnan(b))


def initial_dependencies(library: str | os.PathLike, info: ModelInfo) -> dict[str, list[str]]:
    """Output name -> names of the knowns (inputs found by probing, every parameter) it
    depends on at initialisation, for ``<InitialUnknowns>``.

    Raises
    ------
    RuntimeError
        If initialize refuses the start values (the model's defaults must initialise).
    """
    inputs = [v for v in info.variables if v.causality == "input"]
    outputs = [v.name for v in info.variables if v.causality == "output"]
    parameters = [v.name for v in info.variables if v.causality == "parameter"]
    found: dict[str, set[str]] = {name: set() for name in outputs}
    rng = random.Random(20141)  # a fixed seed: the same XML from every build
    with open_table(library) as (_lib, interface):
        model = _Model(interface, info)
        start = {v.name: float(v.start) for v in inputs}
        if model.outputs(start) is None:
            raise RuntimeError(f"{info.identifier}: initialize refuses the start values: "
                               f"{model.msg.value.decode(errors='replace')}")
        points = [start] + [{v.name: rng.choice((-1.0, 1.0)) * 10.0 ** rng.uniform(-2.0, 1.5) for v in inputs}
                            for _ in range(_N_POINTS)]
        for point in points:
            base = model.outputs(point)
            if base is None:
                continue  # a point the model refuses says nothing
            for v in inputs:
                for moved in (point[v.name] + 0.37 * (1.0 + abs(point[v.name])),
                              point[v.name] - 1.9 * (1.0 + abs(point[v.name]))):
                    changed = model.outputs({**point, v.name: moved})
                    for name, b, c in zip(outputs, base, changed or base, strict=False):
                        if changed is None or not _same(b, c):
                            found[name].add(v.name)
    order = {v.name: i for i, v in enumerate(info.variables)}
    return {name: sorted(found[name] | set(parameters), key=order.__getitem__) for name in outputs}
