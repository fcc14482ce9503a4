"""AspiController FMU: exact inverse compensator (mode 0) and prescribed performance adaptive
control (mode 1), driven with fmpy in closed loop with the AspiActuator FMU (issue 4).

The two FMUs are connected here by a minimal fixed-step Gauss-Seidel loop (controller first,
then the actuator over the same step), written against the raw FMI functions so that a 45 s
run at h = 1e-3 takes about a second. Crash-prone call sequences run in child processes."""

import ctypes
import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy import extract, read_model_description

from fmu_harness import Slave, fmi2Error, fmi2Warning

CTRL, ACT = "AspiController", "AspiActuator"

# paper's closed-loop experiment (docs/model.md §8)
RHO0, RHOINF, LAMBDA, MLOW, MUP = 1.0, 0.07, 1.0, -10.0, 10.0
PAPER_ERROR = 0.45  # um, the paper's steady error
V_LIMIT = 6.0  # A

CTRL_OUTPUTS = ["v", "ud", "e", "rho", "funnelLow", "funnelUp", "z1", "zetaHat", "aHat", "DHat",
                "inverseResidual"]


@pytest.fixture(scope="module")
def unzipped(fmus, tmp_path_factory):
    """Each FMU extracted once for this module: id -> (model description, directory)."""
    out = {}
    for fmu_id in (CTRL, ACT):
        d = tmp_path_factory.mktemp(fmu_id)
        out[fmu_id] = (read_model_description(str(fmus[fmu_id])), extract(str(fmus[fmu_id]), str(d)))
    return out


def instance(unzipped, fmu_id, start=None, name=None):
    """A logging instance (fmu_harness.Slave) in initialization mode with start values set."""
    _md, unzip_dir = unzipped[fmu_id]
    inst = Slave(unzip_dir, name=name or fmu_id, logging_on=True, unzipdir=unzip_dir)
    inst.fmu.setupExperiment(startTime=0.0)
    inst.fmu.enterInitializationMode()
    inst.set(**(start or {}))
    return inst


def real_port(inst, names):
    """Value references and a value buffer for raw fmi2GetReal/fmi2SetReal calls."""
    vr = (ctypes.c_uint * len(names))(*[inst.vr(n) for n in names])
    return vr, (ctypes.c_double * len(names))()


class Loop:
    """Controller -> actuator Gauss-Seidel loop with a fixed step h; the reference is
    xd(t), dxd(t) (vectorised callables)."""

    def __init__(self, unzipped, h, xd, dxd, ctrl=None, act=None):
        self.h = h
        self.xd, self.dxd = xd, dxd
        self.ctrl = instance(unzipped, CTRL, ctrl)
        self.act = instance(unzipped, ACT, act)
        self.act.fmu.exitInitializationMode()
        self.x = self.act.get("x")
        self.ctrl.set(x=self.x, xd=float(xd(0.0)), dxd=float(dxd(0.0)))
        self.ctrl.fmu.exitInitializationMode()
        self.k = 0  # steps done
        self._cin = real_port(self.ctrl, ["x", "xd", "dxd"])
        self._cout = real_port(self.ctrl, CTRL_OUTPUTS)
        self._ain = real_port(self.act, ["v"])
        self._aout = real_port(self.act, ["x", "u"])
        self._evals = (ctypes.c_uint * 1)(self.ctrl.vr("inverseEvaluations")), (ctypes.c_int * 1)()
        self.warning_steps = 0

    def run(self, n):
        """n steps; returns a dict of arrays: t, x (measured, at t), xd, u (actuator, over
        [t, t + h)), the controller's outputs at t and inFunnel after each step."""
        h = self.h
        t = (self.k + np.arange(n)) * h
        xd = np.broadcast_to(self.xd(t), (n,)).astype(float).tolist()
        dxd = np.broadcast_to(self.dxd(t), (n,)).astype(float).tolist()
        rec_x = np.empty(n)
        rec_u = np.empty(n)
        rec = np.empty((n, len(CTRL_OUTPUTS)))
        rec_evals = np.empty(n, dtype=int)
        evr, evals = self._evals
        get_ci = self.ctrl.fmu._functions["fmi2GetInteger"]
        cvr, cin = self._cin
        covr, cout = self._cout
        avr, ain = self._ain
        aovr, aout = self._aout
        nout = len(CTRL_OUTPUTS)
        fc, fa = self.ctrl.fmu._functions, self.act.fmu._functions
        c, a = self.ctrl.c, self.act.c
        set_c, step_c, get_c = fc["fmi2SetReal"], fc["fmi2DoStep"], fc["fmi2GetReal"]
        set_a, step_a, get_a = fa["fmi2SetReal"], fa["fmi2DoStep"], fa["fmi2GetReal"]
        x = self.x
        for i in range(n):
            tk = (self.k + i) * h
            cin[0] = x
            cin[1] = xd[i]
            cin[2] = dxd[i]
            rec_x[i] = x
            if set_c(c, cvr, 3, cin):
                raise RuntimeError(f"controller fmi2SetReal failed at t = {tk}: {self.ctrl.messages[-3:]}")
            status = step_c(c, tk, h, 1)
            if status:
                if status != 1:
                    raise RuntimeError(f"controller fmi2DoStep failed at t = {tk}: {self.ctrl.messages[-3:]}")
                self.warning_steps += 1
            get_c(c, covr, nout, cout)
            get_ci(c, evr, 1, evals)
            rec_evals[i] = evals[0]
            ain[0] = cout[0]
            set_a(a, avr, 1, ain)
            if step_a(a, tk, h, 1):
                raise RuntimeError(f"actuator fmi2DoStep failed at t = {tk}: {self.act.messages[-3:]}")
            get_a(a, aovr, 2, aout)
            x = aout[0]
            rec_u[i] = aout[1]
            rec[i] = cout
        self.x = x
        self.k += n
        out = {"t": t, "x": rec_x, "xd": np.asarray(xd), "u": rec_u, "inverseEvaluations": rec_evals}
        out.update({name: rec[:, j] for j, name in enumerate(CTRL_OUTPUTS)})
        out["inFunnel"] = self.ctrl.get("inFunnel")
        return out

    def save(self):
        """FMU states of both instances and the loop's own position (step, last x)."""
        return self.ctrl.fmu.getFMUstate(), self.act.fmu.getFMUstate(), self.k, self.x

    def restore(self, saved):
        cstate, astate, self.k, _x = saved
        self.ctrl.fmu.setFMUstate(cstate)
        self.act.fmu.setFMUstate(astate)
        self.x = self.act.get("x")  # the measurement the controller sees next

    def free(self):
        self.ctrl.free()
        self.act.free()


def sine(amplitude, omega):
    return (lambda t: amplitude * np.sin(omega * t)), (lambda t: amplitude * omega * np.cos(omega * t))


# ------------------------------------------------------------------ description -----

def test_interface_names_units_and_defaults(unzipped):
    md, _ = unzipped[CTRL]
    v = {x.name: x for x in md.modelVariables}
    for name in ("x", "xd", "dxd"):
        assert v[name].causality == "input" and v[name].type == "Real"
    for name in CTRL_OUTPUTS + ["inFunnel"]:
        assert v[name].causality == "output"
    assert v["inFunnel"].type == "Boolean" and v["mode"].type == "Integer"
    assert v["v"].unit == "A" and v["x"].unit == "um" and v["dxd"].unit == "um/s"
    defaults = {"vMin": -6, "vMax": 6, "k1": 45, "etaZeta": 1, "GammaA": 1, "etaD": 40,
                "rho0": 1, "rhoInf": 0.07, "lambda": 1, "Mlow": -10, "Mup": 10, "zeta0": 0.1,
                "a0": 0, "D0": 0, "mode": 1, "p0": 0.0284, "p[1]": 0.8593, "r[8]": 3.6177,
                "q[3]": 0.2777, "c[3]": 1.8, "g1": 0.0497, "g2": 0.6205, "R1": 100,
                "nPlay": 8, "nShift": 3}
    for name, value in defaults.items():
        assert v[name].causality == "parameter", name
        assert float(v[name].start) == pytest.approx(value, abs=0), name
    for name in ("zetaMin", "zetaMax", "DMax", "satWidth"):
        assert v[name].causality == "parameter"
    # the estimated model's names and value references are the actuator's
    act = {x.name: x for x in unzipped[ACT][0].modelVariables}
    for name in ["p0", "nPlay", "nShift", "g1", "g2", "R1"] + [f"{a}[{i}]" for a in "pr" for i in range(1, 17)] \
            + [f"{a}[{i}]" for a in "qc" for i in range(1, 9)]:
        assert (v[name].valueReference, v[name].start, v[name].unit) == \
               (act[name].valueReference, act[name].start, act[name].unit), name


# ------------------------------------------------------------------ mode 0 -----

def reversals(x):
    d = np.diff(x)
    d = d[d != 0]
    return int(np.sum(np.sign(d[1:]) != np.sign(d[:-1])))


MINOR_LOOPS = (lambda t: 4.0 * np.sin(2 * np.pi * t) + 1.5 * np.sin(2 * np.pi * 7 * t) * np.exp(-0.2 * t),
               lambda t: 8 * np.pi * np.cos(2 * np.pi * t)
               + 1.5 * np.exp(-0.2 * t) * (14 * np.pi * np.cos(2 * np.pi * 7 * t) - 0.2 * np.sin(2 * np.pi * 7 * t)))


@pytest.mark.parametrize("reference", ["sine 2", "sine 5", "sine 10", "minor loops"])
def test_mode0_compensation_is_exact_when_model_is_true(unzipped, reference):
    """Fig. 13's simulation: with the estimated model equal to the actuator's, the actuator's
    hysteresis output u equals xd (u over [t, t + h) is Pi[v(t)], v(t) = Pi^-1[xd(t)])."""
    if reference == "minor loops":
        xd, dxd = MINOR_LOOPS
    else:
        xd, dxd = sine(float(reference.split()[1]), 2 * np.pi)
    loop = Loop(unzipped, 1e-3, xd, dxd, ctrl={"mode": 0})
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


def test_mode0_out_of_reach_clamps_to_the_limit_and_reports_the_residual(unzipped):
    loop = Loop(unzipped, 1e-3, lambda t: 0 * t + 50.0, lambda t: 0 * t, ctrl={"mode": 0})
    try:
        r = loop.run(3)
        assert np.all(r["v"] == 6.0)
        # the actuator's u is Pi[vMax] < 50, so the residual is u - 50
        np.testing.assert_allclose(r["inverseResidual"], r["u"] - 50.0, rtol=0, atol=1e-12)
        assert np.all(r["inverseResidual"] < -30)
    finally:
        loop.free()


def test_initial_outputs_are_those_of_the_first_step(unzipped):
    xd, dxd = sine(5.0, 1.0)
    ctrl = instance(unzipped, CTRL, {"x": 1.8, "dxd": 5.0})
    try:
        ctrl.fmu.exitInitializationMode()
        before = [ctrl.get(n) for n in CTRL_OUTPUTS]
        assert before[0] != 0.0 and ctrl.get("inFunnel") is True
        ctrl.fmu.doStep(0.0, 1e-3)
        after = [ctrl.get(n) for n in CTRL_OUTPUTS]
        assert before == after
    finally:
        ctrl.free()


# ------------------------------------------------------------------ mode 1 -----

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


def paper_closed_loop(unzipped, h, act=None, ctrl=None, T=45.0):
    xd, dxd = sine(5.0, 1.0)
    start = {"tau": 0.1, "x0": 1.8}
    start.update(act or {})
    loop = Loop(unzipped, h, xd, dxd, ctrl=ctrl, act=start)
    try:
        r = loop.run(int(round(T / h)))
        r["warning_steps"] = loop.warning_steps
        r["messages"] = list(loop.ctrl.messages)
        r["funnelResets"] = loop.ctrl.get("funnelResets")
    finally:
        loop.free()
    return r


@pytest.mark.parametrize("case", list(CLOSED_LOOP_CASES))
def test_mode1_closed_loop_stays_in_the_funnel(unzipped, case):
    """The paper's experiment (x(0) = 1.8 um, xd = 5 sin t, 45 s): the error stays strictly
    inside Mlow rho(t) < e < Mup rho(t) throughout; over 40-45 s it is far below the paper's
    0.45 um; the current stays within +-6 A."""
    h, act = CLOSED_LOOP_CASES[case]
    r = paper_closed_loop(unzipped, h, act)
    t = r["t"]
    e = r["x"] - r["xd"]
    rho = (RHO0 - RHOINF) * np.exp(-LAMBDA * t) + RHOINF
    np.testing.assert_allclose(r["rho"], rho, rtol=1e-14, atol=0)
    np.testing.assert_array_equal(r["e"], e)
    assert np.all(MLOW * rho < e) and np.all(e < MUP * rho)
    assert r["inFunnel"] is True and r["warning_steps"] == 0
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
    start = {v.name: float(v.start) for v in unzipped[CTRL][0].modelVariables if v.causality == "parameter"}
    assert np.all((r["zetaHat"] >= start["zetaMin"]) & (r["zetaHat"] <= start["zetaMax"]))
    assert np.all((r["DHat"] >= 0.0) & (r["DHat"] <= start["DMax"]))
    assert np.all(np.isfinite(r["aHat"]))


@pytest.mark.parametrize("tau", [0.3, 0.03, 0.01])
def test_mode1_projection_keeps_the_paper_gains_in_the_funnel_for_other_tau(unzipped, tau):
    """docs/model.md §7: without bounds the paper's gains leave the funnel for tau of
    10-30 ms (zetaHat turns negative at 1 ms). With the projection they stay inside (larger
    steady error for fast actuators)."""
    r = paper_closed_loop(unzipped, 1e-3, {"tau": tau})
    e = r["x"] - r["xd"]
    assert np.all(r["funnelLow"] < e) and np.all(e < r["funnelUp"]) and r["inFunnel"] is True
    assert np.max(np.abs(e[r["t"] >= 40.0])) <= PAPER_ERROR
    assert np.max(np.abs(r["v"])) <= V_LIMIT and np.all(r["zetaHat"] > 0)


def test_mode1_without_projection_bounds_dhat_keeps_growing(unzipped):
    """Why DMax exists: with a large bound, DHat grows throughout the run (the paper's laws
    with sat(z1) let it grow without bound); with the default it stops at DMax."""
    r = paper_closed_loop(unzipped, 1e-3, ctrl={"DMax": 1e6}, T=20.0)
    d = r["DHat"]
    assert d[-1] > 20.0 and np.all(np.diff(d) >= 0) and d[-1] - d[len(d) // 2] > 5.0


@pytest.mark.parametrize("start", [{"act": {"x0": 50.0}}, {"act": {"x0": -50.0}},
                                   {"act": {"x0": 1.8}, "ctrl": {"rho0": 0.07}}])
def test_started_outside_the_funnel(unzipped, start):
    """Started outside: finite outputs; the first step re-initialises the performance
    function from the error (funnelResets = 1, logged as a warning while fmi2DoStep returns
    fmi2OK), inFunnel is true again afterwards, currents within the limits; the loop brings
    the error back."""
    r = paper_closed_loop(unzipped, 1e-3, act=dict({"tau": 0.1}, **start["act"]), ctrl=start.get("ctrl"),
                          T=20.0)
    for name in CTRL_OUTPUTS:
        assert np.all(np.isfinite(r[name])), name
    assert r["funnelResets"] == 1 and r["inFunnel"] is True
    assert np.max(np.abs(r["v"])) <= V_LIMIT
    assert r["warning_steps"] == 0
    warnings = [m for m in r["messages"] if m[0] == 1]
    exits = [w for w in warnings if "inFunnel" in w[2]]
    assert len(exits) == 1 and "t = 0" in exits[0][2] and exits[0][1] == "logStatusWarning"
    assert np.max(np.abs(r["e"][r["t"] >= 15])) < 0.45


def test_absurd_finite_inputs_give_finite_outputs(unzipped):
    ctrl = instance(unzipped, CTRL)
    try:
        ctrl.fmu.exitInitializationMode()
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


def test_valid_edge_parameters_are_accepted(unzipped):
    ctrl = instance(unzipped, CTRL, {"rho0": 0.07, "lambda": 0.0, "k1": 0.0, "etaD": 0.0,
                                     "DMax": 0.0, "zetaMin": 0.1, "zetaMax": 0.1, "mode": 0})
    try:
        assert ctrl.status("exitInitializationMode") == 0
    finally:
        ctrl.free()


def test_non_finite_input_at_do_step_is_refused_and_state_kept(unzipped):
    xd, dxd = sine(5.0, 1.0)
    loop = Loop(unzipped, 1e-3, xd, dxd, act={"x0": 1.8, "tau": 0.1})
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

def test_fmu_state_round_trip_reproduces_the_closed_loop_bit_identically(unzipped):
    """Closed loop with sensor noise (its stream is actuator state): from a point saved at
    20 s, setFMUstate and serialize -> deserialize into fresh instances both continue
    exactly as the uninterrupted run."""
    xd, dxd = sine(5.0, 1.0)
    act = {"x0": 1.8, "tau": 0.1, "sensorResolution": 0.03553, "noiseStd": 0.02, "seed": 3}
    loop = Loop(unzipped, 1e-3, xd, dxd, act=act)
    fresh = Loop(unzipped, 1e-3, xd, dxd, act=act)
    try:
        loop.run(20000)
        saved = loop.save()
        blobs = (loop.ctrl.fmu.serializeFMUstate(saved[0]), loop.act.fmu.serializeFMUstate(saved[1]))
        reference = loop.run(5000)
        loop.restore(saved)
        again = loop.run(5000)
        fresh.restore((fresh.ctrl.fmu.deSerializeFMUstate(blobs[0]), fresh.act.fmu.deSerializeFMUstate(blobs[1]),
                       saved[2], saved[3]))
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

def test_outputs_follow_the_law_of_model_md_section_8(unzipped):
    """Independent check of the implemented law (signs and r1 factors of docs/model.md §8)
    from the FMU's outputs: u_d at each sample and the exact held-right-hand-side update of
    the estimates between samples, with the projection."""
    h = 1e-3
    r = paper_closed_loop(unzipped, h, scaled_weights(1.15), T=12.0)
    k1, eta_zeta, gamma_a, eta_d, zmin, zmax, dmax = 45.0, 1.0, 1.0, 40.0, 0.01, 0.3, 20.0
    t, x, e, rho, z1 = r["t"], r["x"], r["e"], r["rho"], r["z1"]
    zeta, a, d = r["zetaHat"], r["aHat"], r["DHat"]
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


def test_performance_function_starts_at_the_start_time(unzipped):
    """rho is a function of t - t0: an experiment starting at t0 = 10 s begins with rho0."""
    _md, d = unzipped[CTRL]
    s = Slave(d, logging_on=True, unzipdir=d)
    try:
        s.init(start_time=10.0, x=0.5)
        assert s.get("rho") == 1.0 and s.get("funnelUp") == 10.0
        s.fmu.doStep(10.0, 0.5)
        s.fmu.doStep(10.5, 0.5)
        assert s.get("rho") == pytest.approx((RHO0 - RHOINF) * math.exp(-0.5) + RHOINF, rel=1e-14)
        assert s.get("inFunnel") is True
    finally:
        s.free()

