"""FMI 3.0 ``modelDescription.xml`` and ``sources/buildDescription.xml``, generated from the
same variable table as the FMI 2.0 description.

The FMI 3.0 variables over the table, as the glue maps them (``fmi3_glue.h``):

* value references are unique across types: FMI 3.0 value reference = type base + the
  table's (FMI 2.0) value reference, bases Float64 0, Int32 ``VR_STRIDE``, Boolean
  ``2 VR_STRIDE``; the independent variable ``time`` is ``VR_TIME``;
* the rows ``name[1]`` ... ``name[n]`` form one array variable ``name`` of fixed size n
  (``<Dimension start="n"/>``) with the value reference of ``name[1]``. The sizes are the
  capacities of the model data (16 plays, 8 shifts, 8 steps), and a count parameter
  (``nPlay``, ``nShift``, ``nSteps``) says how many elements are in use, as in FMI 2.0:
  structural parameters would make the data and the state blob variable-sized, which the
  glue's no-allocation-after-instantiation and fixed-size-blob rules exclude
  (docs/fmi3.md).
"""
from __future__ import annotations

import dataclasses
import re
from xml.sax.saxutils import quoteattr

from .description import format_real, header_lines
from .metadata import LICENSE_ID, copyright_notice, package_version
from .table import ModelInfo, Variable

__all__ = ["FMI3_TYPES", "VR_STRIDE", "VR_TIME", "Fmi3Variable", "build_description_xml", "fmi3_variables",
           "model_description3_xml"]

VR_STRIDE = 10000          # FMI3_VR_STRIDE of fmi3_glue.h
VR_TIME = 3 * VR_STRIDE    # FMI3_VR_TIME
FMI3_TYPES = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean"}
_TYPE_BASE = {"Real": 0, "Integer": VR_STRIDE, "Boolean": 2 * VR_STRIDE}
_ELEMENT = re.compile(r"(.+)\[(\d+)\]")


@dataclasses.dataclass(frozen=True)
class Fmi3Variable:
    """One FMI 3.0 variable: a scalar row of the table or an array of rows."""

    name: str
    vr: int
    elements: tuple[Variable, ...]   # the rows, by element index
    array: bool

    @property
    def first(self) -> Variable:
        return self.elements[0]

    @property
    def type(self) -> str:
        return FMI3_TYPES[self.first.type]


def _array_description(elements: tuple[Variable, ...]) -> str:
    """The elements' common description with their index written i (``... operator i``)."""
    texts = {re.sub(rf"\b{k}\b", "i", v.description, count=1) for k, v in enumerate(elements, start=1)}
    return texts.pop() if len(texts) == 1 else elements[0].description


def fmi3_variables(info: ModelInfo) -> list[Fmi3Variable]:
    """The FMI 3.0 variables in table order (an array where its element [1] is).

    Raises
    ------
    RuntimeError
        If the rows of an array disagree in type, causality, variability or unit, or its
        indices are not 1..n (the glue refuses such a table at instantiation).
    """
    groups: dict[str, dict[int, Variable]] = {}
    for v in info.variables:
        m = _ELEMENT.fullmatch(v.name)
        if m:
            elements = groups.setdefault(m.group(1), {})
            if int(m.group(2)) in elements:
                raise RuntimeError(f"{info.identifier}: {v.name} appears twice")
            elements[int(m.group(2))] = v
    result = []
    for v in info.variables:
        m = _ELEMENT.fullmatch(v.name)
        if not m:
            result.append(Fmi3Variable(v.name, _TYPE_BASE[v.type] + v.vr, (v,), False))
            continue
        if m.group(2) != "1":
            continue
        rows = groups[m.group(1)]
        elements = tuple(rows[k] for k in sorted(rows))
        if sorted(rows) != list(range(1, len(rows) + 1)) or len({(e.type, e.causality, e.variability, e.unit)
                                                                   for e in elements}) != 1:
            raise RuntimeError(f"{info.identifier}: the rows {m.group(1)}[...] do not form an array "
                               "(indices 1..n, one type, causality, variability and unit)")
        result.append(Fmi3Variable(m.group(1), _TYPE_BASE[v.type] + v.vr, elements, True))
    if sum(len(f.elements) for f in result) != len(info.variables):
        raise RuntimeError(f"{info.identifier}: an array of the table has no element [1]")
    return result


def _start(v: Variable) -> str:
    if v.type == "Real":
        return format_real(v.start)
    if v.type == "Integer":
        return str(int(v.start))
    return "true" if v.start else "false"


def model_description3_xml(info: ModelInfo, initial_dependencies: dict[str, list[str]]) -> str:
    """``modelDescription.xml`` (FMI 3.0 co-simulation) of the table ``info``.

    Parameters
    ----------
    info : ModelInfo
        The table read from the compiled model.
    initial_dependencies : dict
        Output name -> names of the rows it depends on at initialisation
        (`aspifmu.fmubuild.dependencies.initial_dependencies`), written as the value
        references of their FMI 3.0 variables.
    """
    q = quoteattr
    variables = fmi3_variables(info)
    of_row = {e.name: f for f in variables for e in f.elements}
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f"<!-- Generated by aspifmu.fmubuild (python build.py, FMI 3.0) from the variable table "
        f"compiled from fmu_src/{info.identifier}/model.c. Do not edit: change the table and rebuild. -->",
        f'<fmiModelDescription fmiVersion="3.0" modelName={q(info.identifier)} instantiationToken={q(info.guid)}',
        f"  description={q(info.description)} version={q(package_version())}",
        f"  copyright={q(copyright_notice())}",
        f"  license={q(LICENSE_ID + '; the text is documentation/LICENSE.txt')}",
        '  generationTool="aspifmu build.py" variableNamingConvention="structured">',
        f'  <CoSimulation modelIdentifier={q(info.identifier)} needsExecutionTool="false"',
        '    canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true"',
        '    providesDirectionalDerivatives="false" providesAdjointDerivatives="false"',
        '    providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true"',
        '    maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false"',
        '    canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="false"',
        '    providesEvaluateDiscreteStates="false"/>',
    ]
    lines += header_lines(info, {v.unit for v in info.variables if v.unit} | {"s"}, api="fmi3")  # s: of time
    lines.append("  <ModelVariables>")
    lines.append(f'    <Float64 name="time" valueReference="{VR_TIME}" causality="independent" '
                 'variability="continuous" unit="s" description="simulation time"/>')
    for f in variables:
        v = f.first
        attrs = (f"name={q(f.name)} valueReference=\"{f.vr}\" "
                 f"description={q(_array_description(f.elements) if f.array else v.description)} "
                 f"causality=\"{v.causality}\" variability=\"{v.variability}\"")
        if v.causality == "parameter":
            attrs += ' initial="exact"'
        elif v.causality in ("output", "local"):
            attrs += ' initial="calculated"'
        if v.type == "Real" and v.unit:
            attrs += f" unit={q(v.unit)}"
        if v.causality in ("parameter", "input"):
            attrs += f' start="{" ".join(_start(e) for e in f.elements)}"'
        if f.array:
            lines.append(f"    <{f.type} {attrs}><Dimension start=\"{len(f.elements)}\"/></{f.type}>")
        else:
            lines.append(f"    <{f.type} {attrs}/>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    outputs = [f for f in variables if f.first.causality == "output"]
    # outputs are computed by doStep only: no direct feedthrough from any input
    lines += [f'    <Output valueReference="{f.vr}" dependencies=""/>' for f in outputs]
    for f in outputs:
        deps = list(dict.fromkeys(of_row[n].vr for e in f.elements for n in initial_dependencies[e.name]))
        lines.append(f'    <InitialUnknown valueReference="{f.vr}" dependencies="{" ".join(map(str, deps))}"/>')
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


def build_description_xml(model_id: str, c_files: list[str]) -> str:
    """``sources/buildDescription.xml`` (FMI 3.0): the C files an importer compiles, C99,
    with the FMU's flat ``sources/`` as include folder (the FMI headers are in it)."""
    q = quoteattr
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             '<fmiBuildDescription fmiVersion="3.0">',
             f"  <BuildConfiguration modelIdentifier={q(model_id)}>",
             '    <SourceFileSet language="C99">']
    lines += [f"      <SourceFile name={q(name)}/>" for name in c_files]
    lines += ["    </SourceFileSet>", "  </BuildConfiguration>", "</fmiBuildDescription>"]
    return "\n".join(lines) + "\n"
