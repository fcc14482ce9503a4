"""The time-scale rows of aspifmu reproduce (aspifmu.experiments.time_scales): the fast
preset and the reference steps, held to what the controller documents."""
import numpy as np
import pytest
from aspifmu.experiments import EXPERIMENTS, time_scales


@pytest.fixture(scope="module")
def result(fmus):
    return time_scales.run({k: str(v) for k, v in fmus.items()})


def test_rows_are_part_of_reproduce():
    assert time_scales in EXPERIMENTS


def test_every_time_scale_claim_holds(result):
    assert len(result.claims) == 5
    failed = [(c.what, c.this_run) for c in result.claims if c.holds is not True]
    assert not failed, failed


def test_fast_preset_run(result):
    """tau = tauModel = 1e-3 s, h = 1e-4 s, 20 s: no re-initialisation, max |e| over the
    last 5 s <= 0.1 um, sign changes of the increment of v on at most 5 % of the samples."""
    m = result.merits["fast"]
    assert m["resets"] == 0 and m["steady_error"] <= 0.1 and m["sign_changes"] <= 0.05
    track = result.run("fast_tracking").result
    assert track["time"][1] - track["time"][0] == pytest.approx(1e-4)
    assert np.all((track["e"] > track["funnelLow"]) & (track["e"] < track["funnelUp"]))


def test_reference_steps_run(result):
    """xd = 0, +3, -3, +3, -3 um each 5 s: one re-initialisation per jump (4) and
    |e| <= 0.1 um from 1 s after each jump to the next, at every sample."""
    res = result.run("steps").result
    assert int(res["controller.funnelResets"][-1]) == 4
    track = result.run("steps_tracking").result
    t = track["time"]
    for a, b in zip((0.0, 5.0, 10.0, 15.0, 20.0), (5.0, 10.0, 15.0, 20.0, 25.0), strict=False):
        window = (t >= a + 1.0 - 1e-9) & (t < b - 1e-9)
        assert np.max(np.abs(track["e"][window])) <= 0.1, (a, b)
    # each jump is one re-initialisation, counted at the jump
    jumps = np.flatnonzero(np.diff(res["controller.funnelResets"]) > 0)
    assert np.allclose(res["time"][jumps] // 5.0 * 5.0, [5.0, 10.0, 15.0, 20.0])


def test_the_steps_runs_funnel_exits_say_they_are_intended(fmus):
    """Issue 20: `reproduce` printed "funnel left at t = 5 ... and 3 more" without saying that it
    came from the reference-steps run, whose jumps are meant to leave the funnel."""
    from aspifmu import presets
    with pytest.warns(RuntimeWarning, match=r"time_scales experiment, reference steps at t = 5, 10, 15, 20 s "
                                            r"\(a funnel exit at each jump is intended"):
        time_scales._preset_run(fmus, presets.load("paper"), reference=time_scales.STEPS, x0=0.0, stop=6.0)
