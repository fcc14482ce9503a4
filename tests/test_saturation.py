"""The saturation bound R1 fitted when the data saturate (aspifmu.saturation), kept at
100 um otherwise."""
import numpy as np
import pytest
from aspifmu import _core, hysteresis, identify, paper_parameters
from aspifmu.csvio import Measurements
from aspifmu.from_data import fit_actuator

DT = 1e-3
R1 = 1.2   # um: the paper model's shift part reaches |S| = 2.48 um on this excitation


@pytest.fixture(scope="module")
def excitation():
    t = np.arange(0.0, 10.0, DT)
    return t, 6.0 * np.exp(-0.25 * t) * np.sin(2 * np.pi * t)


def test_a_saturating_actuator_gets_its_R1(excitation):
    t, v = excitation
    prm = paper_parameters().replace(R1=R1)
    x = hysteresis(prm, v)
    params, rep = fit_actuator(Measurements(time=t, v=v, x=x, units={}), r=prm.r, c=prm.c,
                               quasi_static=True)
    assert params.fit["R1_fitted"] and params.aspi.R1 == pytest.approx(R1, rel=0.01)
    assert any("the data saturate" in w for w in params.fit["warnings"])
    assert rep.model_error_percent < 0.5 and params.fit["validation_error_percent"] < 0.5
    # the fit that keeps R1 = 100 on the same (fitted) samples explains them worse
    _kept, without = identify(v[:rep.n_samples], x[:rep.n_samples], prm.r, prm.c)
    assert without.model_error_percent > 5 * rep.model_error_percent


def test_data_that_do_not_saturate_keep_R1_100(excitation):
    t, v = excitation
    prm = paper_parameters()
    params, _ = fit_actuator(Measurements(time=t, v=v, x=hysteresis(prm, v), units={}),
                             r=prm.r, c=prm.c, quasi_static=True)
    assert not params.fit["R1_fitted"] and params.aspi.R1 == 100.0


@pytest.mark.slow
def test_R1_with_dynamics(excitation):
    t, v = excitation
    prm = paper_parameters().replace(R1=R1)
    x = _core.filter_first_order(DT, 0.05, 0.0, hysteresis(prm, v))
    params, rep = fit_actuator(Measurements(time=t, v=v, x=x, units={}), r=prm.r, c=prm.c)
    assert params.fit["R1_fitted"] and params.aspi.R1 == pytest.approx(R1, rel=0.1)
    assert params.tau == pytest.approx(0.05, rel=0.1)
    assert params.fit["validation_error_percent"] < 1.0


def test_R1_and_the_monotone_bound_together():
    """Driven to 8 A the fit without saturation folds back at 5.1 A inside the data; with
    g1 held at the bound R1 is still found, and the controller's range covers the data."""
    t = np.arange(0.0, 10.0, DT)
    v = 8.0 * np.exp(-0.2 * t) * np.sin(2 * np.pi * t)
    prm = paper_parameters().replace(R1=R1)
    params, rep = fit_actuator(Measurements(time=t, v=v, x=hysteresis(prm, v), units={}),
                               r=prm.r, c=prm.c, quasi_static=True)
    assert rep.monotone_bound and params.fit["R1_fitted"]
    assert params.aspi.R1 == pytest.approx(R1, rel=0.01)
    assert params.current_limits() == pytest.approx((v.min(), v.max()), rel=1e-9)
    assert rep.model_error_percent < 0.5
