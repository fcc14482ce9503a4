"""AspiController across time scales (issue 9, item 1; docs/timescale.md): the tauModel rule,
the effective gains as outputs, user overrides, the sampled-loop bound and step limit, and
the closed loop from tau = 0.1 s down to 1 ms with both timings."""
import math

import numpy as np
import pytest
from controller_loop import CTRL, run_loop, sign_change_fraction, sine
from host import Host

TAU_REF = 0.1
# what a user may set, and the rule's exponent of S = TAU_REF / tauModel for each
SCALED = {"k1": 1, "GammaA": 2, "etaD": 2, "etaZeta": -2, "DMax": 1, "D0": 1, "a0": 1,
          "zeta0": -1, "zetaMin": -1, "zetaMax": -1}
DEFAULTS = {"k1": 45.0, "GammaA": 1.0, "etaD": 40.0, "etaZeta": 1.0, "DMax": 20.0, "D0": 0.0,
            "a0": 0.0, "zeta0": 0.1, "zetaMin": 0.01, "zetaMax": 0.3}


def controller(fmus, **start):
    return Host(fmus[CTRL]).init(**start)


def loop_gain(p, rho_inf=0.07, rho0=1.0, lam=1.0, c=0.1, width=1.0):
    """K of docs/timescale.md section 3, written out here independently of the C code."""
    robust = p["DMax"] * c / width
    return p["k1"] + max(robust / rho_inf, (lam * (rho0 - rho_inf) + robust) / rho0)


# stepLimit / tauModel at the default gains (docs/timescale.md section 5)
LIMIT_RATIO = math.log1p(1 / (0.1 * loop_gain(DEFAULTS)))


def effective(values, tau_model):
    S = TAU_REF / tau_model
    return {n: values[n] * S ** SCALED[n] for n in SCALED}


def test_default_time_scale_is_the_papers(fmus):
    """tauModel = 0.1 s: every effective value is the parameter itself (bit for bit), the
    step limits are those of docs/timescale.md section 5."""
    s = controller(fmus, x=1.8)
    try:
        assert s.get("tauModel") == 0.1
        for name, value in DEFAULTS.items():
            assert s.get(name + "Eff") == value, name
        G0 = 0.1 * loop_gain(DEFAULTS)
        assert G0 == pytest.approx(7.357142857, rel=1e-9)
        # tauMin = tauModel: zetaHat's bound admits zeta0 up to this step, and the loop of
        # either timing is stable up to it (tests/test_step_limits.py)
        assert s.get("stepLimit") == pytest.approx(0.1 * math.log1p(1 / G0), rel=1e-12)
        assert s.get("stepLimitDelayed") == s.get("stepLimit")
        assert 0.0127 < s.get("stepLimit") < 0.0128
    finally:
        s.free()


OVERRIDES = {"k1": 90.0, "GammaA": 3.0, "etaD": 50.0, "etaZeta": 2.0, "DMax": 10.0, "D0": 1.0,
             "a0": -2.0, "zeta0": 0.12, "zetaMin": 0.02, "zetaMax": 0.25}


@pytest.mark.parametrize("tau_model", [0.01, 1e-3, 0.3])
@pytest.mark.parametrize("own", [False, True], ids=["defaults", "user values"])
def test_effective_parameters_follow_the_rule(fmus, tau_model, own):
    """The outputs *Eff are the set values scaled by the rule of docs/timescale.md; a user's
    own values are scaled the same way, not replaced by the defaults."""
    values = OVERRIDES if own else DEFAULTS
    s = controller(fmus, x=0.5, tauModel=tau_model, **(values if own else {}))
    try:
        want = effective(values, tau_model)
        for name, value in want.items():
            assert s.get(name + "Eff") == pytest.approx(value, rel=1e-14, abs=0), name
        S = TAU_REF / tau_model
        G0 = want["zeta0"] * loop_gain(want)
        assert s.get("stepLimit") == pytest.approx(tau_model * math.log1p(1 / G0), rel=1e-12)
        if not own:  # the rule keeps the loop gain: the limits scale with tauModel
            assert s.get("stepLimit") == pytest.approx(LIMIT_RATIO * tau_model, rel=1e-12)
        assert s.get("zetaHat") == pytest.approx(values["zeta0"] / S, rel=1e-14)
    finally:
        s.free()


def test_the_law_runs_on_the_effective_values(fmus):
    """A run with tauModel = 0.01 and the user's k1 = 90 etc. is the run with tauModel = 0.1
    and every value entered already scaled (k1 = 900 ...) when the sampled-loop bound is
    inactive in both: the law uses the effective values, the user's gains are honoured."""
    xd, dxd = sine(5.0, 1.0)
    plant = {"tau": 0.01, "x0": 1.8}
    # without the measurement filter, whose prediction uses tauModel itself
    a = run_loop(fmus, 1e-4, 0.3, xd, dxd, ctrl=dict(OVERRIDES, tauModel=0.01, filterTau=0.0), act=plant)
    pre = effective(OVERRIDES, 0.01)
    b = run_loop(fmus, 1e-4, 0.3, xd, dxd, ctrl=dict(pre, tauModel=0.1, filterTau=0.0), act=plant)
    cap = 1 / (math.expm1(1e-4 / 0.01) * loop_gain(pre))  # the smaller bound, of run a
    assert np.max(a["zetaHat"]) < 0.9 * cap
    for name in ("v", "e", "ud", "zetaHat"):
        np.testing.assert_allclose(a[name], b[name], rtol=1e-9, atol=1e-12, err_msg=name)
    # and it is not the default controller
    c = run_loop(fmus, 1e-4, 0.3, xd, dxd, ctrl={"tauModel": 0.01}, act=plant)
    assert np.max(np.abs(c["ud"] - a["ud"])) > 0.1


def test_step_above_the_limit_is_warned_once_at_the_first_step(fmus):
    xd, dxd = sine(5.0, 1.0)
    r = run_loop(fmus, 1e-3, 0.05, xd, dxd, ctrl={"tauModel": 1e-3}, act={"tau": 1e-3, "x0": 1.8})
    assert r["statuses"] == []  # fmi2OK throughout
    limit = [w for w in r["warnings"] if "step limit" in w]
    assert len(limit) == 1 and "tauModel = 0.001" in limit[0] and "h = 0.001" in limit[0]
    assert r["warning_categories"] == {"logStatusWarning"}
    ok = run_loop(fmus, 1e-4, 0.01, xd, dxd, ctrl={"tauModel": 1e-3}, act={"tau": 1e-3, "x0": 1.8})
    assert not [w for w in ok["warnings"] if "step limit" in w]


@pytest.mark.parametrize("h_over_limit", [0.5, 0.99])
def test_no_period_two_cycle_inside_the_documented_step_range(fmus, h_over_limit):
    """Up to stepLimit the delay-free loop does not alternate: after the transient the
    command's increment changes sign on few samples (a period-2 cycle: on all of them)."""
    tau = 0.01
    h = h_over_limit * LIMIT_RATIO * tau
    T = round(6.0 / h) * h
    r = run_loop(fmus, h, T, *sine(5.0, 1.0), ctrl={"tauModel": tau}, act={"tau": tau, "x0": 1.8})
    assert not [w for w in r["warnings"] if "step limit" in w]
    assert sign_change_fraction(r["v"], r["t"]) <= 0.05
    assert r["funnelResets"] == 0


# (tau, h, one sample of delay): the Must-show cases of issue 9
CASES = [(0.1, 1e-3, False), (0.01, 1e-3, False), (1e-3, 1e-4, False), (1e-3, 5e-5, False),
         (0.1, 1e-3, True), (1e-3, 2e-5, True)]


@pytest.mark.parametrize("tau,h,jacobi", CASES,
                         ids=[f"tau={t:g} h={h:g} {'jacobi' if j else 'gauss-seidel'}" for t, h, j in CASES])
@pytest.mark.slow
def test_closed_loop_holds_the_funnel_across_time_scales(fmus, tau, h, jacobi):
    """xd = 5 sin t, the controller's model = the actuator, tauModel = tau, ideal sensor,
    x(0) = 1.8 um, 20 s: inside the funnel throughout without a re-initialisation, max |e|
    over the last 5 s <= 0.1 um, and after the first second the command's increment changes
    sign on at most 5 % of the samples (no sample-rate oscillation)."""
    r = run_loop(fmus, h, 20.0, *sine(5.0, 1.0), ctrl={"tauModel": tau}, act={"tau": tau, "x0": 1.8},
                 jacobi=jacobi)
    t, e = r["t"], r["x"] - r["xd"]
    np.testing.assert_array_equal(r["e"], e)
    assert np.all((r["funnelLow"] < e) & (e < r["funnelUp"])) and np.all(r["inFunnel"])
    assert r["funnelResets"] == 0 and r["warnings"] == [] and r["statuses"] == []
    late = float(np.max(np.abs(e[t >= 15.0])))
    changes = sign_change_fraction(r["v"], t)
    print(f"\ntau {tau:g} h {h:g} {'jacobi' if jacobi else 'gauss-seidel'}: max|e| 15-20 s = {late:.3g} um, "
          f"sign changes {100 * changes:.2f} %, zetaHat/tau in [{r['zetaHat'].min() / tau:.3f}, "
          f"{r['zetaHat'].max() / tau:.3f}], max|v| {np.max(np.abs(r['v'])):.2f} A")
    assert late <= 0.1
    assert changes <= 0.05
