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
* both: DefaultExperiment step ``params.default_step()``, GUIDs of their own.
"""
from __future__ import annotations

import html
import os
import shutil
import tempfile
from pathlib import Path
from typing import Dict

from ..paramfile import ActuatorParameters
from .builder import build_fmu
from .defaults import HEADER_NAME, PAPER, FmuDefaults, defaults_header, guid_for
from .sources import fmu_src_dir, model_ids

__all__ = ["build_actuator_fmus", "fmu_defaults"]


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
                       guids={m: guid_for(m, content) for m in PAPER.guids}, origin=origin)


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


def build_actuator_fmus(params: ActuatorParameters, out_dir: "str | os.PathLike"
                        ) -> Dict[str, Path]:
    """Build AspiActuator.fmu and AspiController.fmu into ``out_dir`` with the defaults of
    ``params`` (module docstring). Returns {model id: path}."""
    d = fmu_defaults(params)
    src = fmu_src_dir()
    section = _parameter_section(params, d)
    with tempfile.TemporaryDirectory(prefix="aspifmu-params-") as tmp:
        staged = Path(tmp) / "fmu_src"
        shutil.copytree(src, staged, ignore=shutil.ignore_patterns("*.o", "*.so", "*.fmu",
                                                                   "__pycache__"))
        (staged / "sources" / HEADER_NAME).write_text(defaults_header(d), encoding="utf-8")
        ids = [m for m in model_ids(staged) if m in PAPER.guids]  # the two the header serves
        for model_id in ids:
            fragment = staged / model_id / "documentation.html"
            old = fragment.read_text(encoding="utf-8") if fragment.is_file() else ""
            fragment.write_text(old + section, encoding="utf-8")
        return {m: build_fmu(m, out_dir, force=True, update_sources=False, src=staged)
                for m in ids}
