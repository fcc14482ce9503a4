"""AspiActuator FMU and the shared FMI 2.0 glue (issue 3), driven through fmpy.

References come from the C core through aspifmu (hysteresis, first-order filter), never
from a Python re-implementation. Crash-prone call sequences run in child processes
(fmu_harness.run_child), so a segfault or abort fails the test instead of pytest."""
import ctypes
import math
import os
import shutil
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
from fmu_harness import Slave, fmi2Error, rebuild_from_sources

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


# The shared glue (call sequences, FMU states and blobs, random call sequences, status
# functions, logging, every parameter's refusal) is tested once for every FMU in tests/fmu/.

# ---------------------------------------------------------------- outputs -----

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
