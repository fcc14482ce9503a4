"""FMUs built from a parameter file (aspifmu build --params; aspifmu.fmubuild.actuator):
defaults = that actuator with no start value set, and the whole path from the shipped
non-twin data set to a closed loop around the actuator that made the data."""
import dataclasses
import json
import zipfile
from pathlib import Path

import numpy as np
import pytest
from aspifmu import AspiParameters, start_values
from aspifmu.csvio import read_measurements
from aspifmu.experiments.closed_loop import run_loop
from aspifmu.fmubuild import fmu_src_dir
from aspifmu.fmubuild.actuator import build_actuator_fmus
from aspifmu.fmubuild.defaults import HEADER_NAME, PAPER, defaults_header
from aspifmu.from_data import fit_actuator
from aspifmu.reference import Sine
from fmpy import read_model_description
from host import Host
from rebuild import rebuild_from_sources

pytestmark = [pytest.mark.slow, pytest.mark.fmu]

DATA = Path(__file__).resolve().parent.parent / "examples" / "data"
TRUTH = json.loads((DATA / "nontwin_truth.json").read_text())


def test_committed_defaults_header_is_the_paper_actuator():
    """fmu_src/sources/aspi_defaults.h is what the generator writes for the paper's
    actuator, so the default FMUs and a params build share one mechanism."""
    committed = (fmu_src_dir() / "sources" / HEADER_NAME).read_text(encoding="utf-8")
    assert committed == defaults_header(PAPER)


def _scaled_truth(scale):
    a = AspiParameters.from_dict(TRUTH["aspi"])
    return a.replace(p0=a.p0 / scale, p=a.p / scale, r=a.r * scale, q=a.q / scale,
                     g1=a.g1 / scale ** 2)


@pytest.fixture(scope="module", params=[1.0, 3.0], ids=["data", "currents x3"])
def built(request, tmp_path_factory):
    data = read_measurements(DATA / "nontwin.csv")
    scale = request.param
    params, _ = fit_actuator(dataclasses.replace(data, v=scale * data.v), source="nontwin.csv")
    out = tmp_path_factory.mktemp(f"params_fmus_{scale:g}")
    return scale, params, build_actuator_fmus(params, out)


def _starts(path):
    md = read_model_description(str(path))
    return md, {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}


def _instance_values(path):
    """Every parameter's value right after instantiation, nothing set: the compiled-in
    defaults."""
    h = Host(path, name="probe").enter()
    try:
        return {v.name: h.get(v.name) for v in h.md.modelVariables if v.causality == "parameter"}
    finally:
        h.free()


def test_built_fmus_default_to_the_parameter_file(built):
    scale, params, fmus = built
    expected_model = start_values(params.aspi)
    guids, steps = set(), set()
    for model_id, path in fmus.items():
        md, starts = _starts(path)
        guids.add(md.guid)
        assert md.guid not in PAPER.guids.values()
        for name, value in expected_model.items():
            assert float(starts[name]) == value, (model_id, name)
        assert float(md.defaultExperiment.stepSize) <= params.default_step()
        steps.add(float(md.defaultExperiment.stepSize))
        # the binary's own defaults (nothing set) are the modelDescription's start values
        values = _instance_values(path)
        for name, start in starts.items():
            assert values[name] == type(values[name])(start) if not isinstance(values[name], float) \
                else values[name] == float(start), (model_id, name)
        doc = zipfile.ZipFile(path).read("documentation/index.html").decode()
        assert "Parameter set" in doc and f"{params.tau!r}" in doc
    assert len(guids) == 2 and len(steps) == 1
    _, act = _starts(fmus["AspiActuator"])
    assert float(act["tau"]) == params.tau
    _, ctrl = _starts(fmus["AspiController"])
    assert (float(ctrl["vMin"]), float(ctrl["vMax"])) == params.current_limits()
    assert float(ctrl["tauModel"]) == params.tau
    # tau is identifiable in these data: tauMin is its interval's lower end
    assert params.fit["tau_identifiable"] and float(ctrl["tauMin"]) == params.tau_min()
    lo, hi = params.current_limits()
    assert params.current_range[0] <= lo < hi <= params.current_range[1]


def test_built_fmus_rebuild_unchanged_from_their_sources(built, tmp_path):
    scale, params, fmus = built
    if scale != 1.0:
        pytest.skip("one rebuild suffices")
    for path in fmus.values():
        rebuilt = rebuild_from_sources(path, tmp_path)
        assert _instance_values(rebuilt) == _instance_values(path)


def test_built_controller_holds_the_funnel_around_the_nontwin_actuator(built, fmus):
    """The built controller, no start value set, at its DefaultExperiment step, against
    the actuator that made the data (12 plays, 2 shifts, tau = 5 ms, its sensor): the
    error stays in the funnel without a re-initialisation and is small at the end."""
    scale, params, built_fmus = built
    md = read_model_description(str(built_fmus["AspiController"]))
    step = float(md.defaultExperiment.stepSize)
    plant = {**start_values(_scaled_truth(scale)), "tau": TRUTH["tau"],
             "sensorResolution": TRUTH["sensorResolution"], "noiseStd": TRUTH["noiseStd"],
             "seed": TRUTH["seed"]}
    loop_fmus = {"AspiController": str(built_fmus["AspiController"]),
                 "AspiActuator": str(fmus["AspiActuator"])}
    stop = 20.0
    res, track = run_loop(loop_fmus, {}, plant, Sine(5.0, 1.0), stop, step)
    inside = np.all((track["e"] > track["funnelLow"]) & (track["e"] < track["funnelUp"]))
    assert inside and np.all(track["inFunnel"])
    assert res["controller.funnelResets"][-1] == 0
    # the DefaultExperiment step lies inside the controller's derived h/tau limits
    assert step <= res["controller.stepLimitDelayed"][-1] <= res["controller.stepLimit"][-1]
    late = track["time"] >= stop - 5.0 - 0.5 * step
    assert np.max(np.abs(track["e"][late])) <= 0.2
