"""Identification of a lab's own files (aspifmu.from_data, ``aspifmu identify``): columns
named by the lab, several records, quasi-static data without a time column."""
from pathlib import Path

import numpy as np
import pytest
from aspifmu.cli import main
from aspifmu.csvio import read_measurements
from aspifmu.paramfile import ActuatorParameters

DATA = Path(__file__).resolve().parent.parent / "examples" / "data" / "nontwin.csv"


def _lab_copy(tmp_path):
    """nontwin.csv as a lab exports it: its own names, ms and mm, semicolons, decimal commas."""
    d = read_measurements(DATA)
    rows = "".join(f"{t * 1e3:.6f};{v:.10g};{x * 1e-3:.12g}\n".replace(".", ",")
                   for t, v, x in zip(d.time, d.v, d.x, strict=True))
    path = tmp_path / "lab.csv"
    path.write_text("Time [ms];Current [A];Displacement [mm]\n" + rows)
    return path


def test_identify_reads_the_labs_columns_and_fits_the_same_actuator(tmp_path, capsys):
    lab = _lab_copy(tmp_path)
    assert main(["identify", str(lab), "--out", str(tmp_path / "p.json")]) == 2
    err = capsys.readouterr().err
    assert "Time [ms], Current [A], Displacement [mm]" in err and "--v-col" in err
    assert main(["identify", str(lab), "--v-col", "current", "--x-col", "Displacement [mm]",
                 "--out", str(tmp_path / "lab.json")]) == 0
    assert main(["identify", str(DATA), "--out", str(tmp_path / "plain.json")]) == 0
    lab_fit = ActuatorParameters.load(tmp_path / "lab.json")
    plain = ActuatorParameters.load(tmp_path / "plain.json")
    assert lab_fit.tau == pytest.approx(plain.tau, rel=1e-9)
    assert lab_fit.sample_time == pytest.approx(plain.sample_time, rel=1e-9)
    np.testing.assert_allclose(lab_fit.aspi.p, plain.aspi.p, rtol=1e-6, atol=1e-9)


def weights(prm):
    """The fitted numbers p0, p, q, g1, g2."""
    return np.concatenate(([prm.p0], prm.p, prm.q, [prm.g1, prm.g2]))


def _records(dt, tau=None):
    """Three records of the paper model, each from the demagnetised state: a decaying
    sine, a FORC-like rise and fall, a sine of another frequency; with tau each one's
    lag starts from a displacement of its own."""
    from aspifmu import _core, hysteresis, paper_parameters
    prm = paper_parameters()
    t = np.arange(0.0, 4.0, dt)
    vs = [5.0 * np.exp(-0.3 * t) * np.sin(2 * np.pi * t),
          np.interp(t, [0, 1.5, 2.5, 4.0], [0.0, 5.5, -2.0, 3.0]),
          -4.0 * np.sin(2 * np.pi * 0.7 * t)]
    us = [hysteresis(prm, v) for v in vs]
    if tau is None:
        return prm, vs, us, None
    x0s = [0.0, 0.4, -0.3]
    return prm, vs, [_core.filter_first_order(dt, tau, a, u) for a, u in zip(x0s, us, strict=True)], x0s


def test_records_each_from_their_own_state_recover_the_model():
    """Several records, one set of weights and one tau: exact on data of the model,
    while the same records joined into one series carry one record's memory into the
    next and are not fitted exactly."""
    from aspifmu import identify
    prm, vs, xs, _ = _records(1e-3)
    est, rep = identify(vs, xs, prm.r, prm.c)
    assert np.max(np.abs(weights(est) - weights(prm))) <= 1e-9
    assert rep.record_starts == [0, vs[0].size, 2 * vs[0].size]
    assert rep.n_samples == 3 * vs[0].size
    _est, joined = identify(np.concatenate(vs), np.concatenate(xs), prm.r, prm.c)
    assert joined.model_error_percent > 1e3 * rep.model_error_percent
    prm, vs, xs, x0s = _records(1e-3, tau=0.05)
    est, rep = identify(vs, xs, prm.r, prm.c, dt=1e-3)
    assert rep.tau == pytest.approx(0.05, rel=1e-4)
    assert np.max(np.abs(weights(est) - weights(prm))) <= 1e-3
    np.testing.assert_allclose(rep.x0_records, x0s, atol=1e-4)
    est2, rep2 = identify(vs, xs, prm.r, prm.c, dt=1e-3, x0=x0s)
    assert rep2.tau == pytest.approx(0.05, rel=1e-4)
    assert rep2.x0_records == x0s
    with pytest.raises(ValueError, match="one initial displacement"):
        identify(vs, xs, prm.r, prm.c, dt=1e-3, x0=[0.0])
    with pytest.raises(ValueError, match=r"v\[1\] and x\[1\]: lengths differ"):
        identify(vs, [xs[0], xs[1][:-1], xs[2]], prm.r, prm.c)


@pytest.fixture(scope="module")
def forc_files(tmp_path_factory):
    """Nine quasi-static records of a saturating actuator, positive currents only, as the
    lab writes them: no time column."""
    from lab_data import forc_records, write_lab_csv
    folder = tmp_path_factory.mktemp("forc")
    return [write_lab_csv(folder / f"f{i + 1}.csv", v, x)
            for i, (v, x) in enumerate(forc_records())]


def test_nine_quasi_static_records_without_time_column(forc_files, tmp_path, capsys):
    out = tmp_path / "forc.json"
    args = ["identify", *map(str, forc_files), "--quasi-static", "--v-col", "Current",
            "--x-col", "Displacement", "--out", str(out)]
    assert main(args) == 0
    text = capsys.readouterr().out
    params = ActuatorParameters.load(out)
    # the last record is held out for validation (tests/test_verdict.py)
    assert params.tau is None and params.fit["n_records"] == 8
    assert params.fit["n_samples"] == sum(len(read_measurements(
        f, v_col="Current", x_col="Displacement", require_time=False)) for f in forc_files[:-1])
    assert "in 8 records" in text
    assert main(args[:10] + ["--v-col", "Current", "--x-col", "Displacement",
                             "--out", str(tmp_path / "x.json")]) == 2
    assert "no time column" in capsys.readouterr().err


def test_the_readme_walk_through_prints_what_identify_prints(tmp_path, monkeypatch, capsys):
    """README.md's own-actuator walk-through shows the output of `aspifmu identify` on the
    shipped data: re-run here, so that its numbers are the program's."""
    readme = (DATA.parents[2] / "README.md").read_text(encoding="utf-8")
    command = "$ aspifmu identify examples/data/nontwin.csv --out params.json\n"
    shown = readme.split(command, 1)[1].split("\n$ ", 1)[0].splitlines()
    monkeypatch.chdir(tmp_path)
    assert main(["identify", str(DATA), "--out", "params.json"]) == 0
    assert capsys.readouterr().out.splitlines() == shown
