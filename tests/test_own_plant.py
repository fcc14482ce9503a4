"""aspifmu simulate --plant-fmu: the controller in the loop around a plant FMU that is not
the twin of its parameter file (docs/validate.md)."""
from pathlib import Path

import numpy as np
import pytest
from aspifmu.cli import main
from aspifmu.cosim import read_csv

DATA = Path(__file__).resolve().parent.parent / "examples" / "data" / "nontwin.csv"


@pytest.fixture(scope="module")
def params_file(tmp_path_factory):
    out = tmp_path_factory.mktemp("own") / "params.json"
    assert main(["identify", str(DATA), "--out", str(out)]) == 0
    return out


def _run(fmus, params_file, tmp_path, name, extra):
    out = tmp_path / f"{name}.csv"
    argv = ["simulate", "--fmu-dir", str(Path(fmus["AspiActuator"]).parent),
            "--controller-params", str(params_file), "--stop-time", "2", "--step", "1e-4",
            "--amplitude", "2", "--out", str(out)] + extra
    assert main(argv) == 0
    return read_csv(out)


def _saw(res, output):
    t = res["time"][:-1]
    np.testing.assert_allclose(res["controller.e"][1:], res[output][:-1] - 2.0 * np.sin(t),
                               atol=1e-9)


@pytest.mark.slow
def test_the_loop_closes_around_another_plant(fmus, params_file, tmp_path, capsys):
    """The paper's actuator (tau = 0.1 s) as the user's plant, the controller of the
    non-twin actuator (tau about 5.7 ms): the loop runs, and its tracking is not the
    twin's."""
    twin = _run(fmus, params_file, tmp_path, "twin", ["--plant-params", str(params_file)])
    own = _run(fmus, params_file, tmp_path, "own", ["--plant-fmu", str(fmus["AspiActuator"])])
    assert "max |u - ud|" in capsys.readouterr().out
    for res in (twin, own):
        assert np.all(np.isfinite(res["plant.x"])) and len(res) == 20001
    # the controller saw the plant's output: its error in row k + 1 is x(t_k) - xd(t_k)
    _saw(own, "plant.x")
    e_twin = np.max(np.abs(twin["controller.e"][-5000:]))
    e_own = np.max(np.abs(own["controller.e"][-5000:]))
    assert e_own > e_twin                      # the twin flatters the controller
    assert np.max(np.abs(own["plant.x"] - twin["plant.x"])) > 0.1


@pytest.mark.slow
def test_ports_are_mapped_by_name(fmus, params_file, tmp_path):
    """--plant-output u: the loop closes on the hysteresis output, which has no lag."""
    res = _run(fmus, params_file, tmp_path, "u", ["--plant-fmu", str(fmus["AspiActuator"]),
                                                  "--plant-output", "u"])
    _saw(res, "plant.u")


@pytest.mark.parametrize("extra, needle", [
    (["--plant-output", "xx"], "its Real outputs: x, u"),
    (["--plant-input", "current"], "its Real inputs: v"),
    (["--tau", "0.2"], "--tau"),
    (["--plant-params", "p.json"], "--plant-params"),
])
def test_bad_plant_options_are_one_line(fmus, tmp_path, capsys, extra, needle):
    argv = ["simulate", "--fmu-dir", str(Path(fmus["AspiActuator"]).parent), "--stop-time",
            "0.1", "--plant-fmu", str(fmus["AspiActuator"]), "--out", str(tmp_path / "x.csv")]
    assert main(argv + extra) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_port_names_need_the_plant_fmu(capsys, tmp_path):
    assert main(["simulate", "--plant-output", "y", "--out", str(tmp_path / "x.csv")]) == 2
    assert "--plant-fmu" in capsys.readouterr().err
