"""Validation on data the fit did not see and the verdict (aspifmu.verdict,
aspifmu.from_data, ``aspifmu identify`` / ``aspifmu build --params``)."""
import json
from pathlib import Path

import numpy as np
import pytest
from aspifmu.cli import main
from aspifmu.csvio import read_measurements
from aspifmu.from_data import fit_actuator, fit_csv
from aspifmu.paramfile import ActuatorParameters
from aspifmu.verdict import DOES_NOT_EXPLAIN, EXPLAINS, THRESHOLD_PERCENT, eq87_error, judge, warmup_samples

DATA = Path(__file__).resolve().parent.parent / "examples" / "data" / "nontwin.csv"


def test_eq87_leaves_out_each_records_warm_up_only():
    x = np.ones(1000)
    wrong = x.copy()
    wrong[[0, 500]] = 3.0          # each record's first sample off by 2 (of max |x| = 1)
    assert eq87_error(x, wrong, 1.0, starts=[0, 500]) == 0.0
    assert eq87_error(x, wrong, 1.0, starts=[0]) == pytest.approx(200.0)  # 500 is inside
    # with dynamics: 3 tau of samples, at most a tenth of the record
    assert warmup_samples(1000, 1e-3, 0.01) == 30
    assert warmup_samples(1000, 1e-3, 10.0) == 100
    wrong[29] = 2.0
    assert eq87_error(x, wrong, 1.0, [0, 500], 1e-3, 0.01) == 0.0
    wrong[30] = 1.5
    assert eq87_error(x, wrong, 1.0, [0, 500], 1e-3, 0.01) == pytest.approx(50.0)


@pytest.mark.parametrize("error, identifiable, x_max, verdict", [
    (4.9, None, 10.0, EXPLAINS), (5.0, True, 10.0, EXPLAINS), (5.01, None, 10.0, DOES_NOT_EXPLAIN),
    (1.0, False, 10.0, DOES_NOT_EXPLAIN), (1.0, True, 1e-5, DOES_NOT_EXPLAIN)])
def test_judge(error, identifiable, x_max, verdict):
    got, reasons = judge(error, 1.0, THRESHOLD_PERCENT, identifiable, x_max)
    assert got == verdict and bool(reasons) == (verdict == DOES_NOT_EXPLAIN)


def test_the_shipped_non_twin_data_are_explained_on_their_held_out_fifth():
    params, rep = fit_csv(DATA)
    n = len(read_measurements(DATA))
    fit = params.fit
    assert fit["verdict"] == EXPLAINS and fit["verdict_reasons"] == []
    assert fit["validation_error_percent"] <= fit["verdict_threshold_percent"] == 5.0
    assert rep.n_samples + fit["n_validation_samples"] == n   # the fit never saw them
    assert fit["n_validation_samples"] == round(0.2 * n)
    assert ActuatorParameters.from_json(params.to_json()) == params


def test_metres_labelled_um_give_a_verdict_not_only_a_warning():
    data = read_measurements(DATA)
    wrong = data.__class__(time=data.time, v=data.v, x=data.x * 1e-6, units=data.units)
    params, _ = fit_actuator(wrong)
    assert params.fit["verdict"] == DOES_NOT_EXPLAIN
    assert any("unit" in reason for reason in params.fit["verdict_reasons"])


@pytest.fixture(scope="module")
def forc(tmp_path_factory):
    """Nine quasi-static records (no time column) of a saturating actuator with positive
    currents only, and their fit with the default split (the last record held out)."""
    from lab_data import forc_records, write_lab_csv
    folder = tmp_path_factory.mktemp("forc")
    files = [write_lab_csv(folder / f"f{i + 1}.csv", v, x) for i, (v, x) in enumerate(forc_records())]
    out = folder / "params.json"
    assert main(["identify", *map(str, files), "--quasi-static", "--v-col", "Current",
                 "--x-col", "Displacement", "--out", str(out)]) == 0
    return files, out


def test_verdict_agrees_with_the_error_and_the_threshold(forc, capsys):
    _files, out = forc
    fit = json.loads(out.read_text())["fit"]
    explained = fit["validation_error_percent"] <= fit["verdict_threshold_percent"]
    assert fit["verdict"] == (EXPLAINS if explained else DOES_NOT_EXPLAIN)
    assert fit["verdict"] == DOES_NOT_EXPLAIN            # a shape ASPI cannot follow
    assert any("ASPI family cannot describe" in r for r in fit["verdict_reasons"])
    assert fit["n_records"] == 8 and fit["validation"] == "the last record (f9.csv)"


def test_validate_files_hold_out_what_the_default_split_holds_out(forc, tmp_path):
    files, out = forc
    again = tmp_path / "again.json"
    assert main(["identify", *map(str, files[:-1]), "--validate", str(files[-1]),
                 "--quasi-static", "--v-col", "Current", "--x-col", "Displacement",
                 "--out", str(again)]) == 0
    a, b = json.loads(out.read_text())["fit"], json.loads(again.read_text())["fit"]
    assert b["validation_error_percent"] == pytest.approx(a["validation_error_percent"], rel=1e-12)
    assert b["validation"] == "the --validate files"


def test_threshold_decides_the_verdict_and_is_recorded(forc, tmp_path):
    files, out = forc
    error = json.loads(out.read_text())["fit"]["validation_error_percent"]
    for threshold, verdict in ((error * 1.001, EXPLAINS), (error * 0.999, DOES_NOT_EXPLAIN)):
        path = tmp_path / f"{threshold:g}.json"
        assert main(["identify", *map(str, files), "--quasi-static", "--v-col", "Current",
                     "--x-col", "Displacement", "--threshold", str(threshold),
                     "--out", str(path)]) == 0
        fit = json.loads(path.read_text())["fit"]
        assert fit["verdict"] == verdict and fit["verdict_threshold_percent"] == threshold


@pytest.mark.slow
def test_build_refuses_a_file_that_does_not_explain_the_data_unless_forced(forc, tmp_path, capsys):
    _files, out = forc
    capsys.readouterr()
    assert main(["build", "--params", str(out), "--out", str(tmp_path / "fmus")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "'does not explain the data'" in err and "--force" in err
    assert not (tmp_path / "fmus").exists()
    assert main(["build", "--params", str(out), "--out", str(tmp_path / "fmus"), "--force"]) == 0
    assert (tmp_path / "fmus" / "AspiController.fmu").exists()


def test_a_verdict_other_than_the_two_is_refused():
    params, _ = fit_csv(DATA, quasi_static=True)
    data = params.to_dict()
    data["fit"]["verdict"] = "fine"
    with pytest.raises(ValueError, match="fit.verdict = 'fine'"):
        ActuatorParameters.from_dict(data)


def test_family_mismatch_names_a_dead_zone_then_saturation_only():
    from aspifmu.verdict import family_mismatch
    v = np.linspace(0.0, 3.0, 3001)
    s_curve = 30.0 / (1.0 + np.exp(-6.0 * (v - 1.5)))        # flat, steep, flat
    assert family_mismatch(v, s_curve) is not None
    assert family_mismatch(v - 0.03, s_curve) is not None     # a little noise below 0
    assert family_mismatch(v, 10.0 * v) is None               # a straight line
    assert family_mismatch(v, 30.0 * (1.0 - np.exp(-2.0 * v))) is None   # no dead zone
    assert family_mismatch(v - 1.5, s_curve) is None          # both signs
