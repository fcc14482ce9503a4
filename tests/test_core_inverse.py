"""The exact per-step ASPI inverse (docs/model.md §4) through aspifmu.inverse_hysteresis."""
import numpy as np
import pytest
from aspifmu import AspiParameters, _core, hysteresis, inverse_hysteresis, inverse_hysteresis_detail, paper_parameters
from aspifmu.operators import INV_ABOVE, INV_BELOW, INV_EXACT

V_MIN, V_MAX = -6.0, 6.0


def reversal_input(n=20000, amplitude=5.5, seed=0):
    """An input with many reversals and minor loops, inside +-amplitude."""
    t = np.linspace(0.0, 10.0, n)
    rng = np.random.default_rng(seed)
    v = (np.exp(-0.08 * t) * np.sin(2 * np.pi * 0.6 * t)
         + 0.35 * np.sin(2 * np.pi * 4.7 * t) * np.cos(2 * np.pi * 0.23 * t)
         + 0.05 * np.sin(2 * np.pi * 21.0 * t) + 0.02 * rng.standard_normal(n))
    return amplitude * v / np.max(np.abs(v))


def random_valid_model(rng):
    """A random valid model that is strictly increasing in v on [-6, 6] with any frozen
    memory: play and shift slopes are >= 0, so p0 > 2 g1 max|v| suffices."""
    n, m = int(rng.integers(0, 17)), int(rng.integers(0, 9))
    p0 = rng.uniform(0.03, 1.0)
    return AspiParameters(
        p0=p0, p=rng.uniform(0.0, 1.0, n) * (rng.random(n) < 0.8),
        r=np.sort(rng.uniform(0.0, 4.0, n)), q=rng.uniform(0.0, 0.5, m),
        c=rng.uniform(0.3, 2.5, m), g1=rng.uniform(0.0, 0.8) * p0 / (2 * 6.0),
        g2=rng.uniform(0.0, 1.0), R1=float(rng.choice([100.0, rng.uniform(0.3, 3.0)])))


def assert_inverse_exact(prm, ud, v_ref=None):
    res = inverse_hysteresis_detail(prm, ud, V_MIN, V_MAX)
    assert np.all(res.status == INV_EXACT)
    assert np.all((res.v >= V_MIN) & (res.v <= V_MAX))
    assert np.max(np.abs(res.residual)) <= 1e-10
    assert np.all(res.iterations <= _core.INVERSE_MAX_ITER)
    # the composition, simulated forward from the committed inverse's output
    np.testing.assert_allclose(hysteresis(prm, res.v), ud, rtol=0, atol=1e-10)
    if v_ref is not None:  # strictly increasing: the solution is unique
        np.testing.assert_allclose(res.v, v_ref, rtol=0, atol=1e-9)
    return res


def test_paper_model_composes_to_identity():
    prm = paper_parameters()
    v_ref = reversal_input()
    ud = hysteresis(prm, v_ref)
    res = assert_inverse_exact(prm, ud, v_ref)
    assert np.median(res.iterations) <= 8  # a few evaluations per sample, not a bisection


def test_paper_model_sinusoids_of_fig10():
    prm = paper_parameters()
    t = np.arange(0, 2.0, 1e-4)
    for B1 in (2.0, 5.0, 10.0):  # u_d = B1 sin 2 pi t (within reach of +-6 A)
        ud = B1 * np.sin(2 * np.pi * t)
        assert_inverse_exact(prm, ud)


@pytest.mark.parametrize("seed", range(8))
def test_random_models_compose_to_identity(seed):
    rng = np.random.default_rng(seed)
    prm = random_valid_model(rng)
    v_ref = reversal_input(6000, amplitude=rng.uniform(1.0, 5.9), seed=seed)
    assert_inverse_exact(prm, hysteresis(prm, v_ref), v_ref)


def test_out_of_reach_targets_clamp_inside_the_bracket_with_residual():
    prm = paper_parameters()
    top = hysteresis(prm, [0.0, V_MAX])[-1]
    ud = np.array([0.0, 5.0, top + 3.0, 1e6, 2.0, -1e6, -3.0, np.finfo(float).max / 1e10])
    res = inverse_hysteresis_detail(prm, ud, V_MIN, V_MAX)
    assert np.all(np.isfinite(res.v)) and np.all(np.isfinite(res.residual))
    assert np.all((res.v >= V_MIN) & (res.v <= V_MAX))
    assert res.v[2] == V_MAX and res.status[2] == INV_ABOVE and res.residual[2] < 0
    assert res.v[3] == V_MAX and res.status[3] == INV_ABOVE
    assert res.v[5] == V_MIN and res.status[5] == INV_BELOW and res.residual[5] > 0
    # astronomically far: Pi_k(v_min) - u_d and Pi_k(v_max) - u_d round to the same value;
    # the tie goes to the bound on the target's side
    assert res.status[7] == INV_ABOVE and res.v[7] == V_MAX
    far = inverse_hysteresis_detail(prm, np.array([-3.0, 1e20, -1e20]), V_MIN, V_MAX)
    assert far.v[1] == V_MAX and far.status[1] == INV_ABOVE
    assert far.v[2] == V_MIN and far.status[2] == INV_BELOW
    reachable = [0, 1, 4, 6]
    assert np.all(res.status[reachable] == INV_EXACT)
    # the reported residual is the model output at the returned v minus the target
    np.testing.assert_allclose(res.residual, hysteresis(prm, res.v) - ud, rtol=1e-12, atol=1e-10)
    v, r = inverse_hysteresis(prm, ud, V_MIN, V_MAX, return_residual=True)
    np.testing.assert_array_equal(v, res.v)
    np.testing.assert_array_equal(r, res.residual)


def test_non_monotone_bracket_stays_inside_and_reports_residual():
    # the paper model decreases after a reversal above 6.41 A (docs/model.md §2)
    prm = paper_parameters()
    t = np.arange(0, 3.0, 1e-3)
    ud = 12.0 * np.sin(2 * np.pi * t) + 2.0
    res = inverse_hysteresis_detail(prm, ud, -8.0, 8.0)
    assert np.all(np.isfinite(res.v)) and np.all(np.isfinite(res.residual))
    assert np.all((res.v >= -8.0) & (res.v <= 8.0))
    np.testing.assert_allclose(res.residual, hysteresis(prm, res.v) - ud, rtol=1e-12, atol=1e-9)
    exact = res.status == INV_EXACT
    assert np.all(np.abs(res.residual[exact]) <= 1e-9)
    assert np.all(res.iterations <= _core.INVERSE_MAX_ITER)


def test_bad_inputs_raise():
    prm = paper_parameters()
    with pytest.raises(ValueError, match="v_min"):
        inverse_hysteresis(prm, [1.0], 2.0, 1.0)
    with pytest.raises(ValueError, match="v_min"):
        inverse_hysteresis(prm, [1.0], -np.inf, 1.0)
    with pytest.raises(ValueError, match="v_min"):
        inverse_hysteresis(prm, [1.0], "low", 1.0)
    with pytest.raises(ValueError, match="v_max"):
        inverse_hysteresis(prm, [1.0], -1.0, None)
    with pytest.raises(ValueError, match=r"ud\[1\]"):
        inverse_hysteresis(prm, [1.0, np.nan])
    with pytest.raises(ValueError, match="1-D"):
        inverse_hysteresis(prm, np.ones((2, 2)))
    with pytest.raises(ValueError, match="AspiParameters"):
        inverse_hysteresis({"p0": 1}, [1.0])
    with pytest.raises(ValueError, match=r"v\[0\]"):
        hysteresis(prm, [np.inf])
