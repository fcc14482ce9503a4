"""The command line from measurements to FMUs: identify -> build --params -> simulate
--fmus / --params / --plant-params / --controller-params / --preset."""
from pathlib import Path

import pytest
from aspifmu.cli import main
from aspifmu.cosim import read_csv
from aspifmu.paramfile import ActuatorParameters
from fmpy import read_model_description

DATA = Path(__file__).resolve().parent.parent / "examples" / "data" / "nontwin.csv"


@pytest.fixture(scope="module")
def fmu_dir(fmus):
    return str(Path(fmus["AspiActuator"]).parent)


def test_identify_prints_and_writes_the_parameter_file(params_file, capsys):
    params = ActuatorParameters.load(params_file)
    assert params.tau is not None and params.structure["rule"] == "range"
    assert main(["identify", str(DATA), "--out", str(params_file.with_name("again.json"))]) == 0
    text = capsys.readouterr().out
    assert f"tau = {params.tau:.6g} s" in text and "current range" in text
    assert f"step <= {params.default_step():g} s" in text


@pytest.mark.slow
def test_build_prints_guids_and_defaults(params_file, built_dir, capsys):
    params = ActuatorParameters.load(params_file)
    assert main(["build", "--params", str(params_file), "--out", str(built_dir)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and all("GUID {" in line for line in lines)
    assert f"tau = {params.tau:.6g}" in lines[0]
    step = float(read_model_description(str(built_dir / "AspiController.fmu")).defaultExperiment.stepSize)
    assert f"default step {step:g} s" in lines[0] and f"default step {step:g} s" in lines[1]


def test_build_refuses_a_bad_parameter_file_naming_the_field(tmp_path, params_file, capsys):
    bad = tmp_path / "bad.json"
    bad.write_text(params_file.read_text().replace('"tau"', '"taux"'))
    assert main(["build", "--params", str(bad), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("aspifmu build: error:") and "taux" in err


def test_simulate_built_fmus_as_they_are(built_dir, params_file, tmp_path, capsys):
    """--fmus: no start value set, the controller's DefaultExperiment step."""
    params = ActuatorParameters.load(params_file)
    out = tmp_path / "sim.csv"
    assert main(["simulate", "--fmus", str(built_dir), "--stop-time", "0.2",
                 "--out", str(out)]) == 0
    step = float(read_model_description(str(built_dir / "AspiController.fmu")).defaultExperiment.stepSize)
    assert step <= params.default_step()
    assert f"steps of {step:g} s" in capsys.readouterr().out
    assert len(read_csv(out)) == round(0.2 / step) + 1


def _compensation_residual(args, fmu_dir, tmp_path, capsys):
    out = tmp_path / "c.csv"
    assert main(["simulate", "--mode", "0", "--stop-time", "1", "--fmu-dir", fmu_dir,
                 "--out", str(out)] + args) == 0
    text = capsys.readouterr().out
    return float(text.split("max |u - ud| ")[1].split(" um")[0])


def test_params_options_set_plant_and_controller(params_file, fmu_dir, tmp_path, capsys):
    """Open loop (mode 0): u - ud vanishes only when the plant's model is the
    controller's. --params sets both sides; --plant-params or --controller-params alone
    leave the other side at the paper's actuator."""
    p = str(params_file)
    both = _compensation_residual(["--params", p], fmu_dir, tmp_path, capsys)
    plant = _compensation_residual(["--plant-params", p], fmu_dir, tmp_path, capsys)
    ctrl = _compensation_residual(["--controller-params", p], fmu_dir, tmp_path, capsys)
    split = _compensation_residual(["--plant-params", p, "--controller-params", p], fmu_dir,
                                   tmp_path, capsys)
    assert both < 1e-9 and split < 1e-9
    assert plant > 0.1 and ctrl > 0.1


def test_simulate_preset_sets_step_and_time_scale(fmu_dir, tmp_path, capsys):
    out = tmp_path / "fast.csv"
    assert main(["simulate", "--preset", "fast", "--stop-time", "0.05", "--fmu-dir", fmu_dir,
                 "--out", str(out)]) == 0
    assert "500 steps of 0.0001 s" in capsys.readouterr().out
    assert len(read_csv(out)) == 501


def test_unknown_preset_exits_2(fmu_dir, tmp_path, capsys):
    assert main(["simulate", "--preset", "slow", "--fmu-dir", fmu_dir,
                 "--out", str(tmp_path / "s.csv")]) == 2
    assert "shipped: fast, paper" in capsys.readouterr().err
