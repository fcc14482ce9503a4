"""The names that replaced ambiguous ones resolve, and every old spelling still works with
a DeprecationWarning: the modules aspifmu.model -> aspifmu.operators and aspifmu.identify ->
aspifmu.fitting, the C parameter struct _core.Model -> _core.AspiParamsStruct, the keyword
model= -> controller_params= and the option simulate --model -> --controller-params."""
import importlib
from pathlib import Path

import aspifmu
import numpy as np
import pytest
from aspifmu import _core, fitting, operators, paper_parameters
from aspifmu.cli import main
from aspifmu.cosim import read_csv
from aspifmu.experiments.closed_loop import closed_loop
from aspifmu.experiments.compensation import compensate


def test_new_module_names_hold_the_public_functions():
    assert aspifmu.hysteresis is operators.hysteresis
    assert aspifmu.inverse_hysteresis is operators.inverse_hysteresis
    assert aspifmu.identify is fitting.identify and callable(aspifmu.identify)
    assert aspifmu.IdentificationReport is fitting.IdentificationReport
    for module in (operators, fitting):
        assert all(hasattr(module, name) for name in module.__all__)


@pytest.mark.parametrize("old, new, name", [
    ("aspifmu.model", operators, "hysteresis"),
    ("aspifmu.model", operators, "_series"),
    ("aspifmu.identify", fitting, "IdentificationReport"),
    ("aspifmu.identify", fitting, "DEFAULT_R1"),
])
def test_old_module_spellings_warn_and_resolve(old, new, name):
    with pytest.warns(DeprecationWarning, match=f"{old} is deprecated; use {new.__name__}"):
        value = getattr(importlib.import_module(old), name)
    assert value is getattr(new, name)


def test_from_old_module_import_warns_and_keeps_aspifmu_identify_the_function():
    with pytest.warns(DeprecationWarning, match="aspifmu.identify is deprecated"):
        from aspifmu.identify import IdentificationReport
    assert IdentificationReport is fitting.IdentificationReport
    with pytest.warns(DeprecationWarning, match="aspifmu.model is deprecated"):
        from aspifmu.model import pi_inverse
    assert pi_inverse is operators.pi_inverse
    # importing the old module name must not rebind the package's function
    assert aspifmu.identify is fitting.identify


def test_import_aspifmu_model_then_attribute_warns():
    import aspifmu.model
    with pytest.warns(DeprecationWarning, match="aspifmu.model is deprecated"):
        assert aspifmu.model.compensation_error is operators.compensation_error


def test_core_struct_new_name_and_old_one_warns():
    prm = _core.AspiParamsStruct.paper()
    assert prm.n_play == 8 and prm.n_shift == 3
    assert type(paper_parameters().core()) is _core.AspiParamsStruct
    with pytest.warns(DeprecationWarning, match="_core.Model is deprecated"):
        old = _core.Model
    assert old is _core.AspiParamsStruct


def test_controller_params_keyword_and_its_old_spelling(fmus):
    prm = paper_parameters().replace(p0=paper_parameters().p0 * 1.1)  # differs from default
    new = compensate(fmus, 2.0, controller_params=prm, periods=0.05)
    with pytest.warns(DeprecationWarning, match=r"compensate\(\): the keyword model= is "
                      r"deprecated; use controller_params="):
        old = compensate(fmus, 2.0, model=prm, periods=0.05)
    default = compensate(fmus, 2.0, periods=0.05)
    assert np.array_equal(new["controller.v"], old["controller.v"])
    assert not np.array_equal(new["controller.v"], default["controller.v"])
    res_new, _ = closed_loop(fmus, stop_time=0.05, controller_params=prm)
    with pytest.warns(DeprecationWarning, match=r"closed_loop\(\): the keyword model="):
        res_old, _ = closed_loop(fmus, stop_time=0.05, model=prm)
    assert np.array_equal(res_new["controller.v"], res_old["controller.v"])
    with pytest.raises(TypeError, match="both model= and controller_params="):
        closed_loop(fmus, stop_time=0.05, model=prm, controller_params=prm)


def test_simulate_controller_params_option_and_its_old_spelling(fmus, tmp_path, capsys):
    fmu_dir = str(Path(fmus["AspiController"]).parent)
    params = tmp_path / "params.json"
    paper_parameters().replace(p0=paper_parameters().p0 * 1.1).save(params)
    common = ["simulate", "--mode", "0", "--stop-time", "0.2", "--fmu-dir", fmu_dir]
    assert main(common + ["--controller-params", str(params),
                          "--out", str(tmp_path / "new.csv")]) == 0
    assert "warning" not in capsys.readouterr().err
    assert main(common + ["--model", str(params), "--out", str(tmp_path / "old.csv")]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    assert err == ["aspifmu simulate: warning: --model is deprecated; use --controller-params"]
    assert main(common + ["--out", str(tmp_path / "default.csv")]) == 0
    new, old, default = (read_csv(tmp_path / f"{n}.csv")["controller.v"]
                         for n in ("new", "old", "default"))
    assert np.array_equal(new, old) and not np.array_equal(new, default)
