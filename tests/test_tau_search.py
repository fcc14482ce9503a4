"""The tau search of identify (aspifmu.tau_search): the results of the previous search
(coarse grid, bounded Brent on the Gram residual, then a QR polish) on a fixed data set,
the envelope-theorem slope against finite differences, and BLAS threads limited."""
import math

import numpy as np
import pytest
from aspifmu import _core, hysteresis, identify, paper_parameters
from aspifmu.tau_search import DynamicFit

N, DT, TAU, X0 = 60_000, 1e-4, 0.1, 0.5

# identify() with the previous search (grid of 3 per decade, bounded Brent to 1e-8 in
# log tau on the Gram residual, parabolic polish on QR residuals) on data() below, one
# BLAS thread: (tau, model_error_percent, x0, rms_error)
PREVIOUS = {
    None: (0.09998940607251527, 0.4444495482027026, 0.5004679494232841, 0.009966461842255515),
    X0: (0.0999884735633177, 0.44443798915659444, 0.5, 0.0099665468814902),
}


def data():
    prm = paper_parameters()
    t = np.arange(N) * DT
    v = 6.0 * np.exp(-0.25 * t / (N * DT / 10)) * np.sin(2 * np.pi * t)
    x = _core.filter_first_order(DT, TAU, X0, hysteresis(prm, v))
    return prm, v, x + 0.01 * np.random.default_rng(3).standard_normal(N)


@pytest.mark.parametrize("x0", [None, X0])
def test_results_equal_the_previous_search(x0):
    prm, v, x = data()
    _model, r = identify(v, x, prm.r, prm.c, dt=DT, x0=x0)
    tau, error, x0_found, rms = PREVIOUS[x0]
    assert r.tau == pytest.approx(tau, rel=1e-6)
    assert r.model_error_percent == pytest.approx(error, rel=1e-6)
    assert r.x0 == pytest.approx(x0_found, rel=1e-6)
    assert r.rms_error == pytest.approx(rms, rel=1e-6)


def test_slope_is_the_derivative_of_the_squared_residual():
    prm, v, x = data()
    C = _core.regressors(prm.core(), v)
    fit = DynamicFit(C, x, DT, 1e-6, None)

    def squared_residual(s):
        from aspifmu.tau_search import gram_nnls
        M = fit.fill(s)
        y, _ = gram_nnls(M.T @ M, fit.free)
        r = M @ np.append(y, -1.0)
        return float(r @ r)
    for s in (math.log(0.05), math.log(0.3)):   # away from the minimum: a clear slope
        eps = 1e-5
        numeric = (squared_residual(s + eps) - squared_residual(s - eps)) / (2 * eps)
        assert fit.slope(s) == pytest.approx(numeric, rel=1e-5)


def test_identify_runs_blas_on_one_thread(monkeypatch):
    """OpenBLAS threading makes the tall QR and Gram products slower on small machines;
    identify limits BLAS to one thread while it runs."""
    from aspifmu import tau_search
    seen = []
    real = tau_search.gram_nnls

    def spy(M, free=None):
        from threadpoolctl import threadpool_info
        seen.append({i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"})
        return real(M, free)
    monkeypatch.setattr(tau_search, "gram_nnls", spy)
    prm, v, x = data()
    identify(v[:5000], x[:5000], prm.r, prm.c, dt=DT)
    assert seen and all(threads <= {1} for threads in seen)


def formed_columns(h, tau, U, x):
    """Z = [G[U] | e^{-t/tau} | x] formed column by column (the two-step computation)."""
    n = U.shape[0]
    return np.column_stack([_core.filter_columns(h, tau, 0.0, U), _core.decay_series(h, tau, n), x])


@pytest.mark.parametrize("n, h, tau", [(5000, 1e-4, 0.1), (2 * 2048 + 17, 1e-3, 0.05),
                                       (3000, 1e-3, 2e-3)])   # the last: e^{-t/tau} underflows
@pytest.mark.parametrize("order", ["F", "C"])
def test_filter_gram_equals_the_gram_of_the_formed_columns(n, h, tau, order):
    prm, v, x = data()
    U = np.asarray(_core.regressors(prm.core(), v[:n]), order=order)
    Z = formed_columns(h, tau, U, x[:n])
    W = _core.filter_gram(h, tau, U, x[:n])
    assert W.shape == (U.shape[1] + 2,) * 2
    np.testing.assert_array_equal(W, W.T)
    np.testing.assert_allclose(W, Z.T @ Z, rtol=1e-12, atol=1e-13 * np.abs(W).max())


def test_filter_gram_checks_its_input():
    U = np.ones((10, 3))
    with pytest.raises(ValueError, match="x: 9 samples"):
        _core.filter_gram(1e-3, 0.1, U, np.ones(9))
    with pytest.raises(ValueError, match="U: 70 columns"):
        _core.filter_gram(1e-3, 0.1, np.ones((10, 70)), np.ones(10))


@pytest.mark.parametrize("c", [0.0, 0.5])
def test_filter_residual_slope_equals_the_two_filter_computation(c):
    """r = G[U w] + c e^{-t/tau} - x and dr/ds by the previous two filter passes: dG/da is
    the filter of (G[u] - u) / (1 - a), da/ds = a h/tau, d(a^i)/ds = i a^i h/tau."""
    prm, v, x = data()
    U = _core.regressors(prm.core(), v)
    w = np.linspace(0.2, 1.4, U.shape[1])
    h, tau = DT, 0.09
    a, gain = _core.step_coefficients(h, tau)
    u = U @ w
    filtered = _core.filter_first_order(h, tau, 0.0, u)
    decay = _core.decay_series(h, tau, u.size)
    r = filtered + c * decay - x
    dr = _core.filter_first_order(h, tau, 0.0, (filtered - u) / gain) * (a * h / tau)
    dr += c * (h / tau) * np.arange(u.size) * decay
    rr, rdr = _core.filter_residual_slope(h, tau, U, w, c, x)
    assert rr == pytest.approx(r @ r, rel=1e-12)
    assert rdr == pytest.approx(r @ dr, rel=1e-10)


def qr_reference(v, x, prm, x0):
    """tau and eq. 87's error by brute force, independent of the search and its kernels:
    the NNLS residual by QR of the formed work matrix on a grid of 10 points per decade,
    then bounded Brent to 1e-10 in log tau in the best cell."""
    from aspifmu.fitting import _nnls_work
    from scipy.optimize import minimize_scalar
    C = np.asfortranarray(_core.regressors(prm.core(), v))
    fit = DynamicFit(C, x, DT, 1e-6, x0)

    def squared(s):
        return _nnls_work(fit.fill(s), fit.free)[1] ** 2
    grid = np.linspace(math.log(1e-4), math.log(10.0), 51)
    i = int(np.argmin([squared(g) for g in grid]))
    best = minimize_scalar(squared, bounds=(grid[i - 1], grid[i + 1]), method="bounded",
                           options={"xatol": 1e-10})
    s = float(best.x)
    y, _ = _nnls_work(fit.fill(s), fit.free)
    lam = y[:C.shape[1]].copy()
    lam[0] += 1e-6
    model = prm.__class__(p0=lam[0], p=lam[1:9], r=prm.r, q=lam[9:12], c=prm.c, g1=lam[12],
                          g2=lam[13], R1=prm.R1)
    x_model = _core.filter_first_order(DT, math.exp(s), y[14] if x0 is None else x0,
                                       hysteresis(model, v))
    return math.exp(s), float(np.max(np.abs(100.0 * (x - x_model) / np.max(np.abs(x)))))


@pytest.mark.slow
@pytest.mark.parametrize("x0", [None, X0])
def test_search_equals_a_qr_brute_force_reference(x0):
    prm, v, x = data()
    n = 20_000                      # two levels: every 2nd sample, then all
    tau, error = qr_reference(v[:n], x[:n], prm, x0)
    _model, r = identify(v[:n], x[:n], prm.r, prm.c, dt=DT, x0=x0)
    assert r.tau == pytest.approx(tau, rel=1e-6)
    assert r.model_error_percent == pytest.approx(error, rel=1e-6)


@pytest.mark.parametrize("n", [N, 400_000])   # two levels, and three
def test_each_level_costs_a_few_slope_evaluations(monkeypatch, n):
    """From the coarse minimum on, each level takes about three evaluations of the slope
    (Newton, then secant steps), and the fit reuses the last one's weights; the interval
    of tau (aspifmu.tau_profile) a few more residuals on the full data."""
    from aspifmu import tau_search
    calls = {}
    real_gram = DynamicFit.gram

    def counting(self, s):
        calls[self.x.size] = calls.get(self.x.size, 0) + 1
        return real_gram(self, s)
    monkeypatch.setattr(DynamicFit, "gram", counting)
    prm = paper_parameters()
    t = np.arange(n) * DT
    v = 6.0 * np.exp(-0.25 * t / (n * DT / 10)) * np.sin(2 * np.pi * t)
    x = _core.filter_first_order(DT, TAU, X0, hysteresis(prm, v))
    x = x + 0.01 * np.random.default_rng(5).standard_normal(n)
    _model, r = identify(v, x, prm.r, prm.c, dt=DT)
    assert r.tau == pytest.approx(TAU, rel=1e-3)
    steps = tau_search.level_steps(n)
    profile = len(r.tau_profile) - 1       # the minimum's own comes from the residual
    assert r.tau_prewhitening == 0.0 and 2 <= profile <= 6
    calls[n] -= profile
    assert len(calls) == len(steps)
    coarse = min(calls)
    assert calls[coarse] <= 16 + 6            # the grid, then a few slopes in the best cell
    assert all(count <= 4 for size, count in calls.items() if size != coarse)


def test_secant_root_converges_and_declines():
    from aspifmu.tau_search import _secant_root
    root = 0.3

    def slope(s):                               # f' of a convex f with f'''/f'' = 0.8
        return (s - root) + 0.4 * (s - root) ** 2
    s, curvature = _secant_root(slope, 0.35, 1.5, -1.0, 1.0, 1e-10)
    assert s == pytest.approx(root, abs=1e-10)
    assert curvature == pytest.approx(1.0, rel=1e-6)
    s, _ = _secant_root(slope, 0.2, None, -1.0, 1.0, 1e-10)   # a probe for the first step
    assert s == pytest.approx(root, abs=1e-10)
    assert _secant_root(slope, 0.35, 1.5, 0.25, 0.36, 1e-10) is not None   # bounds around it
    assert _secant_root(slope, 0.35, 1.5, 0.32, 1.0, 1e-10) is None       # the root is out
    assert _secant_root(lambda s: -slope(s), 0.35, 1.5, -1.0, 1.0, 1e-10) is None  # a maximum
    assert _secant_root(lambda s: float("nan"), 0.35, 1.5, -1.0, 1.0, 1e-10) is None
