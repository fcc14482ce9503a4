"""The analytic compensation error of docs/model.md §5 against simulation."""
import numpy as np
import pytest
from aspifmu import AspiParameters, compensation_error, hysteresis, paper_parameters


def mismatched(prm, rng, spread=0.5):
    """An estimate of prm with every weight, slope and g off by up to +-spread (same r)."""
    def f(x):
        return np.asarray(x) * rng.uniform(1 - spread, 1 + spread, np.shape(x))
    return prm.replace(p0=float(f(prm.p0)), p=f(prm.p), q=f(prm.q), c=f(prm.c),
                       g1=float(f(prm.g1)), g2=float(f(prm.g2)))


def random_true_model(rng):
    n, m = int(rng.integers(1, 17)), int(rng.integers(0, 9))
    p0 = rng.uniform(0.05, 1.0)
    return AspiParameters(p0=p0, p=rng.uniform(0.0, 1.0, n), r=np.sort(rng.uniform(0.0, 3.0, n)),
                          q=rng.uniform(0.0, 0.4, m), c=rng.uniform(0.4, 2.0, m),
                          g1=rng.uniform(0.0, 0.4) * p0 / 12.0, g2=rng.uniform(0.0, 1.0),
                          R1=float(rng.choice([100.0, rng.uniform(0.5, 3.0)])))


def target(model, seed, n=4000):
    """A reachable u_d with reversals and minor loops: the estimated model's output."""
    rng = np.random.default_rng(seed)
    t = np.linspace(0.0, 4.0, n)
    v = (4.0 * np.exp(-0.2 * t) * np.sin(2 * np.pi * t) + 0.8 * np.sin(2 * np.pi * 6.3 * t)
         + 0.05 * rng.standard_normal(n))
    return hysteresis(model, v)


@pytest.mark.parametrize("seed", range(10))
def test_formula_equals_simulation_under_random_mismatch(seed):
    rng = np.random.default_rng(seed)
    true = paper_parameters() if seed < 4 else random_true_model(rng)
    model = mismatched(true, rng)
    ce = compensation_error(true, model, target(model, seed))
    assert ce.reachable
    assert np.max(np.abs(ce.e_simulated)) > 1e-3  # the mismatch really leaves an error
    np.testing.assert_allclose(ce.e, ce.e_simulated, rtol=0, atol=1e-10)
    assert ce.max_discrepancy <= 1e-10
    # phi of docs/model.md §5
    S = true.p0 + np.concatenate(([0.0], np.cumsum(true.p)))
    S_hat = model.p0 + np.concatenate(([0.0], np.cumsum(model.p)))
    assert ce.phi_slope_0 == pytest.approx(true.p0 / model.p0, rel=1e-14)
    assert ce.phi_slope_Lambda == pytest.approx(S[-1] / S_hat[-1], rel=1e-14)
    assert ce.phi_slope_0 + np.sum(ce.phi_jumps) == pytest.approx(ce.phi_slope_Lambda, rel=1e-12)
    # Lemma 3's kind of bound on d_b
    assert np.max(np.abs(ce.d_b)) <= ce.D_strict
    if true.R1 == model.R1 and (np.all(ce.phi_jumps >= 0) or np.all(ce.phi_jumps <= 0)):
        assert np.max(np.abs(ce.d_b)) <= ce.D


def test_exact_model_leaves_no_error():
    prm = paper_parameters()
    ce = compensation_error(prm, prm, target(prm, 0))
    assert ce.phi_slope_0 == 1.0 and ce.phi_slope_Lambda == 1.0
    np.testing.assert_array_equal(ce.phi_jumps, 0.0)
    np.testing.assert_allclose(ce.e, 0.0, atol=1e-10)
    np.testing.assert_allclose(ce.e_simulated, 0.0, atol=1e-10)
    assert ce.D == pytest.approx(2 * prm.R1)  # |(1 + 1) R1| + |Lambda (1 - 1)|


def test_only_a_gain_error_is_linear():
    # every PI weight scaled by k and H identical: phi is linear with slope 1/k,
    # and with H = 0 the compensated system is exactly u = u_d / k
    true = paper_parameters().replace(q=[], c=[], g1=0.0, g2=0.0)
    model = true.replace(p0=2 * true.p0, p=2 * true.p)
    ud = target(model, 3)
    ce = compensation_error(true, model, ud)
    np.testing.assert_allclose(ce.phi_jumps, 0.0, atol=1e-15)
    np.testing.assert_allclose(ce.e_simulated, 0.5 * ud, rtol=0, atol=1e-10)
    np.testing.assert_allclose(ce.e, 0.5 * ud, rtol=0, atol=1e-10)


def test_thresholds_must_match():
    true = paper_parameters()
    model = true.replace(r=true.r * 1.01)
    with pytest.raises(ValueError, match="thresholds r"):
        compensation_error(true, model, [0.0, 1.0])
    with pytest.raises(ValueError, match="true_params"):
        compensation_error(None, true, [0.0])
