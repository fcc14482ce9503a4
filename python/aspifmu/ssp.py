"""The closed loop as an SSP 1.0 archive (System Structure and Parameterization).

``write_ssp("closed_loop.ssp", preset="paper")`` writes one archive that any SSP tool
(OMSimulator, OMEdit, fmpy.ssp...) opens as the paper's closed loop::

    reference (AspiReference) --xd, dxd--> controller (AspiController) --v--> plant (AspiActuator)
                                                     ^------------------- x -------------'

* ``SystemStructure.ssd``: the three FMUs as components (``resources/<Id>.fmu``) with their
  inputs and outputs as connectors, the four connections, and the experiment: start and
  stop time in ``DefaultExperiment`` and the communication step in the annotation
  OMSimulator reads (``oms:FixedStepMaster stepSize``), since SSP 1.0's DefaultExperiment
  has no step size; DefaultExperiment carries OMSimulator's result settings
  (``oms:SimulationInformation resultFile=...``), without which it warns of deprecated content.
* ``resources/<component>.ssv``: the preset's start values of each component as a
  parameter set, bound to the component (``ParameterBinding source=...``). The
  controller's inputs start at the values they are connected to at t = 0 (``x`` at the
  plant's ``x0``, ``xd`` and ``dxd`` at the reference's), so that a master that
  initialises the controller before its sources still starts the loop where it starts.

The FMUs may be FMI 2.0 or FMI 3.0 (``fmi_version``, ``aspifmu ssp --fmi-version 3``):
FMI 3.0's Float64 and Int32 connectors and parameters are SSP's Real and Integer. The
reference's step tables are arrays in FMI 3.0, which a parameter set cannot bind element by
element here: a preset with a ``steps`` reference needs the FMI 2.0 FMUs.

`aspifmu.cosim.ssp` runs such an archive.
"""
from __future__ import annotations

import os
import tempfile
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

from .fmubuild.archive import zip_add

__all__ = ["COMPONENTS", "CONNECTIONS", "component_start_values", "write_ssp"]

# FMI 3.0 variable types -> SSP 1.0's (SSP names the FMI 2.0 ones)
_SSP_TYPES = {"Float64": "Real", "Int32": "Integer"}

# component name -> model identifier
COMPONENTS = {"reference": "AspiReference", "controller": "AspiController", "plant": "AspiActuator"}
# (start component, connector) -> (end component, connector)
CONNECTIONS = [(("reference", "xd"), ("controller", "xd")), (("reference", "dxd"), ("controller", "dxd")),
               (("plant", "x"), ("controller", "x")), (("controller", "v"), ("plant", "v"))]

_NS = {
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssv": "http://ssp-standard.org/SSP1/SystemStructureParameterValues",
    "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd",
}


def _load_preset(preset):
    if isinstance(preset, (str, os.PathLike)):
        from . import presets

        return presets.load(preset)
    return preset


def _reference_start_values(reference: dict) -> dict:
    """AspiReference's parameters for a reference in its dict form (aspifmu.reference)."""
    kind = reference.get("kind")
    if kind == "sine":
        return {"kind": 1, "amplitude": float(reference.get("amplitude", 5.0)),
                "omega": float(reference.get("omega", 1.0))}
    if kind == "steps":
        times, levels = list(reference["times"]), list(reference["levels"])
        if len(times) > 8:
            raise ValueError(f"reference.times: {len(times)} steps; the AspiReference FMU holds at most 8")
        values = {"kind": 2, "offset": float(reference.get("initial", 0.0)), "nSteps": len(times)}
        for i, (t, level) in enumerate(zip(times, levels, strict=False), start=1):
            values[f"stepTime[{i}]"] = float(t)
            values[f"stepLevel[{i}]"] = float(level)
        return values
    raise ValueError(f"reference.kind = {kind!r}: the SSP's reference FMU knows 'sine' and 'steps'")


def component_start_values(preset) -> dict[str, dict]:
    """Start values of each component for ``preset`` (a name such as ``"paper"``, or a
    preset object of `aspifmu.presets`): ``{"reference": {...}, "controller": {...},
    "plant": {...}}``."""
    p = _load_preset(preset)
    plant = dict(p.plant)
    controller = dict(p.controller)
    # the controller's inputs start at what they are connected to, so that a master that
    # initialises the controller before its sources still sees the loop's start
    controller.setdefault("x", plant.get("x0", 0.0))
    controller.setdefault("xd", float(p.reference.xd(0.0)))
    controller.setdefault("dxd", float(p.reference.dxd(0.0)))
    return {"reference": _reference_start_values(p.reference.to_dict()), "controller": controller,
            "plant": plant}


def _xml_value(kind: str, value) -> str:
    if kind == "Boolean":
        return "true" if value else "false"
    if kind == "Integer":
        return str(int(value))
    return repr(float(value))


def _ssv(name: str, values: dict, types: dict) -> str:
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             f'<ssv:ParameterSet xmlns:ssv="{_NS["ssv"]}" version="1.0" name={quoteattr(name)}>',
             "  <ssv:Parameters>"]
    for key, value in values.items():
        kind = types[key]
        lines.append(f"    <ssv:Parameter name={quoteattr(key)}><ssv:{kind} "
                     f"value=\"{_xml_value(kind, value)}\"/></ssv:Parameter>")
    lines += ["  </ssv:Parameters>", "</ssv:ParameterSet>"]
    return "\n".join(lines) + "\n"


def _ssd(name: str, descriptions: dict, stop_time: float, step: float) -> str:
    q = quoteattr
    lines = ['<?xml version="1.0" encoding="UTF-8"?>',
             "<ssd:SystemStructureDescription " + " ".join(f'xmlns:{k}="{v}"' for k, v in _NS.items() if k != "ssv")
             + f' name={q(name)} version="1.0" generationTool="aspifmu">',
             '  <ssd:System name="root" description="the closed loop of aspifmu: reference, controller, plant">',
             "    <ssd:Elements>"]
    for component, md in descriptions.items():
        lines.append(f'      <ssd:Component name="{component}" type="application/x-fmu-sharedlibrary" '
                     f'source="resources/{md.coSimulation.modelIdentifier}.fmu">')
        lines.append("        <ssd:Connectors>")
        for v in md.modelVariables:
            if v.causality in ("input", "output"):
                kind = _SSP_TYPES.get(v.type, v.type)
                lines.append(f'          <ssd:Connector name={q(v.name)} kind="{v.causality}"><ssc:{kind}/>'
                             "</ssd:Connector>")
        lines.append("        </ssd:Connectors>")
        lines.append("        <ssd:ParameterBindings>")
        lines.append(f'          <ssd:ParameterBinding source="resources/{component}.ssv"/>')
        lines.append("        </ssd:ParameterBindings>")
        lines.append("      </ssd:Component>")
    lines += ["    </ssd:Elements>", "    <ssd:Connections>"]
    for (a, ca), (b, cb) in CONNECTIONS:
        lines.append(f'      <ssd:Connection startElement="{a}" startConnector="{ca}" endElement="{b}" '
                     f'endConnector="{cb}"/>')
    lines += ["    </ssd:Connections>",
              "    <ssd:Annotations>",
              '      <ssc:Annotation type="org.openmodelica">',
              "        <oms:Annotations><oms:SimulationInformation>",
              f'          <oms:FixedStepMaster description="oms-ma" stepSize="{step!r}"/>',
              "        </oms:SimulationInformation></oms:Annotations>",
              "      </ssc:Annotation>",
              "    </ssd:Annotations>",
              "  </ssd:System>",
              f'  <ssd:DefaultExperiment startTime="0.0" stopTime="{float(stop_time)!r}">',
              # OMSimulator warns of "wrong/deprecated content" without its result settings here
              # (SSP 1.0 allows any tool's annotation in DefaultExperiment)
              "    <ssd:Annotations>",
              '      <ssc:Annotation type="org.openmodelica">',
              f'        <oms:Annotations><oms:SimulationInformation resultFile={q(name + "_res.mat")} '
              'loggingInterval="0.0" bufferSize="10" signalFilter=".*"/></oms:Annotations>',
              "      </ssc:Annotation>",
              "    </ssd:Annotations>",
              "  </ssd:DefaultExperiment>",
              "</ssd:SystemStructureDescription>"]
    return "\n".join(lines) + "\n"


def write_ssp(out: str | os.PathLike, preset="paper", fmus: dict | None = None,
              name: str = "closed_loop", fmi_version: int = 2) -> Path:
    """Writes the closed loop of ``preset`` as the SSP 1.0 archive ``out``.

    Parameters
    ----------
    out : path
        The ``.ssp`` file to write.
    preset : str or preset object
        ``"paper"``, ``"fast"`` or a preset of `aspifmu.presets` (start values of plant and
        controller, reference, step, stop time).
    fmus : dict, optional
        Model identifier -> ``.fmu`` path of AspiReference, AspiController and AspiActuator;
        default: built (or reused when up to date) in a temporary folder.
    name : str
        The system structure's name.
    fmi_version : int
        2 or 3: the FMI version of the FMUs built when `fmus` is not given.

    Returns
    -------
    Path
        ``out``.

    Raises
    ------
    ValueError
        If a start value of the preset names no variable of its FMU, or the reference
        cannot be expressed by the reference FMU.
    """
    from fmpy import read_model_description

    p = _load_preset(preset)
    starts = component_start_values(p)
    out = Path(out)
    with tempfile.TemporaryDirectory(prefix="aspifmu-ssp-") as tmp:
        if fmus is None:
            from .fmubuild import build_fmus

            fmus = build_fmus(tmp, ids=sorted(set(COMPONENTS.values())), update_sources=False,
                              fmi_version=fmi_version)
        descriptions = {c: read_model_description(str(fmus[model_id])) for c, model_id in COMPONENTS.items()}
        files = {"SystemStructure.ssd": _ssd(name, descriptions, p.stop_time, p.step).encode("utf-8")}
        for component, md in descriptions.items():
            types = {v.name: _SSP_TYPES.get(v.type, v.type) for v in md.modelVariables if not v.dimensions}
            unknown = [k for k in starts[component] if k not in types]
            if unknown and md.fmiVersion == "3.0" and "[" in unknown[0]:
                raise ValueError(f"{component}.{unknown[0]}: an element of an FMI 3.0 array variable, which "
                                 "the archive cannot bind; use the FMI 2.0 FMUs for this preset")
            if unknown:
                raise ValueError(f"{component}.{unknown[0]}: {md.coSimulation.modelIdentifier} has no "
                                 "such variable; remove it from the preset")
            files[f"resources/{component}.ssv"] = _ssv(component, starts[component], types).encode("utf-8")
        for model_id in sorted(set(COMPONENTS.values())):
            files[f"resources/{model_id}.fmu"] = Path(fmus[model_id]).read_bytes()
        out.parent.mkdir(parents=True, exist_ok=True)
        partial = out.with_name(out.name + ".part")
        with zipfile.ZipFile(partial, "w") as zf:
            for arcname, data in files.items():
                zip_add(zf, arcname, data)
        partial.replace(out)
    return out
