"""Both FMUs whose defaults are one actuator: ``build_actuator_fmus(params, out_dir)``
(``aspifmu build --params PARAMS.json --out DIR``).

The fmu_src tree is staged in a temporary folder with ``sources/aspi_defaults.h``
replaced by the header for that actuator (aspifmu.fmubuild.defaults) and each model's
documentation fragment extended by the parameter set, and the ordinary build runs on it.
So the compiled-in defaults, the modelDescription start values read back from them, the
documentation and the FMU's ``sources/`` (which ``fmpy compile`` rebuilds) all hold the
same actuator, and no importer has to set a start value:

* AspiActuator: the identified ASPI model and tau (its digital twin);
* AspiController: the same model, tauModel = tau and the current limits
  ``params.current_limits()``;
* both: DefaultExperiment step ``params.default_step()``, or less to lie inside the
  controller's derived step limits (build_actuator_fmus), GUIDs of their own. A step
  below the data's sample time comes with a warning that says why.
"""
from __future__ import annotations

import dataclasses
import html
import os
import shutil
import tempfile
import warnings
from pathlib import Path
from typing import Dict

from ..paramfile import ActuatorParameters, nice_step
from .builder import build_fmu
from .defaults import HEADER_NAME, PAPER, FmuDefaults, defaults_header, guid_for
from .sources import fmu_src_dir, model_ids

__all__ = ["actuator_step", "build_actuator_fmus", "fmu_defaults"]


def fmu_defaults(params: ActuatorParameters) -> FmuDefaults:
    """The FMU defaults that make both FMUs the actuator of ``params``."""
    if not isinstance(params, ActuatorParameters):
        raise ValueError(f"params: expected ActuatorParameters, got {type(params).__name__}")
    content = params.to_json()
    v_min, v_max = params.current_limits()
    tau = PAPER.tau if params.tau is None else params.tau
    origin = (f"identified from {params.source}" if params.source else "an identified actuator")
    return FmuDefaults(aspi=params.aspi, tau=tau, v_min=v_min, v_max=v_max,
                       step=params.default_step(),
                       guids={m: guid_for(m, content) for m in PAPER.guids}, origin=origin,
                       tau_min=params.tau_min() or 0.0)


def _parameter_section(params: ActuatorParameters, d: FmuDefaults) -> str:
    e = html.escape
    tau_note = ("" if params.tau is not None else
                " The parameter file holds no tau (a quasi-static fit): tau and tauModel keep "
                f"{PAPER.tau:g} s.")
    return f"""
<h2>Parameter set</h2>
<p>This FMU was built by <code>aspifmu build --params</code>: its defaults are the actuator of
the parameter file below (start values need not be set). Hysteresis model and tau: the
actuator's digital twin (AspiActuator), the controller's model and tauModel (AspiController);
controller current limits vMin = {d.v_min!r} A, vMax = {d.v_max!r} A (the data's current range
inside the model's monotone range); default step {d.step!r} s.{tau_note}</p>
<pre>{e(params.to_json())}</pre>
"""


def _controller_step_limit(fmu_path: Path, start: "dict | None" = None) -> "float | None":
    """The smaller of the controller's derived step limits (its outputs stepLimit, without
    a sample of delay, and stepLimitDelayed, with one; docs/timescale.md) for its own
    defaults with the start values `start`, read after initialisation; None if it has
    none."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu_path))
    refs = {v.name: v.valueReference for v in md.modelVariables}
    if "stepLimit" not in refs or "stepLimitDelayed" not in refs:
        return None
    unzipped = extract(str(fmu_path))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped,
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="limit")
    try:
        fmu.instantiate()
        for name, value in (start or {}).items():
            v = next(v for v in md.modelVariables if v.name == name)
            if v.type == "Real":
                fmu.setReal([v.valueReference], [float(value)])
            else:
                fmu.setInteger([v.valueReference], [int(value)])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        return float(min(fmu.getReal([refs["stepLimit"], refs["stepLimitDelayed"]])))
    finally:
        fmu.freeInstance()
        shutil.rmtree(unzipped, ignore_errors=True)


def _step_rule(params: ActuatorParameters, limit: "float | None") -> float:
    step = params.default_step()
    return nice_step(limit) if limit is not None and limit < step else step


def actuator_step(params: ActuatorParameters, controller_fmu: "str | os.PathLike") -> float:
    """The DefaultExperiment step that `build_actuator_fmus` gives the FMUs of `params`,
    found with the project's `controller_fmu` set to the actuator of `params` (the same
    rule: ``aspifmu simulate --params P`` runs at the step of ``--fmus`` built from P)."""
    return _step_rule(params, _controller_step_limit(Path(controller_fmu),
                                                     params.controller_start_values()))


def build_actuator_fmus(params: ActuatorParameters, out_dir: "str | os.PathLike", fmi_version: int = 2
                        ) -> Dict[str, Path]:
    """Build AspiActuator.fmu and AspiController.fmu (FMI ``fmi_version``, 2 or 3) into
    ``out_dir`` with the defaults of ``params`` (module docstring). Returns {model id: path}.

    The DefaultExperiment step is params.default_step() (tau / 20, rounded down to 1, 2 or
    5 times a power of ten), lowered to the same rounding of the controller's derived
    step limit when that is smaller: a first build of the controller reports the limit for
    exactly these defaults (`actuator_step`)."""
    d = fmu_defaults(params)
    src = fmu_src_dir()
    with tempfile.TemporaryDirectory(prefix="aspifmu-params-") as tmp:
        staged = Path(tmp) / "fmu_src"
        shutil.copytree(src, staged, ignore=shutil.ignore_patterns("*.o", "*.so", "*.fmu",
                                                                   "__pycache__"))
        header = staged / "sources" / HEADER_NAME
        header.write_text(defaults_header(d), encoding="utf-8")
        probe = build_fmu("AspiController", Path(tmp) / "probe", force=True,
                          update_sources=False, src=staged)
        limit = _controller_step_limit(probe)
        note = params.step_note()
        step = _step_rule(params, limit)
        if step != d.step:
            d = dataclasses.replace(d, step=step)
            header.write_text(defaults_header(d), encoding="utf-8")
            if params.sample_time is not None and d.step < params.sample_time:
                note = (f"default step {d.step:g} s is below the data's sample time "
                        f"{params.sample_time:g} s: the controller's derived step limit "
                        f"for these defaults is {limit:.3g} s (stepLimit, docs/timescale.md)")
        if note:
            warnings.warn(note, stacklevel=2)
        section = _parameter_section(params, d)
        ids = [m for m in model_ids(staged) if m in PAPER.guids]  # the two the header serves
        for model_id in ids:
            fragment = staged / model_id / "documentation.html"
            old = fragment.read_text(encoding="utf-8") if fragment.is_file() else ""
            fragment.write_text(old + section, encoding="utf-8")
        return {m: build_fmu(m, out_dir, force=True, update_sources=False, src=staged,
                             fmi_version=fmi_version, recipe="params") for m in ids}
