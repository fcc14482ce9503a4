"""AspiActuator FMU as a package: it validates, holds its sources and documentation, runs
from fmpy's command line, its committed modelDescription.xml is the generated one, its value
references are pinned, and its sources/ rebuild it bit-identically. The
actuator's behaviour is tested in test_fmu_actuator.py, the build in test_fmubuild.py."""
import subprocess
import sys
import zipfile
from pathlib import Path

import aspifmu
import numpy as np
import pytest
from aspifmu import fmubuild
from fmpy import read_model_description
from fmpy.validation import validate_fmu
from host import run_in_child
from rebuild import rebuild_from_sources

ACT = "AspiActuator"
REPO = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def act(fmus):
    return fmus[ACT]


def test_validate_fmu_reports_no_problem(act):
    assert validate_fmu(str(act)) == []


def test_fmu_contents(act):
    with zipfile.ZipFile(act) as zf:
        names = set(zf.namelist())
        xml = zf.read("modelDescription.xml").decode()
        doc = zf.read("documentation/index.html").decode()
    assert {"modelDescription.xml", f"binaries/linux64/{ACT}.so", "documentation/index.html",
            "sources/fmi2_glue_state.c", "sources/model.c", "sources/model.h", "sources/sensor.c"} <= names
    listed = {line.split('"')[1] for line in xml.splitlines() if "<File name=" in line}
    assert listed == {n[len("sources/"):] for n in names if n.startswith("sources/") and n.endswith(".c")}
    for word in ["Timing convention", "6.4 A", "sensorResolution", "noiseStd", "tau", "r[16]", "um/A"]:
        assert word in doc, word


def test_fmpy_simulate_command_line(act, tmp_path):
    out = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, "-m", "fmpy", "simulate", str(act), "--start-values", "v", "2.0",
                           "--output-file", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data["time"][-1] == pytest.approx(10.0)
    u_expected = aspifmu.hysteresis(aspifmu.paper_parameters(), [2.0])[0]
    assert np.all(data["u"] == u_expected)
    assert data["x"][0] == 0.0 and data["x"][-1] == pytest.approx(u_expected, rel=1e-12)


def test_committed_model_description_equals_generated(act):
    committed = (REPO / "fmu_src" / ACT / "modelDescription.xml").read_text(encoding="utf-8")
    with zipfile.ZipFile(act) as zf:
        generated = zf.read("modelDescription.xml").decode("utf-8")
    assert committed == generated, (
        "fmu_src/AspiActuator/modelDescription.xml is stale: run python build.py --update-sources")


# value references are part of the public interface: importing tools bind to them
PINNED_VRS = {("Real", "v"): 0, ("Real", "x"): 10, ("Real", "u"): 11, ("Real", "p0"): 100,
              ("Real", "p[1]"): 101, ("Real", "p[16]"): 116, ("Real", "r[1]"): 201, ("Real", "r[16]"): 216,
              ("Real", "q[1]"): 301, ("Real", "q[8]"): 308, ("Real", "c[1]"): 401, ("Real", "c[8]"): 408,
              ("Real", "g1"): 500, ("Real", "g2"): 501, ("Real", "R1"): 502, ("Real", "tau"): 600,
              ("Real", "x0"): 601, ("Real", "sensorResolution"): 602, ("Real", "noiseStd"): 603,
              ("Integer", "nPlay"): 1, ("Integer", "nShift"): 2, ("Integer", "seed"): 3}


@pytest.mark.slow
def test_value_references_do_not_drift(act):
    info = fmubuild.model_table(ACT)
    xml = {(v.type, v.name): v for v in read_model_description(str(act)).modelVariables}
    table = {(v.type, v.name): v for v in info.variables}
    assert set(xml) == set(table)
    for key, v in table.items():
        assert xml[key].valueReference == v.vr, key
        assert (xml[key].causality, xml[key].variability) == (v.causality, v.variability), key
        if v.causality in ("parameter", "input"):
            assert float(xml[key].start) == float(v.start), key
    for key, vr in PINNED_VRS.items():
        assert table[key].vr == vr, key
    names = [v.name for v in info.variables]
    assert [f"p[{i}]" for i in range(1, 17)] == [n for n in names if n.startswith("p[")]
    assert [f"c[{j}]" for j in range(1, 9)] == [n for n in names if n.startswith("c[")]
    units = {v.name: v.unit for v in info.variables}
    assert (units["v"], units["x"], units["u"], units["p0"], units["r[1]"], units["g1"], units["tau"]) == \
        ("A", "um", "um", "um/A", "A", "um/A2", "s")


@pytest.mark.slow
def test_fmpy_compile_from_sources_is_bit_identical(act, tmp_path):
    rebuilt = rebuild_from_sources(act, tmp_path)
    # both run in a child (a broken rebuild must not crash pytest), compared bitwise
    out = run_in_child("rebuild.same_outputs", str(act), str(rebuilt))
    assert out["equal"], out["max_difference"]
