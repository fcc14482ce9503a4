"""The controller's chatter monitor (fmu_src/sources/chatter.[ch], docs/model.md §8.7), driven
through the extension (aspifmu._core.chatter_series runs the C over a command sequence): the
period-2 oscillation, differenced white noise and smooth tracking read as the decomposition
says, the oscillating share of a mixture is estimated, dvRms is the rms of dv, and an episode
begins once, after the warm-up, with hysteresis."""
import numpy as np
import pytest
from aspifmu import _core

N = _core.CHATTER_STEPS
V_MIN, V_MAX = -6.0, 6.0


def series(v):
    return _core.chatter_series(np.asarray(v, dtype=float), V_MIN, V_MAX)


def warm(x):
    """The values after the warm-up (the monitor has averaged N steps)."""
    return x[N + 3:]


@pytest.mark.parametrize("amplitude,offset", [(0.5, 0.0), (1e-3, 2.0), (3.0, -2.5)])
def test_a_period_2_oscillation_reads_1_and_its_dv_rms_is_twice_the_amplitude(amplitude, offset):
    k = np.arange(4 * N)
    chatter, rms, begins = series(offset + amplitude * (-1.0) ** k)
    assert np.all(warm(chatter) >= 0.9) and chatter[-1] == pytest.approx(1.0, abs=1e-4)
    np.testing.assert_allclose(rms[3:], 2 * amplitude, rtol=1e-12)  # |dv| = 2 amplitude, bias-corrected
    assert np.flatnonzero(begins).tolist() == [N + 2]  # one episode, when the warm-up is complete


def test_a_period_2_oscillation_on_a_tracking_ramp_reads_its_share():
    """dv = ramp slope s plus (-1)^k 2a: P = 4 a^2, S = s^2, so the share is 4a^2 / (4a^2 + s^2)."""
    k = np.arange(4 * N)
    s, a = 0.004, 0.002
    chatter, _rms, _b = series(-5.0 + s * k + a * (-1.0) ** k)
    assert chatter[-1] == pytest.approx(4 * a * a / (4 * a * a + s * s), abs=1e-4)


@pytest.mark.parametrize("seed", [1, 2, 3])
def test_differenced_white_noise_does_not_read_as_chatter(seed):
    """v = white noise: dv changes sign on about 2/3 of the steps, yet chatter reads ~0 (its
    expectation is 0; the clip at 0 leaves a small positive mean)."""
    v = np.random.default_rng(seed).normal(0.0, 0.3, 40 * N)
    dv = np.diff(v)
    assert np.mean(dv[1:] * dv[:-1] < 0) > 0.6   # a sign-change count would call it chatter
    chatter, rms, begins = series(v)
    assert chatter[-1] <= 0.1 and np.mean(warm(chatter)) <= 0.05
    assert np.quantile(warm(chatter), 0.99) < 0.2 and not begins.any()
    assert np.mean(warm(rms)) == pytest.approx(0.3 * np.sqrt(2), rel=0.05)


@pytest.mark.parametrize("share", [0.25, 0.5, 0.75])
def test_a_period_2_oscillation_under_measurement_noise_reads_its_share(share):
    """P / (P + N): period-2 dv of power P plus differenced white noise of power N."""
    rng = np.random.default_rng(7)
    n, sigma = 60 * N, 0.1
    noise_power = 2 * sigma ** 2
    amplitude = np.sqrt(share / (1 - share) * noise_power) / 2
    v = amplitude * (-1.0) ** np.arange(n) + rng.normal(0.0, sigma, n)
    chatter, _rms, _b = series(v)
    assert np.mean(warm(chatter)) == pytest.approx(share, abs=0.05)


@pytest.mark.parametrize("omega,h", [(1.0, 1e-3), (1.0, 4e-3), (20.0, 1e-3)])
def test_smooth_tracking_reads_0(omega, h):
    t = np.arange(8 * N) * h
    chatter, rms, begins = series(5.0 * np.sin(omega * t))
    assert np.max(warm(chatter)) <= 1e-3 and not begins.any()
    assert np.max(rms) <= 5.0 * omega * h * 1.01


def test_a_decaying_start_up_transient_reads_0():
    """A large transient that dies out (a smooth decay with undershoot), then slow
    tracking: the lag-2 difference is large where the motion is not stationary, so the
    transient does not read as an oscillation while it dominates the averages."""
    k = np.arange(6 * N)
    v = 3.0 * np.exp(-k / 3.0) * np.cos(0.6 * k) + 1e-3 * k / N
    chatter, _rms, begins = series(v)
    assert np.max(chatter) == 0.0 and not begins.any()


def test_a_resting_command_with_rounding_jitter_reads_0():
    k = np.arange(4 * N)
    chatter, _rms, begins = series(1.0 + 1e-15 * (-1.0) ** k)
    assert np.max(chatter) <= 1e-9 and not begins.any()


def test_episodes_begin_once_and_end_below_the_lower_threshold():
    """Two bursts of oscillation with noisy tracking between: two episodes, one warning
    each. After a burst, chatter falls as the burst's power decays in the averages below
    the noise's (ln(burst power / noise power) = 7 windows here)."""
    rng = np.random.default_rng(3)
    k = np.arange(30 * N)
    burst = ((k > 4 * N) & (k < 8 * N)) | (k > 20 * N)
    v = 1e-3 * np.sin(k / N) + np.where(burst, 0.05 * (-1.0) ** k, 0.0) + rng.normal(0, 2e-3, k.size)
    chatter, _rms, begins = series(v)
    starts = np.flatnonzero(begins)
    assert len(starts) == 2 and 4 * N < starts[0] < 5 * N and 20 * N < starts[1] < 21 * N
    assert chatter[starts[0]] >= 0.3 and np.max(chatter[18 * N:20 * N]) < 0.15  # the first one ended


def test_nothing_before_the_warm_up():
    k = np.arange(N)
    chatter, rms, begins = series(0.5 * (-1.0) ** k)
    assert chatter[:3].tolist() == [0.0] * 3 and rms[:3].tolist() == [0.0] * 3
    assert chatter[-1] > 0.9 and not begins.any()  # the measure reads, the warning waits


def test_commands_outside_the_range_are_refused():
    with pytest.raises(ValueError, match="v_min, v_max"):
        series([0.0, 7.0])
    with pytest.raises(ValueError, match="v_max"):
        _core.chatter_series(np.zeros(3), 1.0, 1.0)
