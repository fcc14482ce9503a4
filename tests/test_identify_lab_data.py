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
                   for t, v, x in zip(d.time, d.v, d.x, strict=False))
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
