"""A fit held monotone over the data's currents (aspifmu.monotone): the controller's
current range then covers the data's."""
import numpy as np
import pytest
from aspifmu import hysteresis, identify, paper_parameters
from aspifmu.csvio import Measurements
from aspifmu.from_data import fit_actuator
from aspifmu.paramfile import LIMIT_MARGIN, monotone_limit


@pytest.fixture(scope="module")
def beyond_the_fold():
    """The paper model driven to 8 A, beyond its fold at 6.41 A (docs/model.md §2)."""
    prm = paper_parameters()
    t = np.arange(0.0, 10.0, 1e-3)
    v = 8.0 * np.exp(-0.2 * t) * np.sin(2 * np.pi * t)
    return prm, v, hysteresis(prm, v)


def _residual(prm, v, x):
    return float(np.linalg.norm(x - hysteresis(prm, v)))


def test_the_bound_holds_and_costs_no_more_than_any_feasible_model(beyond_the_fold):
    prm, v, x = beyond_the_fold
    free, rep = identify(v, x, prm.r, prm.c)
    assert monotone_limit(free) == pytest.approx(monotone_limit(prm), rel=1e-6) and not rep.monotone_bound
    bound = 8.0 / LIMIT_MARGIN
    held, rep = identify(v, x, prm.r, prm.c, monotone_to=bound)
    assert rep.monotone_bound
    assert monotone_limit(held) == pytest.approx(bound, rel=1e-9)      # on the bound
    # a feasible model: the free fit with g1 cut to the bound
    slope0 = free.p0 + float(np.sum(free.q[free.c >= 1] * free.c[free.c >= 1]))
    clipped = free.replace(g1=slope0 / (2 * bound))
    assert _residual(free, v, x) <= _residual(held, v, x) <= _residual(clipped, v, x)
    # a bound already met changes nothing
    same, rep = identify(v, x, prm.r, prm.c, monotone_to=6.0)
    assert not rep.monotone_bound and same.g1 == free.g1
    with pytest.raises(ValueError, match="monotone_to"):
        identify(v, x, prm.r, prm.c, monotone_to=-1.0)


def test_the_controllers_current_range_covers_the_data(beyond_the_fold):
    prm, v, x = beyond_the_fold
    data = Measurements(time=np.arange(v.size) * 1e-3, v=v, x=x, units={})
    params, rep = fit_actuator(data, r=prm.r, c=prm.c, quasi_static=True)
    assert rep.monotone_bound
    assert params.current_limits() == pytest.approx((v.min(), v.max()), rel=1e-12)
    assert any("g1 was held" in w for w in params.fit["warnings"])
