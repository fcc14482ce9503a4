"""AspiController FMU, its behaviour through the FMI: the exact inverse compensator (mode 0)
and prescribed performance adaptive control (mode 1, docs/model.md §8), in closed loop with
the AspiActuator FMU (tests/controller_loop.py), its initial outputs, absurd and refused
inputs, edge parameters, its FMU state carrying a closed loop bit for bit, and the law
checked from its outputs. The controller as a package: test_fmu_controller_package.py."""

import math

import numpy as np
import pytest
from controller_loop import CTRL, CTRL_OUTPUTS, V_LIMIT, Loop, run_loop, sine
from fmpy import read_model_description
from host import Host, fmi2Error, fmi2Warning

# ------------------------------------------------------------------ mode 0 -----


def reversals(x):
    d = np.diff(x)
    d = d[d != 0]
    return int(np.sum(np.sign(d[1:]) != np.sign(d[:-1])))


MINOR_LOOPS = (lambda t: 4.0 * np.sin(2 * np.pi * t) + 1.5 * np.sin(2 * np.pi * 7 * t) * np.exp(-0.2 * t),
               lambda t: 8 * np.pi * np.cos(2 * np.pi * t)
               + 1.5 * np.exp(-0.2 * t) * (14 * np.pi * np.cos(2 * np.pi * 7 * t) - 0.2 * np.sin(2 * np.pi * 7 * t)))


@pytest.mark.parametrize("reference", ["sine 2", "sine 5", "sine 10", "minor loops"])
def test_mode0_compensation_is_exact_when_model_is_true(fmus, reference):
    """Fig. 13's simulation: with the estimated model equal to the actuator's, the actuator's
    hysteresis output u equals xd (u over [t, t + h) is Pi[v(t)], v(t) = Pi^-1[xd(t)])."""
    if reference == "minor loops":
        xd, dxd = MINOR_LOOPS
    else:
        xd, dxd = sine(float(reference.split()[1]), 2 * np.pi)
    loop = Loop(fmus, 1e-3, xd, dxd, ctrl={"mode": 0})
    try:
        r = loop.run(4000)
    finally:
        loop.free()
    assert reversals(r["xd"]) >= 7
    if reference == "minor loops":
        assert reversals(r["xd"]) >= 50
    np.testing.assert_array_equal(r["ud"], r["xd"])
    assert np.max(np.abs(r["u"] - r["xd"])) <= 1e-9
    assert np.max(np.abs(r["inverseResidual"])) <= 1e-9
    assert np.max(np.abs(r["v"])) < V_LIMIT
    # the compensator does not adapt
    assert np.all(r["zetaHat"] == 0.1) and np.all(r["aHat"] == 0) and np.all(r["DHat"] == 0)


def test_mode0_out_of_reach_clamps_to_the_limit_and_reports_the_residual(fmus):
    loop = Loop(fmus, 1e-3, lambda t: 0 * t + 50.0, lambda t: 0 * t, ctrl={"mode": 0})
    try:
        r = loop.run(3)
        assert np.all(r["v"] == 6.0)
        # the actuator's u is Pi[vMax] < 50, so the residual is u - 50
        np.testing.assert_allclose(r["inverseResidual"], r["u"] - 50.0, rtol=0, atol=1e-12)
        assert np.all(r["inverseResidual"] < -30)
    finally:
        loop.free()


def test_initial_outputs_are_those_of_the_first_step(fmus):
    ctrl = Host(fmus[CTRL], name=CTRL)
    try:
        ctrl.init(x=1.8, dxd=5.0)
        before = [ctrl.get(n) for n in CTRL_OUTPUTS]
        assert before[0] != 0.0 and ctrl.get("inFunnel") is True
        ctrl.fmu.doStep(0.0, 1e-3)
        after = [ctrl.get(n) for n in CTRL_OUTPUTS]
        assert before == after
    finally:
        ctrl.free()


# ------------------------------------------------------------------ mode 1 -----

# paper's closed-loop experiment (docs/model.md §8)
RHO0, RHOINF, LAMBDA, MLOW, MUP = 1.0, 0.07, 1.0, -10.0, 10.0
PAPER_ERROR = 0.45  # um, the paper's steady error


def scaled_weights(factor):
    start = {"p0": 0.0284 * factor}
    p = [0.8593, 0.1166, 0.1348, 0.2873, 0.1529, 0.1704, 0.0348, 0.3617]
    q = [0.0567, 0.0391, 0.2777]
    start.update({f"p[{i + 1}]": w * factor for i, w in enumerate(p)})
    start.update({f"q[{j + 1}]": w * factor for j, w in enumerate(q)})
    return start


CLOSED_LOOP_CASES = {
    "nominal h=1e-3": (1e-3, {}),
    "nominal h=1e-4": (1e-4, {}),
    "weights +15%": (1e-3, scaled_weights(1.15)),
    "weights -15%": (1e-3, scaled_weights(0.85)),
    "sensor quantisation+noise": (1e-3, {"sensorResolution": 0.03553, "noiseStd": 0.02, "seed": 7}),
    # the issue asks for both steps: the variants at 1e-4 too
    "weights +15% h=1e-4": (1e-4, scaled_weights(1.15)),
    "weights -15% h=1e-4": (1e-4, scaled_weights(0.85)),
    "sensor quantisation+noise h=1e-4": (1e-4, {"sensorResolution": 0.03553, "noiseStd": 0.02, "seed": 7}),
}


def paper_closed_loop(fmus, h, act=None, ctrl=None, T=45.0):
    start = {"tau": 0.1, "x0": 1.8}
    start.update(act or {})
    r = run_loop(fmus, h, T, *sine(5.0, 1.0), ctrl=ctrl, act=start)
    r["warning_steps"] = sum(status == fmi2Warning for _t, status in r["statuses"])
    return r


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CLOSED_LOOP_CASES))
def test_mode1_closed_loop_stays_in_the_funnel(fmus, case):
    """The paper's experiment (x(0) = 1.8 um, xd = 5 sin t, 45 s): the error stays strictly
    inside Mlow rho(t) < e < Mup rho(t) throughout; over 40-45 s it is far below the paper's
    0.45 um; the current stays within +-6 A."""
    h, act = CLOSED_LOOP_CASES[case]
    r = paper_closed_loop(fmus, h, act)
    t = r["t"]
    e = r["x"] - r["xd"]
    rho = (RHO0 - RHOINF) * np.exp(-LAMBDA * t) + RHOINF
    np.testing.assert_allclose(r["rho"], rho, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(r["e"], e)
    assert np.all(MLOW * rho < e) and np.all(e < MUP * rho)
    assert r["inFunnel"][-1] and r["warning_steps"] == 0
    late = np.max(np.abs(e[t >= 40.0]))
    vmax = np.max(np.abs(r["v"]))
    print(f"\n{case}: max|e| over 40-45 s = {late:.4f} um, max|v| = {vmax:.3f} A, "
          f"zetaHat(45) = {r['zetaHat'][-1]:.4f}, aHat(45) = {r['aHat'][-1]:.4f}, DHat(45) = {r['DHat'][-1]:.3f}, "
          f"inverse evaluations mean {r['inverseEvaluations'].mean():.2f} max {r['inverseEvaluations'].max()}")
    assert late <= PAPER_ERROR
    assert late <= (0.1 if "noise" not in case else 0.25)  # measured x: includes the noise
    assert vmax <= V_LIMIT
    assert np.max(np.abs(r["inverseResidual"])) <= 1e-9  # u_d was reachable throughout
    assert 1 <= r["inverseEvaluations"].min() and r["inverseEvaluations"].max() <= 64  # bounded work
    # projection keeps the estimates in their bounds
    md = read_model_description(str(fmus[CTRL]))
    start = {v.name: float(v.start) for v in md.modelVariables if v.causality == "parameter"}
    assert np.all((r["zetaHat"] >= start["zetaMin"]) & (r["zetaHat"] <= start["zetaMax"]))
    assert np.all((r["DHat"] >= 0.0) & (r["DHat"] <= start["DMax"]))
    assert np.all(np.isfinite(r["aHat"]))


@pytest.mark.slow
@pytest.mark.parametrize("tau", [0.3, 0.03, 0.01])
def test_mode1_projection_keeps_the_paper_gains_in_the_funnel_for_other_tau(fmus, tau):
    """docs/model.md §7: without bounds the paper's gains leave the funnel for tau of
    10-30 ms (zetaHat turns negative at 1 ms). With the projection they stay inside (larger
    steady error for fast actuators)."""
    r = paper_closed_loop(fmus, 1e-3, {"tau": tau})
    e = r["x"] - r["xd"]
    assert np.all(r["funnelLow"] < e) and np.all(e < r["funnelUp"]) and r["inFunnel"][-1]
    assert np.max(np.abs(e[r["t"] >= 40.0])) <= PAPER_ERROR
    assert np.max(np.abs(r["v"])) <= V_LIMIT and np.all(r["zetaHat"] > 0)


def test_mode1_without_projection_bounds_dhat_keeps_growing(fmus):
    """Why DMax exists: with a large bound, DHat grows throughout the run (the paper's laws
    with sat(z1) let it grow without bound); with the default it stops at DMax."""
    r = paper_closed_loop(fmus, 1e-3, ctrl={"DMax": 1e6}, T=20.0)
    d = r["DHat"]
    assert d[-1] > 20.0 and np.all(np.diff(d) >= 0) and d[-1] - d[len(d) // 2] > 5.0


@pytest.mark.parametrize("start", [{"act": {"x0": 50.0}}, {"act": {"x0": -50.0}},
                                   {"act": {"x0": 1.8}, "ctrl": {"rho0": 0.07}}])
def test_started_outside_the_funnel(fmus, start):
    """Started outside: finite outputs; the first step re-initialises the performance
    function from the error (funnelResets = 1, logged as a warning while fmi2DoStep returns
    fmi2OK), inFunnel is true again afterwards, currents within the limits; the loop brings
    the error back."""
    r = paper_closed_loop(fmus, 1e-3, act=dict({"tau": 0.1}, **start["act"]), ctrl=start.get("ctrl"),
                          T=20.0)
    for name in CTRL_OUTPUTS:
        assert np.all(np.isfinite(r[name])), name
    assert r["funnelResets"] == 1 and r["inFunnel"][-1]
    assert np.max(np.abs(r["v"])) <= V_LIMIT
    assert r["warning_steps"] == 0
    warnings = [m for m in r["messages"] if m[0] == 1]
    exits = [w for w in warnings if "inFunnel" in w[2]]
    assert len(exits) == 1 and "t = 0" in exits[0][2] and exits[0][1] == "logStatusWarning"
    assert np.max(np.abs(r["e"][r["t"] >= 15])) < 0.45


def test_absurd_finite_inputs_give_finite_outputs(fmus):
    ctrl = Host(fmus[CTRL], name=CTRL)
    try:
        ctrl.init()
        t = 0.0
        for x, xd, dxd in [(1e300, -1e300, 1e308), (-1e308, 1e308, -1e308), (1e6, 0.0, 0.0),
                           (0.0, 0.0, 0.0), (5e-324, 0.0, 1e-300)]:
            ctrl.set(x=x, xd=xd, dxd=dxd)
            ctrl.fmu.doStep(t, 1e-3)
            t += 1e-3
            values = [ctrl.get(n) for n in CTRL_OUTPUTS]
            assert all(math.isfinite(v) for v in values), (x, xd, dxd, values)
            assert -6.0 <= ctrl.get("v") <= 6.0
        assert ctrl.get("funnelResets") >= 1
    finally:
        ctrl.free()


# ------------------------------------------------------------ parameter checks -----

# Every parameter's refusal by name: tests/fmu/test_parameters.py (exhaustive, both FMUs).


def test_valid_edge_parameters_are_accepted(fmus):
    ctrl = Host(fmus[CTRL], name=CTRL).enter(**{"rho0": 0.07, "lambda": 0.0, "k1": 0.0, "etaD": 0.0,
                                                "DMax": 0.0, "zetaMin": 0.1, "zetaMax": 0.1, "mode": 0})
    try:
        assert ctrl.status("exitInitializationMode") == 0
    finally:
        ctrl.free()


def test_non_finite_input_at_do_step_is_refused_and_state_kept(fmus):
    xd, dxd = sine(5.0, 1.0)
    loop = Loop(fmus, 1e-3, xd, dxd, act={"x0": 1.8, "tau": 0.1})
    try:
        loop.run(100)
        before = [loop.ctrl.get(n) for n in CTRL_OUTPUTS]
        loop.ctrl.set(dxd=math.nan)
        assert loop.ctrl.status("doStep", 0.1, 1e-3) == fmi2Error
        assert "dxd" in loop.ctrl.last_error()
        assert [loop.ctrl.get(n) for n in CTRL_OUTPUTS] == before
    finally:
        loop.free()


# ------------------------------------------------------------------ FMU state -----

def test_fmu_state_round_trip_reproduces_the_closed_loop_bit_identically(fmus):
    """Closed loop with sensor noise (its stream is actuator state): from a point saved at
    20 s, setFMUstate and serialize -> deserialize into fresh instances both continue
    exactly as the uninterrupted run."""
    xd, dxd = sine(5.0, 1.0)
    act = {"x0": 1.8, "tau": 0.1, "sensorResolution": 0.03553, "noiseStd": 0.02, "seed": 3}
    loop = Loop(fmus, 1e-3, xd, dxd, act=act)
    fresh = Loop(fmus, 1e-3, xd, dxd, act=act)
    try:
        loop.run(20000)
        saved = loop.save()
        blobs = loop.serialize(saved)
        reference = loop.run(5000)
        loop.restore(saved)
        again = loop.run(5000)
        fresh.restore(blobs)
        revived = fresh.run(5000)
        for name in ["t", "x", "u"] + CTRL_OUTPUTS:
            np.testing.assert_array_equal(again[name], reference[name], err_msg=name)
            np.testing.assert_array_equal(revived[name], reference[name], err_msg=name)
        # the adaptive estimates are part of the state: they moved during the saved stretch
        assert reference["aHat"][0] != reference["aHat"][-1]
    finally:
        loop.free()
        fresh.free()


# Call sequences, damaged and crafted blobs: tests/fmu/ (the shared glue, for every FMU).


# -------------------------------------------------- the law, checked against docs/model.md §8

def test_outputs_follow_the_law_of_model_md_section_8(fmus):
    """Independent check of the implemented law (signs and r1 factors of docs/model.md §8)
    from the FMU's outputs: u_d at each sample and the exact held-right-hand-side update of
    the estimates between samples, with the projection."""
    h = 1e-3
    r = paper_closed_loop(fmus, h, scaled_weights(1.15), T=12.0)
    k1, eta_zeta, gamma_a, eta_d, zmin, zmax, dmax = 45.0, 1.0, 1.0, 40.0, 0.01, 0.3, 20.0
    t, x, e, rho, z1 = r["t"], r["xHat"], r["xHat"] - r["xd"], r["rho"], r["z1"]
    zeta, a, d = r["zetaHat"], r["aHat"], r["DHat"]
    # the law works on the measurement filter's estimate (docs/timescale.md section 4): the
    # actuator model's prediction from the last estimate and the command's hysteresis output,
    # corrected by L = 1 - e^{-h/filterTauEff} of the innovation; e stays the raw error
    np.testing.assert_array_equal(r["e"], r["x"] - r["xd"])
    keep, gain = np.exp(-h / 0.1), -np.expm1(-h / 0.01)
    pred = keep * x[:-1] + (1 - keep) * (r["ud"] + r["inverseResidual"])[:-1]
    np.testing.assert_allclose(x[1:], pred + gain * (r["x"][1:] - pred), rtol=1e-12, atol=1e-12)
    assert x[0] == r["x"][0]
    s = e / rho
    np.testing.assert_allclose(z1, 0.5 * np.log((s - MLOW) / (MUP - s)), rtol=1e-12, atol=1e-15)
    r1 = (1 / (2 * rho)) * (1 / (s - MLOW) + 1 / (MUP - s))
    drho = -LAMBDA * (RHO0 - RHOINF) * np.exp(-LAMBDA * t)
    ud1 = -k1 * z1 / r1 + 5 * np.cos(t) + e * drho / rho - a * x - d * np.clip(z1, -1, 1)
    np.testing.assert_allclose(r["ud"], zeta * ud1, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(a[1:], a[:-1] + h * gamma_a * r1[:-1] * z1[:-1] * x[:-1], rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(zeta[1:], np.clip(zeta[:-1] - h * eta_zeta * r1[:-1] * z1[:-1] * ud1[:-1], zmin, zmax),
                               rtol=1e-12, atol=1e-14)
    np.testing.assert_allclose(d[1:], np.clip(d[:-1] + h * eta_d * r1[:-1] * np.abs(z1[:-1]), 0, dmax),
                               rtol=1e-12, atol=1e-14)
    # both projections were active during the run
    assert np.any(zeta == zmax) and np.any(d == dmax)


def test_performance_function_starts_at_the_start_time(fmus):
    """rho is a function of t - t0: an experiment starting at t0 = 10 s begins with rho0."""
    s = Host(fmus[CTRL])
    try:
        s.init(start_time=10.0, x=0.5)
        assert s.get("rho") == 1.0 and s.get("funnelUp") == 10.0
        s.fmu.doStep(10.0, 0.5)
        s.fmu.doStep(10.5, 0.5)
        assert s.get("rho") == pytest.approx((RHO0 - RHOINF) * math.exp(-0.5) + RHOINF, rel=1e-14)
        assert s.get("inFunnel") is True
    finally:
        s.free()
