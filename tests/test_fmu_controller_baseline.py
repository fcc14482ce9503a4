"""AspiController mode 2, the baseline of docs/model.md §8.6: the exact inverse, the
zero-order-hold feedforward of dx_d and a discrete PI whose gains place both poles of the
sampled loop at e^{-h piSpeed / tauModel}. Closed loops with the AspiActuator FMU
(tests/controller_loop.py): the law read back from the outputs, the linear error recursion
on a twin plant, the paper's experiment and the 1 ms actuator, anti-windup, the monitored
funnel, refused parameters and the FMU state."""

import math

import numpy as np
import pytest
from controller_loop import CTRL, V_LIMIT, Loop, run_loop, sine
from host import Host, fmi2Error

TAU = 0.1
SPEED = 2.5  # the default piSpeed


def gains(tau, speed, h):
    """The rule of docs/model.md §8.6, written from its formulas (h = 0: its limits)."""
    if h == 0:
        return 2 * speed - 1, speed ** 2 / tau, tau
    phi, p = math.exp(-h / tau), math.exp(-h * speed / tau)
    return 2 * (1 - p) / (1 - phi) - 1, (1 - p) ** 2 / ((1 - phi) * h), h / (1 - phi)


def sample_gains(n, h, tau=TAU, speed=SPEED):
    """Arrays kp, ki, tauFf of samples 0..n-1 at a constant step h: the first sample uses the
    h -> 0 limits, every later one the gains of the step before it."""
    first, rest = gains(tau, speed, 0.0), gains(tau, speed, h)
    return [np.array([first[j]] + [rest[j]] * (n - 1)) for j in range(3)]


def stepped_gains(fmus, h, **start):
    ctrl = Host(fmus[CTRL], name=CTRL)
    try:
        ctrl.init(mode=2, **start)
        at_init = ctrl.get("piKp"), ctrl.get("piKi")
        ctrl.fmu.doStep(0.0, h)
        return at_init, (ctrl.get("piKp"), ctrl.get("piKi"))
    finally:
        ctrl.free()


@pytest.mark.parametrize("tau,h,speed", [(0.1, 1e-3, 2.5), (1e-3, 1e-4, 2.5), (0.1, 7e-3, 4.0),
                                         (0.1, 0.5, 1.0), (2.0, 1e-5, 10.0)])
def test_gains_place_a_double_real_pole(fmus, tau, h, speed):
    """The loop e+ = phi e - (1 - phi)(kp e + I), I+ = I + ki h e with the FMU's gains has
    trace 2p and determinant p^2, p = e^{-h speed / tau}; at initialisation (no step yet)
    the gains are the continuous-time limits 2 speed - 1 and speed^2 / tau."""
    (kp0, ki0), (kp, ki) = stepped_gains(fmus, h, tauModel=tau, piSpeed=speed)
    assert kp0 == pytest.approx(2 * speed - 1, rel=1e-14) and ki0 == pytest.approx(speed ** 2 / tau, rel=1e-14)
    phi, p = math.exp(-h / tau), math.exp(-h * speed / tau)
    A = np.array([[phi - (1 - phi) * kp, -(1 - phi)], [ki * h, 1.0]])
    assert np.trace(A) == pytest.approx(2 * p, rel=1e-12, abs=1e-14)
    assert np.linalg.det(A) == pytest.approx(p * p, rel=1e-9, abs=1e-14)
    assert kp >= 1.0  # a closed loop not slower than the actuator


def test_default_gains_at_the_paper_time_scale(fmus):
    """The values docs/model.md §8.6 quotes: kp ~ 4, ki ~ 61 /s at tau = 0.1 s, h = 1 ms."""
    _, (kp, ki) = stepped_gains(fmus, 1e-3)
    assert round(kp) == 4 and round(ki) == 61


def test_twin_plant_error_follows_the_linear_recursion(fmus):
    """With the estimated model equal to the actuator's and x_d = 0, x+ = phi x + (1 - phi) u_d
    exactly, so the error is the linear loop of the rule started at (e, I) = (1.8, 0)."""
    h, n = 1e-3, 400
    r = run_loop(fmus, h, n * h, lambda t: 0 * t, lambda t: 0 * t, ctrl={"mode": 2},
                 act={"tau": TAU, "x0": 1.8})
    kp, ki, _ = sample_gains(n, h)
    phi = math.exp(-h / TAU)
    e, integral, expect = 1.8, 0.0, []
    for k in range(n):
        expect.append(e)
        e, integral = phi * e - (1 - phi) * (kp[k] * e + integral), integral + ki[k] * h * e
    np.testing.assert_allclose(r["e"], expect, rtol=0, atol=1e-9)
    assert abs(r["e"][-1]) < 1e-3 * 1.8  # the double pole at e^{-h 25/s}: decayed by 0.4 s


def test_law_read_back_from_the_outputs(fmus):
    """u_d = xd + tauFf dxd - kp e - I with I+ = I + ki h e: the integral recovered from the
    outputs moves by exactly ki h e per step (the paper's reference, identified model off by
    +20 % so that the integral has work to do)."""
    h = 1e-3
    xd, dxd = sine(5.0, 1.0)
    start = {"mode": 2, "p0": 0.0284 * 1.2}
    r = run_loop(fmus, h, 3.0, xd, dxd, ctrl=start, act={"tau": TAU, "x0": 1.8})
    kp, ki, tau_ff = sample_gains(len(r["t"]), h)
    integral = r["xd"] + tau_ff * dxd(r["t"]) - kp * r["e"] - r["ud"]
    np.testing.assert_allclose(integral[0], 0.0, atol=1e-12)
    np.testing.assert_allclose(np.diff(integral), ki[:-1] * h * r["e"][:-1], rtol=0, atol=1e-11)
    assert np.ptp(integral) > 0.1  # the integral did work
    # mode 2 does not adapt
    assert np.all(r["zetaHat"] == 0.1) and np.all(r["aHat"] == 0) and np.all(r["DHat"] == 0)


def test_paper_experiment_late_error(fmus):
    """The paper's experiment (x(0) = 1.8 um, xd = 5 sin t, 45 s at 1 kHz): over 40-45 s
    |e| <= 0.01 um, the funnel never left, no warning, the current within +-6 A."""
    r = run_loop(fmus, 1e-3, 45.0, *sine(5.0, 1.0), ctrl={"mode": 2}, act={"tau": TAU, "x0": 1.8})
    late = np.max(np.abs(r["e"][r["t"] >= 40.0]))
    print(f"\nmode 2, paper's experiment: max|e| over 40-45 s = {late:.3g} um")
    assert late <= 0.01
    assert r["funnelResets"] == 0 and r["warnings"] == [] and np.all(r["inFunnel"])
    assert np.max(np.abs(r["v"])) <= V_LIMIT


def test_fast_actuator_late_error(fmus):
    """tau = 1 ms, tauModel = 1 ms, h = 1e-4 s (h/tau = 0.1), 5 s: the rule depends on h/tau
    only; late |e| (last second) <= 0.01 um."""
    r = run_loop(fmus, 1e-4, 5.0, *sine(5.0, 1.0), ctrl={"mode": 2, "tauModel": 1e-3},
                 act={"tau": 1e-3, "x0": 1.8})
    late = np.max(np.abs(r["e"][r["t"] >= 4.0]))
    print(f"\nmode 2, tau = 1 ms: max|e| over 4-5 s = {late:.3g} um")
    assert late <= 0.01
    assert r["funnelResets"] == 0 and r["warnings"] == []


def test_anti_windup_holds_the_integral_while_cut(fmus):
    """A reference out of reach for 1 s (50 um; Pi[vMax] < 50), then back to 0: while the
    command is cut at vMax the integral does not wind up (without the hold it would reach
    ki x 0.9 s x 30 um ~ 1,600 um and keep the command at the limit for seconds), so 0.5 s
    after the reference returns the error is below 0.01 um."""
    h = 1e-3
    xd = lambda t: np.where(t < 1.0, 50.0, 0.0)  # noqa: E731
    r = run_loop(fmus, h, 1.6, xd, lambda t: 0 * t, ctrl={"mode": 2}, act={"tau": TAU})
    kp, _, _ = sample_gains(len(r["t"]), h)
    integral = r["xd"] - kp * r["e"] - r["ud"]
    cut = r["v"] == 6.0
    assert cut[100:1000].all()
    # held whenever the step would have pushed u_d further up (e < 0)
    held = cut[:-1] & (r["e"][:-1] < 0)
    assert held.sum() > 800
    np.testing.assert_allclose(np.diff(integral)[held], 0.0, rtol=0, atol=1e-11)  # recovery rounding
    assert np.abs(integral[:1000]).max() < 1.0
    assert np.max(np.abs(r["e"][r["t"] >= 1.5])) <= 0.01


def test_funnel_is_monitored_not_acted_on(fmus):
    """Started outside the funnel (e(0) = 20 um > Mup rho0 = 10 um): the exit is counted and
    logged and the funnel re-initialised as in mode 1, the estimates stay, and u_d is the
    PI's (the same as with a funnel that never closes)."""
    h = 1e-3
    zero = lambda t: 0 * t  # noqa: E731
    r = run_loop(fmus, h, 0.5, zero, zero, ctrl={"mode": 2}, act={"tau": TAU, "x0": 20.0})
    wide = run_loop(fmus, h, 0.5, zero, zero, ctrl={"mode": 2, "rho0": 100.0},
                    act={"tau": TAU, "x0": 20.0})
    assert r["funnelResets"] >= 1 and not r["inFunnel"][0] and wide["funnelResets"] == 0
    assert any("inFunnel" in w for w in r["warnings"])
    np.testing.assert_array_equal(r["ud"], wide["ud"])
    np.testing.assert_array_equal(r["v"], wide["v"])
    assert np.all(r["zetaHat"] == 0.1) and np.all(r["aHat"] == 0) and np.all(r["DHat"] == 0)


@pytest.mark.parametrize("start,words", [({"mode": 3}, "mode = 3"),
                                         ({"mode": 2, "piSpeed": 0.5}, "piSpeed = 0.5"),
                                         ({"mode": 2, "piSpeed": 1e7}, "piSpeed = 1e+07")])
def test_bad_mode_or_speed_is_refused(fmus, start, words):
    ctrl = Host(fmus[CTRL], name=CTRL)
    try:
        ctrl.enter(**start)
        assert ctrl.status("exitInitializationMode") == fmi2Error
        assert words in ctrl.last_error()
    finally:
        ctrl.free()


def test_fmu_state_carries_the_integral(fmus):
    """Serialized at 1.2 s and resumed in fresh instances, the mode 2 loop continues bit for
    bit (the integral and the gains are in the blob)."""
    h, T = 1e-3, 2.0
    xd, dxd = sine(5.0, 1.0)
    start = {"mode": 2, "p0": 0.0284 * 1.2}
    whole = run_loop(fmus, h, T, xd, dxd, ctrl=start, act={"tau": TAU}, save_at=1200)
    rest = run_loop(fmus, h, T, xd, dxd, ctrl=start, act={"tau": TAU}, resume=whole["saved"])
    for name in ("v", "ud", "e", "x"):
        np.testing.assert_array_equal(rest[name], whole[name][1200:])


@pytest.mark.parametrize("h", [1e-3, 1e-4])
def test_first_step_returns_the_outputs_of_initialisation(fmus, h):
    """As in mode 1 (docs/model.md §8.5): the first doStep with unchanged inputs recomputes
    the outputs of initialisation, whatever h, so an actuator that already holds the initial
    v stays in step with the controller's inverse."""
    names = ["v", "ud", "e", "piIntegral"]
    ctrl = Host(fmus[CTRL], name=CTRL)
    try:
        ctrl.init(mode=2, x=1.8, dxd=5.0)
        before = [ctrl.get(n) for n in ["v", "ud", "e"]]
        ctrl.fmu.doStep(0.0, h)
        after = [ctrl.get(n) for n in names]
        assert before == after[:3] and after[3] != 0.0
    finally:
        ctrl.free()


@pytest.mark.slow
def test_cosimulation_keeps_the_actuator_and_the_inverse_in_step(fmus):
    """Through aspifmu.cosim (which hands the controller's initial v to the actuator at
    initialisation), with the model equal to the actuator's, u = u_d at every sample."""
    from aspifmu.experiments.closed_loop import closed_loop
    from aspifmu.experiments.compensation import compensation_error

    for h in (1e-3, 1e-4):
        res, _track = closed_loop(fmus, stop_time=0.5, step=h, mode=2)
        assert np.max(np.abs(compensation_error(res))) <= 1e-9, h


def test_loop_records_the_same_as_a_step_by_step_host(fmus):
    """Loop's raw calls and Host's fmpy calls see the same piIntegral (a smoke test of the
    new outputs through the variable table)."""
    loop = Loop(fmus, 1e-3, lambda t: 0 * t, lambda t: 0 * t, ctrl={"mode": 2}, act={"x0": 1.0})
    try:
        r = loop.run(10)
        kp, ki, _ = gains(TAU, SPEED, 1e-3)
        assert loop.ctrl.get("piKp") == pytest.approx(kp, rel=1e-13)
        expect = -np.sum(r["ud"][-1:] + kp * r["e"][-1:])  # I at the last sample
        assert loop.ctrl.get("piIntegral") == pytest.approx(expect + ki * 1e-3 * r["e"][-1], abs=1e-12)
    finally:
        loop.free()
