"""The FMI 3.0 co-simulation FMUs: the same table and physics as FMI 2.0, checked by fmpy's
validator and simulator, the committed descriptions, the exports, the arrays, and the
state blob (round trip; an FMI 2.0 blob refused with a message)."""
import re
import zipfile
from pathlib import Path

import lief
import numpy as np
import pytest
from aspifmu.fmubuild import build_fmus, model_ids
from aspifmu.fmubuild.description3 import VR_STRIDE, VR_TIME
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu
from test_platforms import _elf_exports, _macho_exports, _macho_slices, _pe_exports

REPO = Path(__file__).resolve().parent.parent
MODELS = model_ids()


@pytest.fixture(scope="session")
def fmus3(tmp_path_factory):
    return build_fmus(tmp_path_factory.mktemp("fmus3"), force=True, fmi_version=3)


@pytest.mark.parametrize("model", MODELS)
def test_fmi3_description_is_valid_and_committed(fmus3, model):
    assert validate_fmu(str(fmus3[model])) == []
    with zipfile.ZipFile(fmus3[model]) as zf:
        for name, member in (("modelDescription.xml", "modelDescription.xml"),
                             ("buildDescription.xml", "sources/buildDescription.xml")):
            committed = REPO / "fmu_src" / model / "fmi3" / name
            assert committed.read_text(encoding="utf-8") == zf.read(member).decode("utf-8"), (
                f"{committed} is stale: run python build.py --update-sources")
        names = zf.namelist()
    assert [n for n in names if n.startswith("binaries/") and not n.endswith("/")] == \
        [f"binaries/x86_64-linux/{model}.so"]
    assert {"sources/fmi3Functions.h", "sources/fmi2Functions.h", "sources/fmi3_glue.h"} <= set(names)


def test_every_fmi2_glue_file_is_in_the_fmi3_binary():
    """The FMI 3.0 build compiles the FMI 2.0 glue through one fmi3_glue_layer_<part>.c per
    fmi2_glue_<part>.c; a glue file without its layer would leave the FMI 3.0 binary with
    undefined symbols (a shared library links without them)."""
    sources = REPO / "fmu_src" / "sources"
    glue = {p.name[len("fmi2_glue_"):] for p in sources.glob("fmi2_glue_*.c")}
    layers = {p.name[len("fmi3_glue_layer_"):]: p for p in sources.glob("fmi3_glue_layer_*.c")}
    assert glue == set(layers), "add fmu_src/sources/fmi3_glue_layer_<part>.c for each fmi2_glue_<part>.c"
    for part, layer in layers.items():
        assert f'#include "fmi2_glue_{part}"' in layer.read_text(), layer


def fmi3_functions():
    """Every FMI3_Export function of fmi3Functions.h (an FMI 3.0 binary exports all, and
    only these)."""
    header = (REPO / "fmu_src" / "include" / "fmi3" / "fmi3Functions.h").read_text()
    names = set(re.findall(r"^FMI3_Export \w+TYPE\s+(fmi3\w+);", header, re.M))
    assert len(names) > 60 and "fmi3DoStep" in names
    return names


@pytest.mark.parametrize("model", MODELS)
def test_fmi3_binary_exports_the_fmi3_functions_only(fmus3, model, tmp_path):
    with zipfile.ZipFile(fmus3[model]) as zf:
        so = Path(zf.extract(f"binaries/x86_64-linux/{model}.so", tmp_path))
    assert _elf_exports(so) == fmi3_functions()


@pytest.mark.slow
@pytest.mark.platforms
def test_every_fmi3_platform_is_built_and_exports_the_fmi3_functions_only(tmp_path):
    built = build_fmus(tmp_path / "all", platforms="all", fmi_version=3)
    expected = fmi3_functions()
    for model, fmu in built.items():
        with zipfile.ZipFile(fmu) as zf:
            zf.extractall(tmp_path / model)
            folders = {n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/") and n.count("/") == 2}
        assert folders == {"x86_64-linux", "x86_64-windows", "x86_64-darwin", "aarch64-darwin"}
        assert validate_fmu(str(fmu)) == []
        binaries = tmp_path / model / "binaries"
        assert _elf_exports(binaries / "x86_64-linux" / f"{model}.so") == expected
        assert _pe_exports(binaries / "x86_64-windows" / f"{model}.dll") == expected
        for arch, cpu in (("x86_64", lief.MachO.Header.CPU_TYPE.X86_64), ("aarch64", lief.MachO.Header.CPU_TYPE.ARM64)):
            slices = _macho_slices(binaries / f"{arch}-darwin" / f"{model}.dylib")
            assert [b.header.cpu_type for b in slices] == [cpu]
            assert _macho_exports(slices[0]) == expected


def test_arrays_and_value_references_follow_the_table(fmus3, fmus):
    md3, md2 = (read_model_description(str(f["AspiActuator"])) for f in (fmus3, fmus))
    v3 = {v.name: v for v in md3.modelVariables}
    v2 = {v.name: v for v in md2.modelVariables}
    assert v3["time"].valueReference == VR_TIME and v3["time"].causality == "independent"
    assert [d.start for d in v3["p"].dimensions] == [16] and [d.start for d in v3["c"].dimensions] == [8]
    assert v3["p"].valueReference == v2["p[1]"].valueReference
    assert v3["nPlay"].valueReference == VR_STRIDE + v2["nPlay"].valueReference
    assert v3["p"].start.split() == [str(v2[f"p[{i}]"].start) for i in range(1, 17)]


def _inputs(dtype_name, t, v):
    return np.array(list(zip(t, v, strict=True)), dtype=[("time", float), (dtype_name, float)])


def test_fmpy_simulates_each_fmi3_fmu_as_the_fmi2_one(fmus3, fmus):
    t = np.arange(0.0, 2.0, 1e-3)
    kw = {"AspiActuator": dict(input=_inputs("v", t, 4 * np.sin(3 * t)), output=["x", "u"]),
          "AspiController": dict(input=_inputs("xd", t, 5 * np.sin(t)), output=["v", "e", "inFunnel"]),
          "AspiReference": dict(output=["xd", "dxd"])}
    for model in MODELS:
        runs = [simulate_fmu(str(f[model]), stop_time=2.0, step_size=1e-3, output_interval=1e-3, **kw[model])
                for f in (fmus3, fmus)]
        for name in kw[model]["output"]:
            assert np.array_equal(runs[0][name], runs[1][name]), (model, name)
        assert np.ptp(runs[0][kw[model]["output"][0]]) > 0.1


def test_an_array_start_value_reaches_the_model(fmus3, fmus):
    t = np.arange(0.0, 1.0, 1e-3)
    p = [0.5] + [0.0] * 15
    r3 = simulate_fmu(str(fmus3["AspiActuator"]), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                      input=_inputs("v", t, 2 * np.sin(5 * t)), start_values={"p": p, "nPlay": 1})
    r2 = simulate_fmu(str(fmus["AspiActuator"]), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                      input=_inputs("v", t, 2 * np.sin(5 * t)),
                      start_values={**{f"p[{i + 1}]": x for i, x in enumerate(p)}, "nPlay": 1})
    assert np.array_equal(r3["u"], r2["u"])
    default = simulate_fmu(str(fmus3["AspiActuator"]), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                           input=_inputs("v", t, 2 * np.sin(5 * t)))
    assert not np.array_equal(default["u"], r3["u"])


def _slave(cls, path, tmp_path, log):
    md = read_model_description(str(path))
    s = cls(guid=md.guid, unzipDirectory=extract(str(path), str(tmp_path / cls.__name__)),
            modelIdentifier=md.coSimulation.modelIdentifier, instanceName="blob")
    return s


def test_fmi3_state_blob_round_trips_and_refuses_an_fmi2_blob(fmus3, fmus, tmp_path):
    log = []
    s3 = _slave(FMU3Slave, fmus3["AspiActuator"], tmp_path, log)
    s3.instantiate(logMessage=lambda env, status, category, message: log.append(message.decode()))
    s3.enterInitializationMode(startTime=0.0)
    s3.exitInitializationMode()
    x, v = 10, 0
    t = 0.0
    for k in range(50):
        s3.setFloat64([v], [3 * np.sin(0.1 * k)])
        s3.doStep(t, 1e-3)
        t += 1e-3
    blob = s3.serializeFMUState(s3.getFMUState())
    saved = s3.getFloat64([x, 11])
    for k in range(20):
        s3.setFloat64([v], [-2.0])
        s3.doStep(t + k * 1e-3, 1e-3)
    assert s3.getFloat64([x, 11]) != saved
    s3.setFMUState(s3.deserializeFMUState(blob))
    assert s3.getFloat64([x, 11]) == saved and s3.getFloat64([VR_TIME]) == [pytest.approx(t)]
    assert blob[:8] == b"ASPIFMI3"

    s2 = _slave(FMU2Slave, fmus["AspiActuator"], tmp_path, [])
    s2.instantiate()
    s2.setupExperiment(startTime=0.0)
    s2.enterInitializationMode()
    s2.exitInitializationMode()
    blob2 = s2.serializeFMUstate(s2.getFMUstate())
    with pytest.raises(FMICallException):
        s3.deserializeFMUState(blob2)
    assert any("FMI 2.0 state" in m and m.startswith("fmi3DeserializeFMUState") for m in log), log
    with pytest.raises(FMICallException):   # and the other way round: the FMI 2.0 glue refuses it
        s2.deSerializeFMUstate(blob)
    s2.freeInstance()
    s3.freeInstance()


def test_fmi3_log_categories_name_fmi3_functions_and_errors_come_without_logging(fmus3, tmp_path):
    # A check of the description against fmusim's reading found logStatusError promising
    # "whatever fmi2SetDebugLogging says" in the FMI 3.0 FMUs, whose users call fmi3 functions.
    for model, path in fmus3.items():
        with zipfile.ZipFile(path) as zf:
            xml = zf.read("modelDescription.xml").decode("utf-8")
        assert "fmi2" not in xml, model
        assert "whatever fmi3SetDebugLogging says" in xml, model
    log = []
    s3 = _slave(FMU3Slave, fmus3["AspiActuator"], tmp_path, log)
    s3.instantiate(loggingOn=False, logMessage=lambda env, status, category, message: log.append(
        (category.decode(), message.decode())))
    s3.setDebugLogging(False, [])
    with pytest.raises(FMICallException):   # p has 16 elements: 3 values are an error
        s3.setFloat64([101], [1.0, 2.0, 3.0])
    assert [c for c, m in log if m.startswith("fmi3SetFloat64")] == ["logStatusError"], log
    s3.freeInstance()


@pytest.mark.slow
@pytest.mark.parametrize("engine, stop_time", [("compiled", 45.0), ("python", 3.0)])
def test_readme_closed_loop_with_fmi3_fmus_equals_the_fmi2_one(fmus3, fmus, engine, stop_time):
    from test_cmake import readme_closed_loop

    ours = readme_closed_loop(fmus3, stop_time=stop_time, engine=engine)
    theirs = readme_closed_loop(fmus, stop_time=stop_time, engine=engine)
    assert ours.dtype == theirs.dtype and ours.tobytes() == theirs.tobytes()
    assert np.ptp(theirs["plant.x"]) > 1.0


@pytest.mark.parametrize("engine", ["compiled", "python"])
def test_a_system_mixing_fmi2_and_fmi3_fmus_runs_as_either(fmus3, fmus, engine):
    from test_cmake import readme_closed_loop

    mixed = readme_closed_loop({"AspiController": fmus3["AspiController"], "AspiActuator": fmus["AspiActuator"]},
                               stop_time=2.0, engine=engine, rollback=True)
    pure = readme_closed_loop(fmus, stop_time=2.0, engine=engine, rollback=True)
    assert mixed.tobytes() == pure.tobytes()


def test_the_master_refuses_an_fmi3_array_by_name(fmus3):
    from aspifmu.cosim import System

    s = System()
    with pytest.raises(ValueError, match="array variable"):
        s.add("plant", fmus3["AspiActuator"], start_values={"p": 1.0})


def test_an_ssp_of_fmi3_fmus_validates_and_runs_as_the_fmi2_one(fmus3, fmus, tmp_path):
    from aspifmu.cosim.ssp import simulate_ssp
    from aspifmu.ssp import write_ssp
    from fmpy.ssp.ssd import read_ssd

    runs = {}
    for version, built in ((3, fmus3), (2, fmus)):
        path = write_ssp(tmp_path / f"loop{version}.ssp", "paper", fmus=built)
        read_ssd(str(path))  # validates against fmpy's SSP schemas
        runs[version] = simulate_ssp(path, stop_time=1.0)
    assert runs[3].tobytes() == runs[2].tobytes()
    with pytest.raises(ValueError, match="FMI 3.0 array"):
        from aspifmu import presets
        steps = presets.from_dict({**presets.load("paper").to_dict(),
                                   "reference": {"kind": "steps", "times": [1.0], "levels": [2.0]}})
        write_ssp(tmp_path / "steps.ssp", steps, fmus=fmus3)


@pytest.mark.slow
def test_fmpy_compile_rebuilds_each_fmi3_fmu_from_its_sources(fmus3, tmp_path):
    """sources/ with buildDescription.xml is complete: fmpy compile (CMake) rebuilds the
    binary from it alone, and the rebuilt FMU computes the same bits."""
    import os
    import subprocess
    import sys
    import sysconfig

    path = os.pathsep.join([sysconfig.get_path("scripts"), os.environ.get("PATH", "")])
    t = np.arange(0.0, 1.0, 1e-3)
    kw = {"AspiActuator": dict(input=_inputs("v", t, 4 * np.sin(3 * t)), output=["x", "u"]),
          "AspiController": dict(input=_inputs("xd", t, 5 * np.sin(t)), output=["v", "e"]),
          "AspiReference": dict(output=["xd", "dxd"])}
    for model, fmu in fmus3.items():
        rebuilt = tmp_path / fmu.name
        with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(rebuilt, "w") as dst:
            for item in src.infolist():
                if not item.filename.startswith("binaries/"):
                    dst.writestr(item, src.read(item))
        proc = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(rebuilt)], cwd=tmp_path,
                              capture_output=True, text=True, env=dict(os.environ, PATH=path))
        assert proc.returncode == 0, proc.stdout + proc.stderr
        runs = [simulate_fmu(str(f), stop_time=1.0, step_size=1e-3, output_interval=1e-3, **kw[model])
                for f in (rebuilt, fmu)]
        for name in kw[model]["output"]:
            assert np.array_equal(runs[0][name], runs[1][name]), (model, name)
