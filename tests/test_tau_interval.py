"""tau with its interval (aspifmu.tau_profile) on actuators the fitted structure cannot
reproduce, excited by aspifmu excite's signal (aspifmu.excitation), and the parameter
file's tau_interval and default step."""
import math

import numpy as np
import pytest
from aspifmu import _core, identify, paper_parameters
from aspifmu.excitation import excitation
from aspifmu.experiments.plants import PreisachActuator, measure, random_threshold_aspi
from aspifmu.operators import hysteresis
from aspifmu.structure import structure_for_range
from aspifmu.tau_profile import F_LEVEL, IDENTIFIABLE_RATIO

DT, TAU = 2.5e-4, 5e-3


@pytest.fixture(scope="module")
def signal():
    return excitation((-6.0, 6.0), 0.02, DT)     # the guess 4 times the truth


def fit(v, x):
    s = structure_for_range(float(np.min(v)), float(np.max(v)))
    return identify(v, x, np.array(s.r), np.array(s.c), dt=DT)


@pytest.mark.parametrize("seed", [1, 4, 7])
def test_random_threshold_aspi_tau_within_5_percent_and_in_its_interval(signal, seed):
    x = measure(random_threshold_aspi(seed), signal.v, DT, TAU, seed=seed)
    _est, rep = fit(signal.v, x)
    assert rep.tau == pytest.approx(TAU, rel=0.05)
    lo, hi = rep.tau_interval
    assert lo <= TAU <= hi and lo <= rep.tau <= hi
    assert rep.tau_identifiable and hi / lo <= IDENTIFIABLE_RATIO
    assert rep.tau_prewhitening > 0.5          # model error: the prewhitened search ran


@pytest.mark.slow
def test_preisach_actuator_tau_within_10_percent_and_in_its_interval(signal):
    x = measure(PreisachActuator(), signal.v, DT, TAU, seed=2)
    _est, rep = fit(signal.v, x)
    assert rep.tau == pytest.approx(TAU, rel=0.10)
    lo, hi = rep.tau_interval
    assert lo <= TAU <= hi


def test_interval_of_exact_structure_is_the_f_test_margin():
    """White noise on the fitted structure: no prewhitening, and the squared residual at
    the interval's ends is the margin f_min exp(F_LEVEL / n_eff) above the minimum."""
    prm = paper_parameters()
    t = np.arange(0.0, 10.0, 1e-3)
    v = 6.0 * np.exp(-0.25 * t) * np.sin(2 * np.pi * t)
    x = _core.filter_first_order(1e-3, 0.1, 0.0, hysteresis(prm, v))
    x = x + 0.01 * np.random.default_rng(1).standard_normal(x.size)
    _est, rep = identify(v, x, prm.r, prm.c, dt=1e-3)
    assert rep.tau_prewhitening == 0.0
    lo, hi = rep.tau_interval
    assert lo < 0.1 < hi and rep.tau_identifiable
    f = dict(rep.tau_profile)
    f_min = min(f.values())
    assert f_min == pytest.approx(f[rep.tau], rel=1e-9)
    margin = f_min * math.expm1(F_LEVEL / rep.tau_n_eff)
    for end in (lo, hi):
        assert f[end] - f_min == pytest.approx(margin, rel=0.1)
    assert 0.5 * x.size <= rep.tau_n_eff <= x.size


def test_tau_at_a_bound_is_not_identifiable(signal):
    x = measure(random_threshold_aspi(1), signal.v, DT, TAU, seed=1)
    s = structure_for_range(-6.0, 6.0)
    _est, rep = identify(signal.v, x, np.array(s.r), np.array(s.c), dt=DT,
                         tau_bounds=(1e-2, 1.0))
    assert rep.tau_at_bound and rep.tau_identifiable is False
    assert rep.tau_interval[0] == pytest.approx(1e-2)


def _params(**kw):
    from aspifmu.paramfile import ActuatorParameters
    base = {"aspi": paper_parameters(), "tau": 5e-3, "sample_time": 2.5e-4,
            "current_range": (-6.0, 6.0), "tau_interval": (4.9e-3, 5.1e-3),
            "fit": {"tau_identifiable": True}}
    base.update(kw)
    return ActuatorParameters(**base)


def test_parameter_file_carries_tau_interval():
    from aspifmu.paramfile import ActuatorParameters
    p = _params()
    q = ActuatorParameters.from_json(p.to_json())
    assert q == p and q.tau_interval == (4.9e-3, 5.1e-3)
    assert list(p.to_dict())[:6] == ["format", "version", "aspi", "tau", "tau_interval",
                                     "sample_time"]
    with pytest.raises(ValueError, match="tau_interval"):
        _params(tau_interval=(5.5e-3, 6e-3))            # must hold tau
    with pytest.raises(ValueError, match="fit.tau_identifiable"):
        _params(fit={"tau_identifiable": "yes"})


def test_default_step_below_the_sample_time_only_with_a_reason():
    p = _params()                                     # tau / 20 = 2.5e-4: 2e-4 < dt
    assert p.default_step() == 2e-4 and "tau/20" in p.step_note()
    stuck = _params(tau=1e-4, tau_interval=(1e-4, 1.2e-4), fit={"tau_identifiable": False})
    assert stuck.default_step() == 2e-4                 # the data's sample time, not 5e-6
    assert "rounds" in stuck.step_note()
    coarse = _params(sample_time=1e-4)
    assert coarse.default_step() == 2e-4 and coarse.step_note() is None


def test_several_records_and_a_given_x0_get_an_interval_too(signal):
    """The prewhitened search and the profile run record by record (aspifmu.records),
    and with x0 given as with x0 identified."""
    plant = random_threshold_aspi(2)
    half = signal.v.size // 2
    parts = [signal.v[:half], signal.v[half:]]
    xs = [measure(plant, v, DT, TAU, seed=k) for k, v in enumerate(parts)]
    s = structure_for_range(-6.0, 6.0)
    _est, rep = identify(parts, xs, np.array(s.r), np.array(s.c), dt=DT)
    lo, hi = rep.tau_interval
    assert rep.tau_prewhitening > 0.5 and lo <= TAU <= hi and rep.tau_identifiable
    assert rep.tau == pytest.approx(TAU, rel=0.05)
    x = measure(plant, signal.v, DT, TAU, seed=3)
    _est, given = identify(signal.v, x, np.array(s.r), np.array(s.c), dt=DT, x0=0.0)
    lo, hi = given.tau_interval
    assert lo <= TAU <= hi and given.tau == pytest.approx(TAU, rel=0.05)


def test_tau_interval_sets_the_controllers_tau_min():
    """The controller's tauMin is the interval's lower end (docs/timescale.md section 4):
    in the start values of a parameter file and in the defaults of the FMUs built from it."""
    from aspifmu.fmubuild.actuator import fmu_defaults
    from aspifmu.fmubuild.defaults import defaults_header
    p = _params()
    assert p.tau_min() == 4.9e-3 and p.controller_start_values()["tauMin"] == 4.9e-3
    assert "#define ASPI_DEFAULT_TAU_MIN 0.0049" in defaults_header(fmu_defaults(p))
    q = _params(tau_interval=None)
    assert q.tau_min() is None and "tauMin" not in q.controller_start_values()
    assert "#define ASPI_DEFAULT_TAU_MIN 0.0\n" in defaults_header(fmu_defaults(q))
    # a tau that is not identifiable sets no tauMin: its interval bounds nothing
    unsure = _params(fit={"tau_identifiable": False})
    assert unsure.tau_min() is None and "tauMin" not in unsure.controller_start_values()
    assert "#define ASPI_DEFAULT_TAU_MIN 0.0\n" in defaults_header(fmu_defaults(unsure))
