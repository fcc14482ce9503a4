"""AspiActuator FMU and the shared FMI 2.0 glue (issue 3), driven through fmpy.

References come from the C core through aspifmu (hysteresis, first-order filter), never
from a Python re-implementation. Crash-prone call sequences run in child processes
(fmu_harness.run_child), so a segfault or abort fails the test instead of pytest."""
import ctypes
import math
import os
import shutil
import struct
import subprocess
import sys
import threading
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract
from fmpy.validation import validate_fmu

import aspifmu
from aspifmu import _core, fmubuild
from fmu_harness import Slave, fmi2Error, fmi2OK, fnv1a, rebuild_from_sources

ACT = "AspiActuator"
REPO = Path(__file__).resolve().parents[1]
TAU = 0.1


@pytest.fixture(scope="module")
def act(fmus):
    return fmus[ACT]


@pytest.fixture(scope="module")
def unzipdir(act, tmp_path_factory):
    d = tmp_path_factory.mktemp("act")
    return extract(str(act), unzipdir=str(d))


def reversing_input(n, seed=0, amp=5.5):
    """Many reversals of varying amplitude inside the model's monotone range (|v| < 6 A)."""
    rng = np.random.default_rng(seed)
    k = np.arange(n)
    env = amp * (0.35 + 0.65 * np.abs(np.sin(2 * np.pi * k / 997.0)))
    v = env * np.sin(2 * np.pi * k / 61.0) + 0.3 * rng.standard_normal(n)
    return np.clip(v, -6.0, 6.0)


def run(slave, v, steps, t0=0.0):
    """v[0] as start value, then step k holds v[k] over steps[k]; returns x, u after init
    and after each step (len(v) + 1 samples; the last step repeats v[-1])."""
    s = slave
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


# ------------------------------------------------------------- packaging -----

def test_validate_fmu_reports_no_problem(act):
    assert validate_fmu(str(act)) == []


def test_fmu_contents(act):
    with zipfile.ZipFile(act) as zf:
        names = set(zf.namelist())
        xml = zf.read("modelDescription.xml").decode()
        doc = zf.read("documentation/index.html").decode()
    assert {"modelDescription.xml", f"binaries/linux64/{ACT}.so", "documentation/index.html",
            "sources/fmi2_glue_state.c", "sources/model.c", "sources/model.h", "sources/sensor.c"} <= names
    listed = {line.split('"')[1] for line in xml.splitlines() if "<File name=" in line}
    assert listed == {n[len("sources/"):] for n in names if n.startswith("sources/") and n.endswith(".c")}
    for word in ["Timing convention", "6.4 A", "sensorResolution", "noiseStd", "tau", "r[16]", "um/A"]:
        assert word in doc, word


def test_fmpy_simulate_command_line(act, tmp_path):
    out = tmp_path / "out.csv"
    proc = subprocess.run([sys.executable, "-m", "fmpy", "simulate", str(act), "--start-values", "v", "2.0",
                           "--output-file", str(out)], capture_output=True, text=True, cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert data["time"][-1] == pytest.approx(10.0)
    u_expected = aspifmu.hysteresis(aspifmu.paper_parameters(), [2.0])[0]
    assert np.all(data["u"] == u_expected)
    assert data["x"][0] == 0.0 and data["x"][-1] == pytest.approx(u_expected, rel=1e-12)


def test_committed_model_description_equals_generated(act):
    committed = (REPO / "fmu_src" / ACT / "modelDescription.xml").read_text(encoding="utf-8")
    with zipfile.ZipFile(act) as zf:
        generated = zf.read("modelDescription.xml").decode("utf-8")
    assert committed == generated, "fmu_src/AspiActuator/modelDescription.xml is stale: run python build.py --update-sources"


# value references are part of the public interface: importing tools bind to them
PINNED_VRS = {("Real", "v"): 0, ("Real", "x"): 10, ("Real", "u"): 11, ("Real", "p0"): 100,
              ("Real", "p[1]"): 101, ("Real", "p[16]"): 116, ("Real", "r[1]"): 201, ("Real", "r[16]"): 216,
              ("Real", "q[1]"): 301, ("Real", "q[8]"): 308, ("Real", "c[1]"): 401, ("Real", "c[8]"): 408,
              ("Real", "g1"): 500, ("Real", "g2"): 501, ("Real", "R1"): 502, ("Real", "tau"): 600,
              ("Real", "x0"): 601, ("Real", "sensorResolution"): 602, ("Real", "noiseStd"): 603,
              ("Integer", "nPlay"): 1, ("Integer", "nShift"): 2, ("Integer", "seed"): 3}


def test_value_references_do_not_drift(unzipdir):
    info = fmubuild.model_table(ACT)
    s = Slave(unzipdir, instantiate=False)
    xml = {(v.type, v.name): v for v in s.md.modelVariables}
    table = {(v.type, v.name): v for v in info.variables}
    assert set(xml) == set(table)
    for key, v in table.items():
        assert xml[key].valueReference == v.vr, key
        assert (xml[key].causality, xml[key].variability) == (v.causality, v.variability), key
        if v.causality in ("parameter", "input"):
            assert float(xml[key].start) == float(v.start), key
    for key, vr in PINNED_VRS.items():
        assert table[key].vr == vr, key
    names = [v.name for v in info.variables]
    assert [f"p[{i}]" for i in range(1, 17)] == [n for n in names if n.startswith("p[")]
    assert [f"c[{j}]" for j in range(1, 9)] == [n for n in names if n.startswith("c[")]
    units = {v.name: v.unit for v in info.variables}
    assert (units["v"], units["x"], units["u"], units["p0"], units["r[1]"], units["g1"], units["tau"]) == \
        ("A", "um", "um", "um/A", "A", "um/A2", "s")


def test_defaults_are_the_paper_model(unzipdir):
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
    s = Slave(unzipdir)
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    p = aspifmu.paper_parameters()
    assert s.get("p[8]") == p.p[7] and s.get("c[3]") == p.c[2] and s.get("R1") == p.R1
    s.free()


# ---------------------------------------------------------------- numerics -----

@pytest.mark.parametrize("h", [1e-5, 1e-4, 1e-3, 1e-2])
def test_hysteresis_and_exact_dynamics_fixed_steps(unzipdir, h):
    n = 3000
    v = reversing_input(n, seed=1)
    s = Slave(unzipdir).init(v=v[0], x0=1.8)
    x, u = run(s, v, np.full(n, h))
    s.free()
    x_ref, u_ref = reference(v, np.full(n, h), 1.8)
    assert np.sum(np.diff(np.sign(np.diff(v))) != 0) > 500  # many reversals
    np.testing.assert_allclose(u[1:], u_ref, rtol=0, atol=1e-12)
    assert u[0] == u_ref[0]
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-12)
    # the FMI filter convention equals the core's first_order_filter
    np.testing.assert_allclose(x[:-1], _core.filter_first_order(h, TAU, 1.8, u_ref), rtol=0, atol=1e-12)


def test_hysteresis_and_exact_dynamics_variable_steps(unzipdir):
    n = 3000
    v = reversing_input(n, seed=2)
    steps = 10 ** np.random.default_rng(3).uniform(-5, -2, n)
    s = Slave(unzipdir).init(v=v[0], x0=-0.5)
    x, u = run(s, v, steps)
    s.free()
    x_ref, u_ref = reference(v, steps, -0.5)
    np.testing.assert_allclose(u[1:], u_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-12)


def test_other_parameters_and_tau(unzipdir):
    p = aspifmu.AspiParameters(p0=0.5, p=[0.3, 0.2, 0.1], r=[0.5, 1.0, 2.0], q=[0.1, 0.05], c=[1.5, 0.7],
                               g1=0.01, g2=0.2, R1=0.4)
    n = 1500
    v = reversing_input(n, seed=4, amp=4.0)
    s = Slave(unzipdir).init(v=v[0], tau=0.02, x0=0.3, **aspifmu.start_values(p))
    x, u = run(s, v, np.full(n, 1e-3))
    s.free()
    x_ref, u_ref = reference(v, np.full(n, 1e-3), 0.3, tau=0.02, params=p)
    np.testing.assert_allclose(u[1:], u_ref, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x, x_ref, rtol=0, atol=1e-12)


def test_timing_after_initialization_and_in_initialization_mode(unzipdir):
    s = Slave(unzipdir)
    s.set(v=2.5, x0=1.25)
    s.fmu.setupExperiment(startTime=3.0)
    s.fmu.enterInitializationMode()
    u_expected = aspifmu.hysteresis(aspifmu.paper_parameters(), [2.5])[0]
    assert (s.get("x"), s.get("u")) == (1.25, u_expected)  # calculated initial outputs
    s.set(tau=-1.0)
    assert s.get("tau") == -1.0  # parameters are read without evaluating the model
    assert s.status("fmi2GetReal", s.c, (ctypes.c_uint * 1)(11), 1, (ctypes.c_double * 1)()) == fmi2Error
    assert "cannot compute initial values: tau = -1" in s.last_error()
    s.fmu.reset()
    s.set(v=2.5, x0=1.25)
    s.fmu.setupExperiment(startTime=3.0)
    s.fmu.enterInitializationMode()
    s.fmu.exitInitializationMode()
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


def test_sensor_quantisation_and_noise(unzipdir):
    n = 4000
    v = reversing_input(n, seed=5)
    steps = np.full(n, 1e-3)
    x_true, _ = reference(v, steps, 0.0)
    res = 0.03553
    s = Slave(unzipdir).init(v=v[0], sensorResolution=res)
    xq, _ = run(s, v, steps)
    s.free()
    np.testing.assert_allclose(xq / res, np.round(xq / res), rtol=0, atol=1e-9)
    assert np.max(np.abs(xq - x_true)) <= res / 2 * (1 + 1e-9)
    assert len(np.unique(xq)) > 50

    def noisy(seed, std=0.05, resolution=0.0):
        s = Slave(unzipdir).init(v=v[0], noiseStd=std, seed=seed, sensorResolution=resolution)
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


# ---------------------------------------------------------------- FMU state -----

def _stepper(s, v, t0, h):
    def go(k0, k1):
        out = []
        for k in range(k0, k1):
            s.fmu.setReal([s.vr("v")], [float(v[k])])
            s.fmu.doStep(t0 + k * h, h)
            out.append(tuple(s.fmu.getReal([s.vr("x"), s.vr("u")])))
        return out
    return go


def test_fmu_state_roundtrip_and_serialization_bit_identical(unzipdir):
    n, m, h = 600, 300, 1e-3
    v = reversing_input(n, seed=6)
    settings = dict(v=v[0], x0=0.7, noiseStd=0.02, sensorResolution=0.01, seed=42)
    s = Slave(unzipdir).init(**settings)
    go = _stepper(s, v, 0.0, h)
    go(0, m)
    state = s.fmu.getFMUstate()
    blob = s.fmu.serializeFMUstate(state)
    tail = go(m, n)  # the uninterrupted run
    s.fmu.setFMUstate(state)
    assert go(m, n) == tail  # bit-identical, noise stream included
    s.fmu.freeFMUstate(state)
    s.free()

    fresh = Slave(unzipdir, name="fresh")  # only instantiated, other start values
    st2 = fresh.fmu.deSerializeFMUstate(blob)
    fresh.fmu.setFMUstate(st2)
    assert _stepper(fresh, v, 0.0, h)(m, n) == tail
    assert fresh.fmu.serializeFMUstate(st2) == blob
    fresh.fmu.freeFMUstate(st2)
    fresh.free()


def test_get_fmu_state_reuses_the_given_state(unzipdir):
    s = Slave(unzipdir).init(v=1.0)
    st = s.fmu.getFMUstate()
    first = st.value
    s.fmu.setReal([s.vr("v")], [2.0])
    s.fmu.doStep(0.0, 0.1)
    x_after = s.get("x")
    s.fmu.fmi2GetFMUstate(s.c, ctypes.byref(st))  # overwrite in place
    assert st.value == first
    s.fmu.doStep(0.1, 0.1)
    s.fmu.setFMUstate(st)
    assert s.get("x") == x_after and s.fmu.getRealStatus(2) == pytest.approx(0.1)
    s.free()


def test_blob_layout_is_documented(unzipdir):
    s = Slave(unzipdir).init(v=1.0)
    blob = s.fmu.serializeFMUstate(s.fmu.getFMUstate())
    s.free()
    assert blob[:8] == b"ASPIFMUS"
    version, state_version, _model_hash, payload = struct.unpack_from("<IIQQ", blob, 8)
    assert (version, state_version) == (2, 2)
    assert len(blob) == 32 + payload + 8
    assert struct.unpack_from("<Q", blob, 32 + payload)[0] == fnv1a(blob[:32 + payload])


def test_corrupted_truncated_and_foreign_blobs_are_refused(fmus, run_child):
    run_child(r"""
        import struct
        s = H.Slave(FMUS["AspiActuator"]).init(v=1.5, noiseStd=0.01)
        s.fmu.doStep(0.0, 0.01)
        good = s.fmu.serializeFMUstate(s.fmu.getFMUstate())
        n = len(good)

        def refused(blob, size=None, expect=None):
            import ctypes
            from fmpy.fmi2 import fmi2FMUstate
            st = fmi2FMUstate()
            buf = ctypes.create_string_buffer(blob, size=max(len(blob), 1))
            status = s.status("fmi2DeSerializeFMUstate", s.c, buf, len(blob) if size is None else size,
                              ctypes.byref(st))
            assert status == H.fmi2Error, (status, len(blob))
            assert st.value is None
            if expect:
                assert expect in s.last_error(), s.last_error()

        for i in range(n):                       # a bit flip anywhere
            b = bytearray(good); b[i] ^= 1 << (i % 8); refused(bytes(b))
        for i in range(0, n, 7):                  # every byte replaced
            b = bytearray(good); b[i] = (b[i] + 0x5a) & 0xff; refused(bytes(b))
        for k in range(n):                        # truncated
            refused(good[:k])
        refused(good + b"\0", expect="size mismatch")          # oversized
        refused(good + good, expect="size mismatch")
        refused(b"\0" * n, expect="bad magic")

        def resealed(b):
            b = bytearray(b)
            b[-8:] = struct.pack("<Q", H.fnv1a(bytes(b[:-8])))
            return bytes(b)
        b = bytearray(good); b[8] = 7; refused(resealed(b), expect="format version")
        b = bytearray(good); b[12] = 9; refused(resealed(b), expect="state version")
        b = bytearray(good); b[16] ^= 1; refused(resealed(b), expect="another model")
        b = bytearray(good); struct.pack_into("<I", b, 32, 12345); refused(resealed(b), expect="inconsistent")

        c = H.Slave(FMUS["AspiController"]).init()
        foreign = c.fmu.serializeFMUstate(c.fmu.getFMUstate())
        refused(foreign, expect="another model")
        # a resealed blob of the right model and size is accepted, and the instance recovers
        st = s.fmu.deSerializeFMUstate(resealed(good))
        s.fmu.setFMUstate(st)
        s.fmu.doStep(0.01, 0.01)
    """, fmus)


# ------------------------------------------------------ illegal call sequences -----

PRELUDE = r"""
import ctypes, math
from fmpy.fmi2 import fmi2FMUstate, fmi2CallbackFunctions
s = H.Slave(FMUS["AspiActuator"])
fmu, c = s.fmu, s.c
def err(fname, *args, msg=None):
    st = s.status(fname, *args)
    assert st == H.fmi2Error, (fname, st)
    if msg is not None:
        assert msg in s.last_error(), (msg, s.messages)
def ok(fname, *args):
    st = s.status(fname, *args)
    assert st == H.fmi2OK, (fname, st, s.messages)
def init():
    fmu.setupExperiment(startTime=0.0); fmu.enterInitializationMode(); fmu.exitInitializationMode()
VR = ctypes.c_uint * 1
R = ctypes.c_double * 1
"""

ILLEGAL = {
    "doStep before initialization": "err('fmi2DoStep', c, 0.0, 0.1, 1, msg='fmi2DoStep: illegal call sequence')",
    "doStep in initialization mode":
        "fmu.enterInitializationMode(); err('fmi2DoStep', c, 0.0, 0.1, 1, msg='illegal call sequence')",
    "exit without enter": "err('fmi2ExitInitializationMode', c, msg='fmi2ExitInitializationMode: illegal call')",
    "enter twice": "fmu.enterInitializationMode(); err('fmi2EnterInitializationMode', c, msg='illegal call')",
    "setupExperiment after init": "init(); err('fmi2SetupExperiment', c, 0, 0.0, 0.0, 0, 0.0, msg='illegal call')",
    "get in Instantiated": "err('fmi2GetReal', c, VR(10), 1, R(), msg='fmi2GetReal: illegal call sequence')",
    "set fixed parameter after init":
        "init(); err('fmi2SetReal', c, VR(600), 1, R(0.2), "
        "msg='fmi2SetReal: variable tau (vr 600) is a fixed parameter and cannot be set after initialization')",
    "set integer parameter after init":
        "init(); err('fmi2SetInteger', c, VR(1), 1, (ctypes.c_int*1)(4), msg='nPlay (vr 1) is a fixed')",
    "setReal of an output": "err('fmi2SetReal', c, VR(10), 1, R(1.0), msg='variable x (vr 10) is an output')",
    "setReal unknown vr": "err('fmi2SetReal', c, VR(9999), 1, R(1.0), msg='unknown value reference 9999')",
    "getReal unknown vr": "init(); err('fmi2GetReal', c, VR(777), 1, R(), msg='unknown value reference 777')",
    "getInteger with a Real vr":
        "init(); err('fmi2GetInteger', c, VR(600), 1, (ctypes.c_int*1)(), msg='unknown value reference 600')",
    "getBoolean: no Boolean variables": "init(); err('fmi2GetBoolean', c, VR(0), 1, (ctypes.c_int*1)())",
    "strings": "init(); ok('fmi2GetString', c, None, 0, None); "
               "err('fmi2GetString', c, VR(0), 1, (ctypes.c_char_p*1)(), msg='no String variables')",
    "setString": "err('fmi2SetString', c, VR(0), 1, (ctypes.c_char_p*1)(b'x'))",
    "a refused set changes nothing":
        "err('fmi2SetReal', c, (ctypes.c_uint*2)(600, 10), 2, (ctypes.c_double*2)(0.5, 1.0)); "
        "fmu.reset(); init(); assert s.get('tau') == 0.1",
    "doStep at the wrong time": "init(); err('fmi2DoStep', c, 0.5, 0.1, 1, msg='differs from the FMU')",
    "doStep with negative step": "init(); err('fmi2DoStep', c, 0.0, -0.1, 1, msg='communicationStepSize = -0.1')",
    "doStep with zero step": "init(); err('fmi2DoStep', c, 0.0, 0.0, 1, msg='communicationStepSize')",
    "doStep with nan step": "init(); err('fmi2DoStep', c, 0.0, float('nan'), 1, msg='communicationStepSize')",
    "doStep with infinite time": "init(); err('fmi2DoStep', c, float('inf'), 0.1, 1, msg='differs')",
    "doStep with non-finite input keeps the state":
        "s.set(v=1.0); init(); fmu.doStep(0.0, 0.1); before = fmu.getReal([10, 11]); saved = fmu.getFMUstate()\n"
        "for bad in (float('nan'), float('inf'), -float('inf')):\n"
        "    fmu.setFMUstate(saved); s.set(v=bad)\n"
        "    err('fmi2DoStep', c, 0.1, 0.1, 1, msg='input v (vr 0)')\n"
        "    assert fmu.getReal([10, 11]) == before and fmu.getRealStatus(2) == 0.1\n"
        "fmu.setFMUstate(saved); s.set(v=1.0); fmu.doStep(0.1, 0.1)",
    "terminate twice": "init(); ok('fmi2Terminate', c); err('fmi2Terminate', c, msg='fmi2Terminate: illegal call')",
    "terminate before init": "err('fmi2Terminate', c, msg='illegal call sequence')",
    "doStep after terminate": "init(); fmu.terminate(); err('fmi2DoStep', c, 0.0, 0.1, 1, msg='illegal call')",
    "cancelStep": "init(); err('fmi2CancelStep', c, msg='fmi2CancelStep: illegal call sequence')",
    "input/output derivatives": "init(); err('fmi2SetRealInputDerivatives', c, VR(0), 1, (ctypes.c_int*1)(1), R(1.0)); "
                                "fmu.reset(); init(); "
                                "err('fmi2GetRealOutputDerivatives', c, VR(10), 1, (ctypes.c_int*1)(1), R())",
    "directional derivative": "init(); err('fmi2GetDirectionalDerivative', c, VR(10), 1, VR(0), 1, R(1.0), R())",
    "unknown log category": "err('fmi2SetDebugLogging', c, 1, 1, (ctypes.c_char_p*1)(b'logNonsense'), msg='logNonsense')",
    "error state then reset recovers":
        "err('fmi2DoStep', c, 0.0, 0.1, 1); err('fmi2EnterInitializationMode', c, msg='state Error'); "
        "ok('fmi2Reset', c); init(); fmu.doStep(0.0, 0.1)",
    "free state twice and use after free":
        "init(); st = fmu.getFMUstate(); stale = fmi2FMUstate(st.value)\n"
        "ok('fmi2FreeFMUstate', c, ctypes.byref(st)); assert st.value is None\n"
        "ok('fmi2FreeFMUstate', c, ctypes.byref(st))  # NULL: nothing to free\n"
        "err('fmi2FreeFMUstate', c, ctypes.byref(stale), msg='already freed')\n"
        "err('fmi2SetFMUstate', c, stale, msg='not an FMU state of this instance')\n"
        "err('fmi2SetFMUstate', c, None, msg='FMUstate is NULL')\n"
        "err('fmi2SerializedFMUstateSize', c, stale, ctypes.byref(ctypes.c_size_t()))\n"
        "err('fmi2SerializeFMUstate', c, stale, ctypes.create_string_buffer(4096), 4096)",
    "state of another instance":
        "init(); other = H.Slave(FMUS['AspiActuator'], name='other'); ost = other.fmu.getFMUstate()\n"
        "err('fmi2SetFMUstate', c, ost, msg='not an FMU state of this instance')",
    "serialize into a short buffer":
        "init(); st = fmu.getFMUstate(); n = ctypes.c_size_t(); fmu.fmi2SerializedFMUstateSize(c, st, ctypes.byref(n))\n"
        "err('fmi2SerializeFMUstate', c, st, ctypes.create_string_buffer(n.value - 1), n.value - 1, msg='too small')",
    "NULL arrays and pointers":
        "init()\n"
        "err('fmi2GetReal', c, None, 1, None, msg='NULL')\n"
        "fmu.reset(); init(); err('fmi2SetReal', c, VR(0), 1, None, msg='NULL')\n"
        "fmu.reset(); init(); err('fmi2GetFMUstate', c, None, msg='FMUstate is NULL')\n"
        "fmu.reset(); init(); err('fmi2FreeFMUstate', c, None)\n"
        "fmu.reset(); init(); st = fmu.getFMUstate(); err('fmi2SerializedFMUstateSize', c, st, None)\n"
        "err('fmi2SerializeFMUstate', c, st, None, 1000)\n"
        "err('fmi2DeSerializeFMUstate', c, None, 100, ctypes.byref(fmi2FMUstate()))\n"
        "err('fmi2DeSerializeFMUstate', c, ctypes.create_string_buffer(100), 100, None)\n"
        "fmu.reset(); init(); err('fmi2GetStatus', c, 0, None); fmu.reset(); init(); err('fmi2GetRealStatus', c, 2, None)\n"
        "fmu.reset(); err('fmi2SetDebugLogging', c, 1, 2, None)\n"
        "ok('fmi2GetReal', c, None, 0, None); ok('fmi2Reset', c)  # nvr = 0 needs no arrays",
    "NULL instance everywhere":
        "for fname, args in [('fmi2DoStep', (0.0, 0.1, 1)), ('fmi2GetReal', (VR(0), 1, R())),\n"
        "        ('fmi2SetReal', (VR(0), 1, R(1.0))), ('fmi2Terminate', ()), ('fmi2Reset', ()),\n"
        "        ('fmi2EnterInitializationMode', ()), ('fmi2ExitInitializationMode', ()),\n"
        "        ('fmi2SetupExperiment', (0, 0.0, 0.0, 0, 0.0)), ('fmi2GetFMUstate', (ctypes.byref(fmi2FMUstate()),)),\n"
        "        ('fmi2SetFMUstate', (None,)), ('fmi2CancelStep', ()), ('fmi2GetRealStatus', (2, ctypes.byref(ctypes.c_double()))),\n"
        "        ('fmi2SetDebugLogging', (1, 0, None))]:\n"
        "    assert s.status(fname, None, *args) == H.fmi2Error, fname\n"
        "fmu.fmi2FreeInstance(None)",
    "free instance twice": "init(); fmu.fmi2FreeInstance(c); fmu.fmi2FreeInstance(c)",
    "instantiate: wrong GUID, type, callbacks, name":
        "lib = fmu.dll; f = lib.fmi2Instantiate; f.restype = ctypes.c_void_p\n"
        "f.argtypes = [ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_void_p, ctypes.c_int, ctypes.c_int]\n"
        "cb = ctypes.addressof(s.callbacks); guid = s.md.guid.encode()\n"
        "assert f(b'a', 1, b'{00000000-0000-0000-0000-000000000000}', None, cb, 0, 0) is None\n"
        "assert 'GUID mismatch' in s.last_error()\n"
        "assert f(b'a', 0, guid, None, cb, 0, 0) is None and 'only fmi2CoSimulation' in s.last_error()\n"
        "assert f(b'a', 1, None, None, cb, 0, 0) is None\n"
        "assert f(None, 1, guid, None, cb, 0, 0) is None and f(b'', 1, guid, None, cb, 0, 0) is None\n"
        "assert f(b'a', 1, guid, None, None, 0, 0) is None\n"
        "nocb = fmi2CallbackFunctions(); nocb.logger = s.callbacks.logger\n"
        "assert f(b'a', 1, guid, None, ctypes.addressof(nocb), 0, 0) is None and 'allocateMemory' in s.last_error()\n"
        "good = f(b'a', 1, guid, None, cb, 0, 0); assert good; lib.fmi2FreeInstance(ctypes.c_void_p(good))",
}


@pytest.mark.parametrize("case", sorted(ILLEGAL))
def test_illegal_call_sequences_return_error_without_crash(fmus, run_child, case):
    run_child(PRELUDE + ILLEGAL[case] + "\n", fmus)


def test_random_call_sequences_never_crash(fmus, run_child):
    """A seeded fuzz of the whole API: random calls and arguments (unknown vrs, non-finite
    values, wrong times, stale and mutated states) in random order, recovering from the
    Error state by fmi2Reset or fmi2SetFMUstate most of the time so that every state is
    visited. Every call returns a defined status, every fmi2Error is explained by a log
    message, nothing crashes, and many steps succeed."""
    out = run_child(r"""
        import ctypes, random
        from fmpy.fmi2 import fmi2FMUstate
        rnd = random.Random(12345)
        s = H.Slave(FMUS["AspiActuator"])
        fmu, c = s.fmu, s.c
        reals = [0] * 8 + [10, 11, 100, 101, 116, 201, 216, 301, 401, 500, 502, 600, 601, 602, 603, 9, 117, 99999]
        ints = [1, 2, 3, 0, 4, 100]
        values = [0.0, 1.0, -1.0, 2.5, 5.0, -6.0, 0.1, 1e-12, 1e300, float("nan"), float("inf")]
        live, stale, blobs, count = [], [], [], {}
        t = [0.0]

        def call(fname, *args):
            n = len(s.messages)
            st = s.status(fname, *args)
            assert st in (H.fmi2OK, H.fmi2Warning, H.fmi2Discard, H.fmi2Error), (fname, st)
            if st == H.fmi2Error:
                assert len(s.messages) > n and s.messages[-1][0] == H.fmi2Error, fname
            count[(fname, st)] = count.get((fname, st), 0) + 1
            return st

        def sync_time():
            rt = ctypes.c_double()
            if call("fmi2GetRealStatus", c, 2, ctypes.byref(rt)) == H.fmi2OK:
                t[0] = rt.value

        def recover():
            if live and rnd.random() < 0.5:
                if call("fmi2SetFMUstate", c, rnd.choice(live)) == H.fmi2OK:
                    sync_time()
                return
            call("fmi2Reset", c)
            if rnd.random() < 0.8:
                call("fmi2SetupExperiment", c, 0, 0.0, 0.0, 0, 0.0)
                call("fmi2EnterInitializationMode", c)
                if call("fmi2ExitInitializationMode", c) == H.fmi2OK:
                    t[0] = 0.0

        for i in range(5000):
            op = rnd.choice([0, 1, 2, 3, 3, 3, 3, 5, 5, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14])
            st = None
            if op == 0: st = call("fmi2SetupExperiment", c, 0, 0.0, rnd.choice([0.0, 1.0, float("nan")]), 0, 0.0)
            elif op == 1: st = call("fmi2EnterInitializationMode", c)
            elif op == 2:
                st = call("fmi2ExitInitializationMode", c)
                if st == H.fmi2OK: sync_time()
            elif op == 3:
                h = rnd.choice([1e-3, 1e-3, 1e-2, 1e-5, 0.0, -1e-3, float("nan")])
                tt = t[0] if rnd.random() < 0.9 else t[0] + rnd.choice([0.5, -0.5, float("nan")])
                st = call("fmi2DoStep", c, tt, h, 1)
                if st in (H.fmi2OK, H.fmi2Warning): t[0] = tt + h
            elif op == 5:
                k = rnd.randrange(1, 4)
                vr = (ctypes.c_uint * k)(*[rnd.choice(reals) for _ in range(k)])
                st = call("fmi2SetReal", c, vr, k, (ctypes.c_double * k)(*[rnd.choice(values) for _ in range(k)]))
            elif op == 6:
                st = call("fmi2SetInteger", c, (ctypes.c_uint * 1)(rnd.choice(ints)), 1,
                          (ctypes.c_int * 1)(rnd.choice([0, 1, 3, 8, 17, -1, 2**31 - 1])))
            elif op == 7:
                k = rnd.randrange(1, 4)
                vr = (ctypes.c_uint * k)(*[rnd.choice(reals) for _ in range(k)])
                st = call("fmi2GetReal", c, vr, k, (ctypes.c_double * k)())
            elif op == 8: st = call("fmi2Terminate", c)
            elif op == 9 and rnd.random() < 0.3: recover()
            elif op == 10:
                fs = fmi2FMUstate()
                st = call("fmi2GetFMUstate", c, ctypes.byref(fs))
                if st == H.fmi2OK: live.append(fs)
            elif op == 11 and (live or stale):
                st = call("fmi2SetFMUstate", c, rnd.choice(live + stale))
                if st == H.fmi2OK: sync_time()
            elif op == 12 and live:
                fs = live.pop(rnd.randrange(len(live)))
                stale.append(fmi2FMUstate(fs.value))
                st = call("fmi2FreeFMUstate", c, ctypes.byref(fs))
            elif op == 13 and (live or stale):
                fs, n = rnd.choice(live + stale), ctypes.c_size_t()
                st = call("fmi2SerializedFMUstateSize", c, fs, ctypes.byref(n))
                if st == H.fmi2OK:
                    buf = ctypes.create_string_buffer(n.value)
                    st = call("fmi2SerializeFMUstate", c, fs, buf, n.value)
                    if st == H.fmi2OK: blobs.append(buf.raw)
            elif op == 14 and blobs:
                b = bytearray(rnd.choice(blobs))
                if rnd.random() < 0.5: b[rnd.randrange(len(b))] ^= 1 << rnd.randrange(8)
                if rnd.random() < 0.2: b = b[:rnd.randrange(len(b) + 1)]
                fs = fmi2FMUstate()
                buf = ctypes.create_string_buffer(bytes(b), size=max(len(b), 1))
                st = call("fmi2DeSerializeFMUstate", c, buf, len(b), ctypes.byref(fs))
                if st == H.fmi2OK: live.append(fs)
            if st == H.fmi2Error and rnd.random() < 0.9:
                recover()
        fmu.fmi2FreeInstance(c)
        print(count.get(("fmi2DoStep", H.fmi2OK), 0), count.get(("fmi2DeSerializeFMUstate", H.fmi2OK), 0),
              count.get(("fmi2SetFMUstate", H.fmi2OK), 0))
    """, fmus)
    steps, deserialized, restored = map(int, out.split())
    assert steps > 300 and deserialized > 10 and restored > 50, out


def test_status_functions(unzipdir):
    s = Slave(unzipdir).init()
    s.fmu.doStep(0.0, 0.25)
    assert s.fmu.getStatus(0) == fmi2OK  # fmi2DoStepStatus: the last (synchronous) step
    assert s.status("fmi2GetStringStatus", s.c, 1, ctypes.byref(ctypes.c_char_p())) == 2  # Discard
    assert s.status("fmi2GetIntegerStatus", s.c, 0, ctypes.byref(ctypes.c_int())) == 2
    assert s.fmu.getRealStatus(2) == 0.25
    s.fmu.terminate()
    assert s.fmu.getRealStatus(2) == 0.25
    s.free()


# ------------------------------------------------------------ invalid parameters -----

INVALID = [
    ("p0", 0.0), ("p0", -1.0), ("p0", float("nan")), ("p[3]", -0.1), ("p[2]", float("inf")),
    ("r[3]", -1.0), ("r[4]", 1.0), ("r[1]", float("nan")), ("q[2]", -1.0), ("q[1]", float("nan")),
    ("c[1]", 0.0), ("c[2]", -1.0), ("c[3]", float("inf")), ("nPlay", 17), ("nPlay", -1), ("nShift", 9),
    ("nShift", -2), ("g1", -0.01), ("g1", float("nan")), ("g2", -1.0), ("R1", 0.0), ("R1", -5.0),
    ("R1", float("inf")), ("tau", 0.0), ("tau", -0.1), ("tau", float("nan")), ("tau", float("inf")),
    ("x0", float("nan")), ("sensorResolution", -0.01), ("sensorResolution", float("inf")),
    ("noiseStd", -1.0), ("noiseStd", float("nan")), ("v", float("nan")),
]


@pytest.mark.parametrize("name,value", INVALID, ids=[f"{n}={v}" for n, v in INVALID])
def test_invalid_parameter_refused_with_its_name(unzipdir, name, value):
    s = Slave(unzipdir)
    s.set(**{name: value})
    s.fmu.setupExperiment(startTime=0.0)
    s.fmu.enterInitializationMode()
    assert s.status("fmi2ExitInitializationMode", s.c) == fmi2Error
    msg = s.last_error()
    assert msg.startswith(f"fmi2ExitInitializationMode: {name} = "), msg
    # fixing it after a reset works
    s.fmu.reset()
    s.init()
    s.free()


def test_unused_entries_beyond_n_are_ignored(unzipdir):
    s = Slave(unzipdir).init(**{"r[9]": -1.0, "p[12]": float("nan"), "c[5]": 0.0})
    s.fmu.doStep(0.0, 0.1)
    s.free()


def test_outputs_are_never_non_finite(unzipdir):
    # a quantisation step far below the resolution of x as a double leaves x as it is
    # (res * round(x / res) overflowed to inf once x / res exceeded DBL_MAX)
    s = Slave(unzipdir).init(x0=1.0, sensorResolution=1e-320)
    assert s.get("x") == 1.0
    s.fmu.doStep(0.0, 1e-3)
    decay, gain = math.exp(-1e-3 / TAU), -math.expm1(-1e-3 / TAU)
    assert s.get("x") == pytest.approx(decay * 1.0 + gain * s.get("u"), rel=1e-15)
    s.free()
    # a start value beyond the input range (where Pi[v] could overflow) is refused at
    # initialization, naming the input
    for when in ("exit", "get"):
        s = Slave(unzipdir)
        s.set(v=1e308)
        s.fmu.setupExperiment(startTime=0.0)
        s.fmu.enterInitializationMode()
        if when == "get":  # the calculated initial value in InitializationMode
            assert s.status("fmi2GetReal", s.c, (ctypes.c_uint * 1)(11), 1, (ctypes.c_double * 1)()) == fmi2Error
        else:
            assert s.status("fmi2ExitInitializationMode", s.c) == fmi2Error
        assert "v = 1e+308: the input must be finite and within +-1e+12 A" in s.last_error(), s.messages
        s.fmu.reset()
        s.init(v=5.0)
        assert math.isfinite(s.get("u"))
        s.free()


# ------------------------------------------------------------------- logging -----

def test_logging_categories_are_honoured(unzipdir):
    quiet = Slave(unzipdir)
    quiet.init()
    assert quiet.messages == []
    assert quiet.status("fmi2DoStep", quiet.c, 5.0, 0.1, 1) == fmi2Error
    assert [cat for _s, cat, _m in quiet.messages] == ["logStatusError"]  # errors always
    quiet.free()

    loud = Slave(unzipdir, logging_on=True)
    loud.init()
    assert any(cat == "logEvents" and "initialized" in m for _s, cat, m in loud.messages)
    loud.free()

    some = Slave(unzipdir)
    some.fmu.setDebugLogging(True, ["logStatusWarning"])
    some.init()
    assert some.messages == []
    some.fmu.setDebugLogging(True, ["logAll"])
    some.fmu.reset()
    some.init()
    assert any(cat == "logEvents" for _s, cat, _m in some.messages)
    some.fmu.setDebugLogging(False, [])
    n = len(some.messages)
    some.fmu.reset()
    some.init()
    assert len(some.messages) == n
    some.free()


# ------------------------------------------------------------ independence -----

def _solo(unzipdir, settings, v, h, name="solo"):
    s = Slave(unzipdir, name=name).init(v=v[0], **settings)
    x, u = run(s, v, np.full(len(v), h))
    s.free()
    return x, u


CASES = [dict(x0=0.0), dict(x0=1.0, noiseStd=0.03, seed=5), dict(tau=0.01, sensorResolution=0.02),
         dict(x0=-2.0, noiseStd=0.1, seed=9, tau=0.5)]


def test_two_instances_in_one_process_are_independent(unzipdir):
    n, h = 800, 1e-3
    v1, v2 = reversing_input(n, seed=10), reversing_input(n, seed=11)
    a = Slave(unzipdir, name="a").init(v=v1[0], **CASES[1])
    b = Slave(unzipdir, name="b").init(v=v2[0], **CASES[3])
    xa, xb = [], []
    for k in range(n):  # interleaved
        a.fmu.setReal([0], [v1[k]])
        b.fmu.setReal([0], [v2[k]])
        a.fmu.doStep(k * h, h)
        b.fmu.doStep(k * h, h)
        xa.append(a.fmu.getReal([10, 11]))
        xb.append(b.fmu.getReal([10, 11]))
    a.free(), b.free()
    sa, sb = _solo(unzipdir, CASES[1], v1, h), _solo(unzipdir, CASES[3], v2, h)
    assert np.array_equal(np.array(xa), np.column_stack(sa)[1:])
    assert np.array_equal(np.array(xb), np.column_stack(sb)[1:])


def test_instances_in_parallel_threads_match_solo_runs(unzipdir):
    n, h = 1500, 1e-3
    inputs = [reversing_input(n, seed=20 + i) for i in range(len(CASES))]
    solo = [_solo(unzipdir, CASES[i], inputs[i], h) for i in range(len(CASES))]
    slaves = [Slave(unzipdir, name=f"t{i}").init(v=inputs[i][0], **CASES[i]) for i in range(len(CASES))]
    results = [None] * len(CASES)
    errors = []
    barrier = threading.Barrier(len(CASES))

    def work(i):
        try:
            barrier.wait()
            results[i] = run(slaves[i], inputs[i], np.full(n, h))
        except Exception as exc:  # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(len(CASES))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for sl in slaves:
        sl.free()
    assert not errors
    for i in range(len(CASES)):
        assert np.array_equal(results[i][0], solo[i][0]) and np.array_equal(results[i][1], solo[i][1])


# ------------------------------------------------------ rebuild from sources/ -----

def test_fmpy_compile_from_sources_is_bit_identical(act, tmp_path, run_child):
    rebuilt = rebuild_from_sources(act, tmp_path)
    # load and run both in a child (a broken rebuild must not crash pytest), compare bitwise
    run_child(r"""
        import numpy as np
        def go(path):
            s = H.Slave(path).init(v=0.5, x0=0.2, noiseStd=0.01, sensorResolution=0.001, seed=3)
            k = np.arange(2000)
            v = 5.0 * np.sin(2 * np.pi * k / 53.0) * np.cos(2 * np.pi * k / 700.0)
            out, t = [], 0.0
            for i in range(len(v)):
                h = 1e-4 * (1 + i % 7)
                s.fmu.setReal([0], [v[i]]); s.fmu.doStep(t, h); t += h
                out.append(s.fmu.getReal([10, 11]))
            return np.array(out)
        a, b = go(FMUS["original"]), go(FMUS["rebuilt"])
        assert np.array_equal(a, b), np.max(np.abs(a - b))
    """, {"original": act, "rebuilt": rebuilt})


# ---------------------------------------------------------------- the build -----

def test_build_skips_unchanged_and_rebuilds_on_force(tmp_path):
    out = tmp_path / "fmus"
    first = fmubuild.build_fmus(out, ids=[ACT], update_sources=False)[ACT]
    mtime = first.stat().st_mtime_ns
    again = fmubuild.build_fmus(out, ids=[ACT], update_sources=False)[ACT]
    assert again == first and again.stat().st_mtime_ns == mtime
    os.utime(first, ns=(0, 0))
    forced = fmubuild.build_fmus(out, ids=[ACT], force=True, update_sources=False)[ACT]
    assert forced.stat().st_mtime_ns != 0
    assert ACT in fmubuild.model_ids()


def test_build_reports_compiler_errors_and_unknown_models(tmp_path, monkeypatch):
    src = tmp_path / "fmu_src"
    shutil.copytree(REPO / "fmu_src" / "sources", src / "sources")
    (src / "Broken").mkdir()
    (src / "Broken" / "model.c").write_text("int broken(void) { return undefined_name; }\n")
    monkeypatch.setenv("ASPIFMU_FMU_SRC", str(src))
    with pytest.raises(RuntimeError, match="(?s)compiling Broken failed.*undefined_name"):
        fmubuild.build_fmus(tmp_path / "out", ids=["Broken"])
    with pytest.raises(RuntimeError, match="no model 'Nope'"):
        fmubuild.build_fmus(tmp_path / "out", ids=["Nope"])
