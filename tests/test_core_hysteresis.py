"""The C core's operators and ASPI model through aspifmu._core: invariants, the analytic
PI inverse against the paper's printed numbers, and the left asymmetry of Fig. 9."""
import aspifmu
import numpy as np
import pytest
from aspifmu import AspiParameters, _core, hysteresis, paper_parameters, pi_inverse, pi_operator


def pi_part(prm):
    """The PI part of a model alone (no shifts, g = 0): P of docs/model.md §3."""
    return AspiParameters(p0=prm.p0, p=prm.p, r=prm.r, q=[], c=[], g1=0.0, g2=0.0, R1=prm.R1)


def reversal_signal(n=20000, amplitude=5.0, seed=0):
    """Many reversals and nested minor loops: a decaying slow sine with faster sines on top
    and a random component."""
    t = np.linspace(0.0, 10.0, n)
    rng = np.random.default_rng(seed)
    v = (amplitude * np.exp(-0.1 * t) * np.sin(2 * np.pi * 0.7 * t)
         + 0.3 * amplitude * np.sin(2 * np.pi * 5.3 * t) * np.cos(2 * np.pi * 0.31 * t)
         + 0.06 * amplitude * np.sin(2 * np.pi * 17.0 * t)
         + 0.02 * amplitude * rng.standard_normal(n))
    return v


def count_reversals(x):
    d = np.sign(np.diff(x))
    d = d[d != 0]
    return int(np.sum(d[1:] != d[:-1]))


# -- operators --------------------------------------------------------------------------

def test_play_and_stop_are_complementary_and_bounded():
    v = reversal_signal(5000)
    r = np.array([0.0, 0.1, 0.7, 2.0, 10.0])
    F = _core.play_series(r, v)
    E = _core.stop_series(r, v)
    np.testing.assert_allclose(F + E, np.repeat(v[:, None], r.size, axis=1), rtol=0, atol=1e-13)
    assert np.all(np.abs(E) <= r + 1e-15)
    np.testing.assert_array_equal(F[:, 0], v)           # F_0 = identity
    np.testing.assert_array_equal(F[:, -1], 0.0)        # threshold beyond the input: memory stays 0


def test_play_known_values():
    # r = 1: rise to 3 (w = v - 1), fall to 1 (w stays 2 within v +- 1), rise to 3.5 (w = 2.5)
    v = np.array([0.0, 1.0, 2.0, 3.0, 2.0, 1.0, 1.5, 2.0, 3.5])
    F = _core.play_series([1.0], v)[:, 0]
    np.testing.assert_array_equal(F, [0.0, 0.0, 1.0, 2.0, 2.0, 2.0, 2.0, 2.0, 2.5])


def test_model_at_zero_is_g2_and_decomposes_into_pi_and_h():
    prm = paper_parameters()
    assert hysteresis(prm, [0.0])[0] == pytest.approx(0.6205, abs=1e-15)   # Pi[0] = g2
    v = reversal_signal(4000)
    total = hysteresis(prm, v)
    pi = pi_operator(prm.p0, prm.p, prm.r, v)
    h = aspifmu.shift_part(prm, v)
    np.testing.assert_allclose(total, pi + h, rtol=0, atol=1e-12)
    np.testing.assert_allclose(hysteresis(pi_part(prm), v), pi, rtol=0, atol=1e-13)


def test_regressor_row_times_weights_is_the_model():
    prm = paper_parameters()
    v = reversal_signal(4000)
    C = _core.regressors(prm.core(), v)
    assert C.shape == (v.size, 1 + 8 + 3 + 2)
    weights = np.concatenate(([prm.p0], prm.p, prm.q, [prm.g1, prm.g2]))
    np.testing.assert_allclose(C @ weights, hysteresis(prm, v), rtol=0, atol=1e-12)
    np.testing.assert_array_equal(C[:, 0], v)
    np.testing.assert_array_equal(C[:, -2], -v ** 2)
    np.testing.assert_array_equal(C[:, -1], 1.0)
    np.testing.assert_allclose(C[:, 1:9], _core.play_series(prm.r, v), rtol=0, atol=0)


def test_left_shift_loops_only_for_negative_input():
    # Psi_c with c > 1: memory s <- max(c v, min(v, s)); for v >= 0 it is c v (no loop)
    prm = AspiParameters(p0=1.0, p=[], r=[], q=[1.0], c=[1.5], g1=0.0, g2=0.0, R1=100.0)
    t = np.linspace(0.0, 2.0, 8001)
    v = 2.0 * np.sin(2 * np.pi * t)
    h = aspifmu.shift_part(prm, v)
    pos = v >= 0
    np.testing.assert_allclose(h[pos], 1.5 * v[pos], rtol=0, atol=1e-15)
    # a loop at v < 0: descending branch s = v, ascending after the minimum -2:
    # s = max(1.5 v, -2) (t in (0.5, 0.75) descending, (0.75, 1) ascending)
    i_desc, i_asc = np.searchsorted(t, 0.6), np.searchsorted(t, 0.9)
    assert v[i_desc] == pytest.approx(v[i_asc], abs=1e-12)
    assert h[i_desc] == pytest.approx(v[i_desc], abs=1e-15)
    assert h[i_asc] == pytest.approx(max(1.5 * v[i_asc], -2.0), abs=1e-15)
    assert h[i_desc] - h[i_asc] > 0.5


def test_saturation_bounds_h():
    prm = AspiParameters(p0=1.0, p=[], r=[], q=[2.0], c=[1.2], g1=0.0, g2=0.5, R1=1.0)
    v = np.linspace(-3, 3, 601)
    h = aspifmu.shift_part(prm, v)
    assert np.max(np.abs(h)) == pytest.approx(1.0, abs=1e-15)
    assert np.all(np.abs(h) <= 1.0)


# -- first-order dynamics (exact ZOH, the FMU's convention) ---------------------------

def test_first_order_filter_convention_and_columns():
    h, tau, x0 = 1e-3, 0.1, 0.7
    decay, gain = _core.step_coefficients(h, tau)
    assert decay == pytest.approx(np.exp(-h / tau), rel=1e-15)
    assert gain == pytest.approx(-np.expm1(-h / tau), rel=1e-15)
    u = reversal_signal(3000)
    y = _core.filter_first_order(h, tau, x0, u)
    assert y[0] == x0
    np.testing.assert_allclose(y[1:], decay * y[:-1] + gain * u[:-1], rtol=0, atol=1e-14)
    U = np.column_stack([u, 2 * u, np.ones_like(u)])
    Y = _core.filter_columns(h, tau, 0.0, U)
    np.testing.assert_allclose(Y[:, 0], _core.filter_first_order(h, tau, 0.0, u), rtol=0, atol=0)
    np.testing.assert_allclose(Y[:, 1], 2 * Y[:, 0], rtol=1e-14, atol=1e-15)
    step = 1.0 - np.exp(-h * np.arange(u.size) / tau)
    np.testing.assert_allclose(Y[:, 2], step, rtol=0, atol=1e-12)
    np.testing.assert_allclose(_core.decay_series(h, tau, 50), np.exp(-h * np.arange(50) / tau),
                               rtol=1e-12)


# -- the analytic PI inverse (docs/model.md §3) --------------------------------------

def test_pi_inverse_reproduces_the_papers_printed_values():
    p0_inv, p_inv, r_inv = pi_inverse(paper_parameters())
    assert round(p0_inv, 4) == 35.2113
    np.testing.assert_array_equal(np.round(r_inv, 4),
                                  [0.0028, 1.0438, 1.3381, 1.6721, 2.0902, 3.0161, 3.5290, 4.5752])
    np.testing.assert_array_equal(np.round(p_inv, 4),
                                  [-34.0848, -0.1308, -0.1178, -0.1768, -0.0679, -0.0617,
                                   -0.0111, -0.0944])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pi_inverse_composes_to_identity_with_many_reversals(seed):
    rng = np.random.default_rng(100 + seed)
    if seed == 0:
        prm = pi_part(paper_parameters())
    else:
        n = int(rng.integers(1, 17))
        prm = AspiParameters(p0=rng.uniform(0.02, 1.0), p=rng.uniform(0.0, 1.0, n),
                             r=np.sort(rng.uniform(0.0, 4.0, n)), q=[], c=[], g1=0.0, g2=0.0)
    v = reversal_signal(20000, amplitude=5.0, seed=seed)
    assert count_reversals(v) > 500
    p0_inv, p_inv, r_inv = pi_inverse(prm)
    u = hysteresis(prm, v)
    np.testing.assert_allclose(pi_operator(p0_inv, p_inv, r_inv, u), v, rtol=0, atol=1e-12)
    w = reversal_signal(20000, amplitude=float(np.max(np.abs(u))), seed=seed + 7)
    np.testing.assert_allclose(hysteresis(prm, pi_operator(p0_inv, p_inv, r_inv, w)), w,
                               rtol=0, atol=1e-12)


# -- Fig. 9 left: the asymmetric loops -------------------------------------------------

def loop_gap(prm, B0, samples_per_period=40000):
    """Hysteresis gap (descending minus ascending branch at the same v) over the steady
    loop of v = B0 sin 2 pi t. With t_d = 1.5 - s and t_a = 2 + s both branches pass
    through v = B0 sin 2 pi s at sample instants, so no interpolation is needed."""
    N = samples_per_period
    t = np.arange(int(2.25 * N) + 1) / N
    u = hysteresis(prm, B0 * np.sin(2 * np.pi * t))
    k = np.arange(-N // 4, N // 4 + 1)
    v = B0 * np.sin(2 * np.pi * k / N)
    gap = u[int(1.5 * N) - k] - u[2 * N + k]
    return v, gap


@pytest.mark.parametrize("B0, paper_peak", [(3.0, 1.9), (5.0, 4.7), (8.0, 6.6)])
def test_fig9_gap_peaks_at_negative_current(B0, paper_peak):
    v, gap = loop_gap(paper_parameters(), B0)
    i = int(np.argmax(gap))
    assert v[i] < 0.0, f"gap peaks at v = {v[i]:.3f} A"
    # the paper prints two digits (1.9, 4.7, 6.6); the model gives 1.923, 4.651, 6.558
    assert gap[i] == pytest.approx(paper_peak, rel=0.05), f"B0 = {B0}: peak {gap[i]:.4f} um"
    # asymmetric: the gap at -v_peak is smaller than at v_peak
    j = int(np.argmin(np.abs(v + v[i])))
    assert gap[j] < gap[i]
    assert np.all(gap >= -1e-12)  # the descending branch lies above the ascending one
