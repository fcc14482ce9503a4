"""AspiActuator FMU, its model through the FMI (docs/model.md §2, §7): the paper's actuator
as its defaults, the hysteresis and the exact first-order dynamics over fixed and variable
steps, other parameters, the timing convention, the sensor's quantisation and noise, finite
outputs, and instances that do not share state (in one thread or several).

References come from the C core through aspifmu (hysteresis, first-order filter), never
from a Python re-implementation. The actuator as a package: test_fmu_actuator_package.py;
the shared glue (call sequences, FMU states and blobs, random call sequences, status
functions, logging, every parameter's refusal): tests/fmu/, for every FMU."""
import ctypes
import math
import threading

import aspifmu
import numpy as np
import pytest
from aspifmu import _core, fmubuild
from host import Host, fmi2Error

ACT = "AspiActuator"
TAU = 0.1


@pytest.fixture(scope="module")
def act(fmus):
    return fmus[ACT]


def reversing_input(n, seed=0, amp=5.5):
    """Many reversals of varying amplitude inside the model's monotone range (|v| < 6 A)."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    env = amp * (0.35 + 0.65 * np.abs(np.sin(2 * np.pi * k / 997.0)))
    v = env * np.sin(2 * np.pi * k / 61.0) + 0.3 * rng.standard_normal(n)
    return np.clip(v, -6.0, 6.0)


def run(host, v, steps, t0=0.0):
    """v[0] as start value, then step k holds v[k] over steps[k]; returns x, u after init
    and after each step (len(v) + 1 samples; the last step repeats v[-1])."""
    s = host
    vr_v, vr_x, vr_u = s.vr("v"), s.vr("x"), s.vr("u")
    xs, us = [], []
    t = t0
    x, u = s.fmu.getReal([vr_x, vr_u])
    xs.append(x), us.append(u)
    for k, h in enumerate(steps):
        s.fmu.setReal([vr_v], [float(v[k])])
        s.fmu.doStep(t, float(h))
        t += float(h)
        x, u = s.fmu.getReal([vr_x, vr_u])
        xs.append(x), us.append(u)
    return np.array(xs), np.array(us)


def reference(v, steps, x0, tau=TAU, params=None):
    """u_k = Pi[v_0..v_k] by the C core (aspifmu.hysteresis), and the exact solution of
    tau x' = -x + u_k over each step, x_{k+1} = e^{-h_k/tau} x_k + (1 - e^{-h_k/tau}) u_k,
    written out here (not the core's first_order_coefficients, so that the FMU's
    discretisation is checked against an independent formula)."""
    params = aspifmu.paper_parameters() if params is None else params
    u = aspifmu.hysteresis(params, np.asarray(v, dtype=float))
    x = [x0]
    for k, h in enumerate(steps):
        decay, gain = math.exp(-float(h) / tau), -math.expm1(-float(h) / tau)
        x.append(decay * x[-1] + gain * u[k])
    return np.array(x), u


# ---------------------------------------------------------------- defaults -----

@pytest.mark.slow
def test_defaults_are_the_paper_model(act):
    info = fmubuild.model_table(ACT)
    start = {v.name: v.start for v in info.variables}
    expected = aspifmu.start_values(aspifmu.paper_parameters())
    for name, value in expected.items():
        assert start[name] == value, name
    assert start["nPlay"] == 8 and start["nShift"] == 3
    for i in range(9, 17):
        assert start[f"p[{i}]"] == 0.0
    assert (start["tau"], start["x0"], start["sensorResolution"], start["noiseStd"]) == (0.1, 0.0, 0.0, 0.0)
    # and the instance really starts from them
    s = Host(act).enter()
    p = aspifmu.paper_parameters()
    assert s.get("p[8]") == p.p[7] and s.get("c[3]") == p.c[2] and s.get("R1") == p.R1
    s.free()


# ---------------------------------------------------------------- numerics -----

@pytest.mark.parametrize("h", [1e-5, 1e-4, 1e-3, 1e-2])
def test_hysteresis_and_exact_dynamics_fixed_steps(act, h):
    n = 3000
    v = reversing_input(n, seed=1)
    s = Host(act).init(v=v[0], x0=1.8)
    x, u = run(s, v, np.full(n, h))
    s.free()
    x_ref, u_ref = reference(v, np.full(n, h), 1.8)
    assert np.sum(np.diff(np.sign(np.diff(v))) != 0) > 500  # many reversals
    np.testing.assert_allclose(u[1:], u_ref, rtol=0, atol=1e-12)
    assert u[0] == u_ref[0]
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-12)
    # the FMI filter convention equals the core's first_order_filter
    np.testing.assert_allclose(x[:-1], _core.filter_first_order(h, TAU, 1.8, u_ref), rtol=0, atol=1e-12)


def test_hysteresis_and_exact_dynamics_variable_steps(act):
    n = 3000
    v = reversing_input(n, seed=2)
    steps = 10 ** np.random.default_rng(3).uniform(-5, -2, n)
    s = Host(act).init(v=v[0], x0=-0.5)
    x, u = run(s, v, steps)
    s.free()
    x_ref, u_ref = reference(v, steps, -0.5)
    np.testing.assert_allclose(u[1:], u_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-12)


def test_other_parameters_and_tau(act):
    p = aspifmu.AspiParameters(p0=0.5, p=[0.3, 0.2, 0.1], r=[0.5, 1.0, 2.0], q=[0.1, 0.05], c=[1.5, 0.7],
                               g1=0.01, g2=0.2, R1=0.4)
    n = 1500
    v = reversing_input(n, seed=4, amp=4.0)
    s = Host(act).init(v=v[0], tau=0.02, x0=0.3, **aspifmu.start_values(p))
    x, u = run(s, v, np.full(n, 1e-3))
    s.free()
    x_ref, u_ref = reference(v, np.full(n, 1e-3), 0.3, tau=0.02, params=p)
    np.testing.assert_allclose(u[1:], u_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-12)


def test_timing_after_initialization_and_in_initialization_mode(act):
    s = Host(act).enter(start_time=3.0, v=2.5, x0=1.25)
    u_expected = aspifmu.hysteresis(aspifmu.paper_parameters(), [2.5])[0]
    assert (s.get("x"), s.get("u")) == (1.25, u_expected)  # calculated initial outputs
    s.set(tau=-1.0)
    assert s.get("tau") == -1.0  # parameters are read without evaluating the model
    assert s.status("fmi2GetReal", (ctypes.c_uint * 1)(11), 1, (ctypes.c_double * 1)()) == fmi2Error
    assert "cannot compute initial values: tau = -1" in s.last_error()
    s.fmu.reset()
    s.init(start_time=3.0, v=2.5, x0=1.25)
    assert (s.get("x"), s.get("u")) == (1.25, u_expected)
    s.set(v=-1.0)  # no direct feedthrough
    assert s.get("u") == u_expected
    s.fmu.doStep(3.0, 0.05)
    u1 = aspifmu.hysteresis(aspifmu.paper_parameters(), [2.5, -1.0])[1]
    assert s.get("u") == u1
    decay, gain = _core.step_coefficients(0.05, TAU)
    assert s.get("x") == decay * 1.25 + gain * u1
    assert s.fmu.getRealStatus(2) == pytest.approx(3.05)  # fmi2LastSuccessfulTime
    assert s.fmu.getBooleanStatus(3) == 0  # fmi2Terminated
    s.free()


def test_sensor_quantisation_and_noise(act):
    n = 4000
    v = reversing_input(n, seed=5)
    steps = np.full(n, 1e-3)
    x_true, _ = reference(v, steps, 0.0)
    res = 0.03553
    s = Host(act).init(v=v[0], sensorResolution=res)
    xq, _ = run(s, v, steps)
    s.free()
    np.testing.assert_allclose(xq / res, np.round(xq / res), rtol=0, atol=1e-9)
    assert np.max(np.abs(xq - x_true)) <= res / 2 * (1 + 1e-9)
    assert len(np.unique(xq)) > 50

    def noisy(seed, std=0.05, resolution=0.0):
        s = Host(act).init(v=v[0], noiseStd=std, seed=seed, sensorResolution=resolution)
        x, _ = run(s, v, steps)
        s.free()
        return x

    a, b, c = noisy(7), noisy(7), noisy(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)
    err = a - x_true
    assert abs(err.mean()) < 4 * 0.05 / math.sqrt(n + 1)
    assert err.std() == pytest.approx(0.05, rel=0.06)
    both = noisy(7, 0.05, res)
    np.testing.assert_allclose(both, res * np.round(a / res), rtol=0, atol=1e-12)  # Q(x + noise)


# ---------------------------------------------------------------- outputs -----

def test_outputs_are_never_non_finite(act):
    # a quantisation step far below the resolution of x as a double leaves x as it is
    # (res * round(x / res) overflowed to inf once x / res exceeded DBL_MAX)
    s = Host(act).init(x0=1.0, sensorResolution=1e-320)
    assert s.get("x") == 1.0
    s.fmu.doStep(0.0, 1e-3)
    decay, gain = math.exp(-1e-3 / TAU), -math.expm1(-1e-3 / TAU)
    assert s.get("x") == pytest.approx(decay * 1.0 + gain * s.get("u"), rel=1e-15)
    s.free()
    # a start value beyond the input range (where Pi[v] could overflow) is refused at
    # initialization, naming the input
    for when in ("exit", "get"):
        s = Host(act).enter(v=1e308)
        if when == "get":  # the calculated initial value in InitializationMode
            assert s.status("fmi2GetReal", (ctypes.c_uint * 1)(11), 1, (ctypes.c_double * 1)()) == fmi2Error
        else:
            assert s.status("fmi2ExitInitializationMode") == fmi2Error
        assert "v = 1e+308: the input must be finite and within +-1e+12 A" in s.last_error(), s.messages
        s.fmu.reset()
        s.init(v=5.0)
        assert math.isfinite(s.get("u"))
        s.free()


# ------------------------------------------------------------ independence -----

def _solo(act, settings, v, h, name="solo"):
    s = Host(act, name=name).init(v=v[0], **settings)
    x, u = run(s, v, np.full(len(v), h))
    s.free()
    return x, u


CASES = [dict(x0=0.0), dict(x0=1.0, noiseStd=0.03, seed=5), dict(tau=0.01, sensorResolution=0.02),
         dict(x0=-2.0, noiseStd=0.1, seed=9, tau=0.5)]


def test_two_instances_in_one_process_are_independent(act):
    n, h = 800, 1e-3
    v1, v2 = reversing_input(n, seed=10), reversing_input(n, seed=11)
    a = Host(act, name="a").init(v=v1[0], **CASES[1])
    b = Host(act, name="b").init(v=v2[0], **CASES[3])
    xa, xb = [], []
    for k in range(n):  # interleaved
        a.fmu.setReal([0], [v1[k]])
        b.fmu.setReal([0], [v2[k]])
        a.fmu.doStep(k * h, h)
        b.fmu.doStep(k * h, h)
        xa.append(a.fmu.getReal([10, 11]))
        xb.append(b.fmu.getReal([10, 11]))
    a.free(), b.free()
    sa, sb = _solo(act, CASES[1], v1, h), _solo(act, CASES[3], v2, h)
    assert np.array_equal(np.array(xa), np.column_stack(sa)[1:])
    assert np.array_equal(np.array(xb), np.column_stack(sb)[1:])


def test_instances_in_parallel_threads_match_solo_runs(act):
    n, h = 1500, 1e-3
    inputs = [reversing_input(n, seed=20 + i) for i in range(len(CASES))]
    solo = [_solo(act, CASES[i], inputs[i], h) for i in range(len(CASES))]
    hosts = [Host(act, name=f"t{i}").init(v=inputs[i][0], **CASES[i]) for i in range(len(CASES))]
    results = [None] * len(CASES)
    errors = []
    barrier = threading.Barrier(len(CASES))

    def work(i):
        try:
            barrier.wait()
            results[i] = run(hosts[i], inputs[i], np.full(n, h))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(CASES))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for h in hosts:
        h.free()
    assert not errors
    for i in range(len(CASES)):
        assert np.array_equal(results[i][0], solo[i][0]) and np.array_equal(results[i][1], solo[i][1])
