"""Running an SSP 1.0 archive (e.g. ``aspifmu ssp``'s closed loop) with this master.

``simulate_ssp("closed_loop.ssp")`` reads the archive with ``fmpy.ssp`` (which validates
``SystemStructure.ssd`` and every ``.ssv`` against the SSP schemas fmpy ships), builds a
`System` of its components (FMUs extracted from the archive), their parameter bindings
as start values and its connections, and runs it over the archive's experiment: the stop
time of ``DefaultExperiment`` and the step of OMSimulator's ``FixedStepMaster``
annotation (SSP 1.0 has no step size of its own).

Signal sources -- components without inputs, such as the reference FMU -- are stepped
after the components they feed, so that those read the source's output at t_k over the
step [t_k, t_k+1), exactly as they read an external input (``set_input``) evaluated at
t_k; the rest of the order is ``System.order()``'s.
"""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path

from .master import simulate
from .system import System

__all__ = ["load_ssp", "simulate_ssp", "ssp_experiment"]

_OMS_STEP = ("{http://ssp-standard.org/SSP1/SystemStructureDescription}System",
             "{https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd}FixedStepMaster")


def _value(kind: str, text: str):
    if kind == "Real":
        return float(text)
    if kind == "Integer":
        return int(text)
    if kind == "Boolean":
        return text.strip().lower() in ("true", "1")
    raise ValueError(f"parameter type {kind}: only Real, Integer and Boolean are supported")


def ssp_experiment(path: str | os.PathLike) -> tuple[float, float, float | None]:
    """``(start_time, stop_time, step_size)`` of the archive; the step is None when it
    carries no ``oms:FixedStepMaster`` annotation."""
    from lxml import etree

    with zipfile.ZipFile(path) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    ssd = "{http://ssp-standard.org/SSP1/SystemStructureDescription}"
    experiment = root.find(f"{ssd}DefaultExperiment")
    start = float(experiment.get("startTime", 0.0)) if experiment is not None else 0.0
    stop = float(experiment.get("stopTime")) if experiment is not None and experiment.get("stopTime") else None
    master = root.find(f"{_OMS_STEP[0]}//{_OMS_STEP[1]}")
    step = float(master.get("stepSize")) if master is not None and master.get("stepSize") else None
    return start, stop, step


def load_ssp(path: str | os.PathLike, directory: str | os.PathLike) -> System:
    """The `System` of the archive's top-level components and connections; the FMUs are
    copied out of the archive into ``directory``.

    Raises
    ------
    ValueError
        For elements this master cannot run (nested systems, signal dictionaries,
        parameter mappings, connections with a transformation or to the system's own
        connectors).
    """
    from fmpy.ssp.ssd import Component, read_ssd

    ssd = read_ssd(str(path))  # validates against fmpy's SSP schemas
    root = ssd.system
    system = System()
    with zipfile.ZipFile(path) as zf:
        for element in root.elements:
            if not isinstance(element, Component):
                raise ValueError(f"{element.name}: only FMU components are supported, not {type(element).__name__}")
            start = {}
            for binding in element.parameterBindings:
                if binding.parameterMapping:
                    raise ValueError(f"{element.name}: parameter mappings are not supported")
                prefix = binding.prefix or ""
                for parameter_set in binding.parameterValues:
                    for p in parameter_set.parameters:
                        name = p.name[len(prefix):] if prefix and p.name.startswith(prefix) else p.name
                        start[name] = _value(p.type, p.value)
            fmu = Path(directory) / f"{element.name}.fmu"
            fmu.write_bytes(zf.read(element.source))
            system.add(element.name, str(fmu), start_values=start)
    for c in root.connections:
        if not c.startElement or not c.endElement:
            raise ValueError(f"connection {c.startConnector} -> {c.endConnector}: connections to the "
                             "system's own connectors are not supported")
        if getattr(c, "linearTransformation", None) is not None:
            raise ValueError(f"connection {c.startElement}.{c.startConnector}: transformations are not supported")
        system.connect(f"{c.startElement}.{c.startConnector}", f"{c.endElement}.{c.endConnector}")
    return system


def _sources_last(system: System) -> list[str]:
    fed = {destination for _source, _output, destination, _input in system.connections}
    order = system.order()
    return [n for n in order if n in fed] + [n for n in order if n not in fed]


def simulate_ssp(path: str | os.PathLike, stop_time: float | None = None, step_size: float | None = None,
                 **kwargs):
    """Runs the archive; ``stop_time`` and ``step_size`` default to its experiment.

    Other keyword arguments go to `simulate` (``algorithm``, ``outputs``...).

    Returns
    -------
    numpy structured array
        As `simulate`: ``time`` and ``"<component>.<variable>"`` columns.

    Raises
    ------
    ValueError
        If the archive names no step size and none is given.
    """
    start, stop, step = ssp_experiment(path)
    stop_time = stop if stop_time is None else stop_time
    step_size = step if step_size is None else step_size
    if stop_time is None or step_size is None:
        raise ValueError(f"{path}: the archive gives no {'stop time' if stop_time is None else 'step size'}; "
                         "pass it to simulate_ssp")
    with tempfile.TemporaryDirectory(prefix="aspifmu-ssp-") as tmp:
        with load_ssp(path, tmp) as system:
            kwargs.setdefault("order", _sources_last(system))
            return simulate(system, stop_time, step_size, start_time=start, **kwargs)
