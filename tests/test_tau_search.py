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
        y, _ = gram_nnls(M, fit.free)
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
