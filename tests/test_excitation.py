"""aspifmu excite: the bench signal of aspifmu.excitation and the CSV it writes."""
import math

import numpy as np
import pytest
from aspifmu.cli import main
from aspifmu.excitation import FACTORS, MIN_CYCLES, MIN_SAMPLES_PER_PERIOD, excitation


def test_segments_repeat_one_path_at_each_rate():
    sig = excitation((-2.0, 4.0), 0.01, 1e-4)
    corner = 1.0 / (2 * math.pi * 0.01)
    assert sig.frequencies == pytest.approx([k * corner for k in FACTORS
                                             if k * corner <= 1 / (MIN_SAMPLES_PER_PERIOD * 1e-4)])
    assert list(sig.frequencies) == sorted(sig.frequencies, reverse=True)  # quasi-static last
    assert np.min(sig.v) == pytest.approx(-2.0, abs=1e-3) and np.max(sig.v) == pytest.approx(4.0, abs=1e-3)
    assert np.all(np.diff(sig.time) == pytest.approx(1e-4))
    # every segment: the same reversal depths (rate-independent path), ending at the centre
    depths = []
    for (i0, i1), f in zip(sig.segments, sig.frequencies, strict=True):
        seg = sig.v[i0:i1 + 1]
        step = 2 * math.pi * f * 1e-4 * 3.0       # the most v moves in one sample
        assert abs(seg[0] - 1.0) <= step and abs(seg[-1] - 1.0) <= step
        assert (i1 - i0) * 1e-4 == pytest.approx(sig.cycles / f, abs=2e-4)
        k = np.flatnonzero(np.diff(np.sign(np.diff(seg))) != 0) + 1   # the reversals
        depths.append(np.sort(np.abs(seg[k] - 1.0))[::-1][:2 * sig.cycles - 2])
    for d in depths[1:]:
        np.testing.assert_allclose(d, depths[-1], atol=0.05)


def test_duration_sets_the_cycles_and_a_rest_first():
    base = excitation((-6.0, 6.0), 0.02, 2.5e-4)
    per_cycle = sum(1 / f for f in base.frequencies)
    sig = excitation((-6.0, 6.0), 0.02, 2.5e-4, duration=4.5 * per_cycle)
    assert sig.cycles == 4 and sig.rest == pytest.approx(0.5 * per_cycle)
    assert sig.time[-1] == pytest.approx(4.5 * per_cycle, abs=2.5e-4)
    assert np.all(sig.v[:sig.segments[0][0]] == 0.0)
    with pytest.raises(ValueError, match="duration"):
        excitation((-6.0, 6.0), 0.02, 2.5e-4, duration=(MIN_CYCLES - 0.5) * per_cycle)


@pytest.mark.parametrize("kwargs, match", [
    ({"current_range": (1.0, 1.0)}, "LO < HI"),
    ({"tau_guess": -1.0}, "tau guess"),
    ({"sample_time": 0.01}, "sample time"),      # too coarse for the fast segments
])
def test_bad_input_names_what_to_change(kwargs, match):
    args = {"current_range": (-1.0, 1.0), "tau_guess": 0.02, "sample_time": 2.5e-4, **kwargs}
    with pytest.raises(ValueError, match=match):
        excitation(args["current_range"], args["tau_guess"], args["sample_time"])


def test_cli_writes_time_v_and_never_overwrites(tmp_path, capsys):
    out = tmp_path / "signal.csv"
    argv = ["excite", "--current-range", "-6", "6", "--tau-guess", "0.02",
            "--sample-time", "2.5e-4", "--out", str(out)]
    assert main(argv) == 0
    text = out.read_text()
    assert text.splitlines()[0] == "time,v"
    data = np.loadtxt(out, delimiter=",", skiprows=1)
    sig = excitation((-6.0, 6.0), 0.02, 2.5e-4)
    np.testing.assert_allclose(data[:, 1], sig.v, atol=1e-8)
    out.write_text("mine\n")
    capsys.readouterr()
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "--force" in err
    assert out.read_text() == "mine\n"
    assert main(argv + ["--force"]) == 0
    assert out.read_text() == text
