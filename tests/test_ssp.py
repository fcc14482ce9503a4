"""closed_loop.ssp: schema-valid SSP 1.0 (fmpy's schemas), read back by fmpy.ssp, and run
by aspifmu.cosim to the trajectory of the same closed loop built by hand."""
import dataclasses
import json
import math
import zipfile

import numpy as np
import pytest
from aspifmu import presets
from aspifmu.cli import main
from aspifmu.cosim import System, simulate
from aspifmu.cosim.ssp import simulate_ssp, ssp_experiment
from aspifmu.ssp import CONNECTIONS, component_start_values, write_ssp
from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd, validate_tree
from lxml import etree

STOP = 2.0  # s of the paper's 45: enough for the loop to act, short enough for the suite


def preset(name, fmus):
    """The shipped preset, without controller start values the built controller lacks
    (tauModel comes with the controller work of issue 9; nothing else may be missing)."""
    p = presets.load(name)
    names = {v.name for v in read_model_description(str(fmus["AspiController"])).modelVariables}
    missing = set(p.controller) - names
    assert missing <= {"tauModel"}, missing
    return dataclasses.replace(p, controller={k: v for k, v in p.controller.items() if k in names})


@pytest.fixture(scope="module")
def paper(fmus):
    return preset("paper", fmus)


@pytest.fixture(scope="module")
def paper_ssp(fmus, paper, tmp_path_factory):
    return write_ssp(tmp_path_factory.mktemp("ssp") / "closed_loop.ssp", paper, fmus=fmus)


def test_every_file_validates_against_fmpys_ssp_schemas(paper_ssp):
    with zipfile.ZipFile(paper_ssp) as zf:
        names = zf.namelist()
        validate_tree(etree.fromstring(zf.read("SystemStructure.ssd")), "SystemStructureDescription.xsd")
        for name in names:
            if name.endswith(".ssv"):
                validate_tree(etree.fromstring(zf.read(name)), "SystemStructureParameterValues.xsd")
    assert {"resources/AspiReference.fmu", "resources/AspiController.fmu", "resources/AspiActuator.fmu",
            "resources/reference.ssv", "resources/controller.ssv", "resources/plant.ssv"} <= set(names)


def test_fmpy_reads_components_connections_and_bindings_back(paper_ssp, paper):
    preset = paper
    ssd = read_ssd(str(paper_ssp))  # validates again
    system = ssd.system
    assert {e.name: e.source for e in system.elements} == {
        "reference": "resources/AspiReference.fmu", "controller": "resources/AspiController.fmu",
        "plant": "resources/AspiActuator.fmu"}
    assert {((c.startElement, c.startConnector), (c.endElement, c.endConnector))
            for c in system.connections} == set(CONNECTIONS)
    bound = {e.name: {p.name: p.value for b in e.parameterBindings for s in b.parameterValues for p in s.parameters}
             for e in system.elements}
    expected = component_start_values(preset)
    for component, values in expected.items():
        assert set(bound[component]) == set(values)
        for name, value in values.items():
            assert float(bound[component][name]) == float(value), (component, name)
    assert bound["plant"]["tau"] == repr(float(preset.plant["tau"]))
    assert float(bound["controller"]["x"]) == float(preset.plant["x0"])
    assert ssp_experiment(paper_ssp) == (0.0, preset.stop_time, preset.step)


def test_cosim_runs_the_ssp_to_the_hand_built_trajectory(paper_ssp, paper, fmus):
    preset = paper
    from_ssp = simulate_ssp(paper_ssp, stop_time=STOP)
    ref = preset.reference
    with System() as system:
        system.add("controller", fmus["AspiController"],
                   start_values={**preset.controller, "x": preset.plant["x0"]})
        system.add("plant", fmus["AspiActuator"], start_values=dict(preset.plant))
        system.connect("plant.x", "controller.x")
        system.connect("controller.v", "plant.v")
        system.set_input("controller.xd", lambda t: float(ref.xd(t)))
        system.set_input("controller.dxd", lambda t: float(ref.dxd(t)))
        by_hand = simulate(system, STOP, preset.step)
    assert len(from_ssp) == len(by_hand) == round(STOP / preset.step) + 1
    for name in ("plant.x", "plant.u", "controller.v", "controller.e", "controller.rho"):
        deviation = np.max(np.abs(from_ssp[name] - by_hand[name]))
        assert deviation <= 1e-9, (name, deviation)
    # the loop acted: the error shrank from its 1.8 um start
    assert math.isclose(by_hand["controller.e"][0], 1.8, abs_tol=1e-12)
    assert abs(by_hand["controller.e"][-1]) < 0.5


def test_cli_writes_the_archive(fmus, tmp_path, capsys):
    fast = preset("fast", fmus)
    preset_file = tmp_path / "fast.json"
    preset_file.write_text(json.dumps(fast.to_dict()))
    out = tmp_path / "fast.ssp"
    fmu_dir = str(next(iter(fmus.values())).parent)
    assert main(["ssp", "--preset", str(preset_file), "--out", str(out), "--fmu-dir", fmu_dir]) == 0
    assert str(out) in capsys.readouterr().out
    assert ssp_experiment(out) == (0.0, fast.stop_time, fast.step)
    assert main(["ssp", "--preset", "nonsense", "--out", str(out)]) == 2
    assert "nonsense" in capsys.readouterr().err


def test_default_experiment_carries_omsimulators_result_settings(paper_ssp):
    """Without oms:SimulationInformation in DefaultExperiment OMSimulator warns "Wrong/deprecated
    content" (issue 20); the archive still validates (test above)."""
    with zipfile.ZipFile(paper_ssp) as zf:
        root = etree.fromstring(zf.read("SystemStructure.ssd"))
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
          "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
          "oms": "https://raw.githubusercontent.com/OpenModelica/OMSimulator/master/schema/oms.xsd"}
    info = root.find("ssd:DefaultExperiment/ssd:Annotations/ssc:Annotation[@type='org.openmodelica']/"
                     "oms:Annotations/oms:SimulationInformation", ns)
    assert info is not None and info.get("resultFile") == "closed_loop_res.mat"
    assert root.find("ssd:DefaultExperiment", ns).get("stopTime") == "45.0"
