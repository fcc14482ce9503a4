"""The co-simulation master (aspifmu.cosim) against closed-form results, its ordering rule,
its determinism, rollback on fmi2Discard and its error paths, with the project's FMUs."""
import math
import os
from pathlib import Path

import numpy as np
import pytest
from aspifmu import cosim
from aspifmu.cosim import FMUError, System, open_instances, simulate
from aspifmu.cosim.ordering import order_nodes
from scipy.linalg import expm

P0, TAU = 0.8, 0.05
LINEAR = {"nPlay": 0, "nShift": 0, "g1": 0.0, "g2": 0.0, "p0": P0, "tau": TAU}


def linear_loop(fmus, xa=1.0, xb=-0.5, add_b_first=False):
    """Two AspiActuators made linear (u = p0 v): A.x -> B.v, B.x -> A.v."""
    s = System()
    items = [("A", xa), ("B", xb)]
    for name, x0 in (items[::-1] if add_b_first else items):
        s.add(name, fmus["AspiActuator"], start_values=dict(LINEAR, x0=x0))
    s.connect("A.x", "B.v")
    s.connect("B.x", "A.v")
    return s


def closed_form(h, n, jacobi, xa=1.0, xb=-0.5):
    a = math.exp(-h / TAU)
    b = (1 - a) * P0
    # A steps first with v = xB(t_k); Gauss-Seidel: B then reads xA(t_k+1)
    M = np.array([[a, b], [b, a]]) if jacobi else np.array([[a, b], [a * b, a + b * b]])
    x = np.array([xa, xb])
    out = [x]
    for _ in range(n):
        x = M @ x
        out.append(x)
    return np.array(out)


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_linear_loop_matches_closed_form(fmus, algorithm):
    h, n = 1e-3, 400
    with linear_loop(fmus) as s:
        assert s.order() == ["A", "B"]
        r = simulate(s, n * h, h, algorithm=algorithm,
                     outputs=["A.x", "B.x", "A.u", "B.u", "A.v", "B.v"])
    ref = closed_form(h, n, algorithm == "jacobi")
    assert np.allclose(r["time"], h * np.arange(n + 1), rtol=0, atol=1e-15)
    assert np.max(np.abs(r["A.x"] - ref[:, 0])) < 1e-12
    assert np.max(np.abs(r["B.x"] - ref[:, 1])) < 1e-12
    # row k+1 holds the input held over [t_k, t_k+1) and u = p0 v of the same row
    assert np.max(np.abs(r["A.v"][1:] - ref[:-1, 1])) < 1e-12
    assert np.max(np.abs(r["A.u"] - P0 * r["A.v"])) < 1e-12
    assert np.max(np.abs(r["B.u"] - P0 * r["B.v"])) < 1e-12
    assert open_instances() == 0


def test_explicit_order_is_used(fmus):
    h, n = 1e-3, 100
    with linear_loop(fmus) as s:
        st = {}
        r = simulate(s, n * h, h, order=["B", "A"], stats=st)
    assert st["order"] == ["B", "A"]
    ref = closed_form(h, n, False, xa=-0.5, xb=1.0)  # the roles of A and B swap
    assert np.max(np.abs(r["B.x"] - ref[:, 0])) < 1e-12
    assert np.max(np.abs(r["A.x"] - ref[:, 1])) < 1e-12


def test_gauss_seidel_and_jacobi_agree_to_order_h_and_converge(fmus):
    T = 0.2
    # continuous limit of the loop: tau x' = -x + p0 K x, K swaps the two components
    A = (np.array([[0.0, P0], [P0, 0.0]]) - np.eye(2)) / TAU
    exact = expm(A * T) @ np.array([1.0, -0.5])
    diffs, errs = [], []
    for h in (4e-3, 2e-3, 1e-3, 5e-4):
        with linear_loop(fmus) as s:
            gs = simulate(s, T, h, outputs=["A.x", "B.x"])
            ja = simulate(s, T, h, algorithm="jacobi", outputs=["A.x", "B.x"])
        d = max(np.max(np.abs(gs[c] - ja[c])) for c in ("A.x", "B.x"))
        diffs.append(d)
        errs.append(max(abs(gs["A.x"][-1] - exact[0]), abs(ja["B.x"][-1] - exact[1])))
    ratios = np.array(diffs[:-1]) / np.array(diffs[1:])
    assert np.all((ratios > 1.8) & (ratios < 2.2)), ratios   # O(h): halves with h
    assert diffs[-1] < 0.02
    err_ratios = np.array(errs[:-1]) / np.array(errs[1:])
    assert np.all(err_ratios > 1.7), err_ratios              # both converge to the ODE


def closed_loop_system(fmus, plant_first=False):
    s = System()
    ctrl = ("controller", fmus["AspiController"], {"mode": 1, "x": 1.8})
    plant = ("plant", fmus["AspiActuator"],
             {"x0": 1.8, "sensorResolution": 0.03553, "noiseStd": 0.01, "seed": 7})
    for name, path, start in ([plant, ctrl] if plant_first else [ctrl, plant]):
        s.add(name, path, start_values=start)
    s.connect("plant.x", "controller.x")
    s.connect("controller.v", "plant.v")
    s.set_input("controller.xd", lambda t: 5 * math.sin(t))
    s.set_input("controller.dxd", lambda t: 5 * math.cos(t))
    return s


@pytest.mark.parametrize("plant_first", [False, True])
def test_controller_goes_first_in_the_loop(fmus, plant_first):
    with closed_loop_system(fmus, plant_first) as s:
        assert s.order() == ["controller", "plant"]
        r = simulate(s, 0.5, 1e-3, outputs=["plant.x", "plant.v", "controller.v",
                                            "controller.e", "controller.xd"])
    # the plant holds over [t_k, t_k+1) the command the controller computed from x(t_k)
    assert np.array_equal(r["plant.v"][1:], r["controller.v"][1:])
    assert np.max(np.abs(r["controller.e"][1:] - (r["plant.x"][:-1] - 5 * np.sin(r["time"][:-1])))) < 1e-12


def test_results_are_bit_identical_run_after_run(fmus):
    runs = []
    for _ in range(2):
        with closed_loop_system(fmus) as s:
            runs.append(simulate(s, 2.0, 1e-3))
    assert runs[0].dtype == runs[1].dtype
    assert runs[0].tobytes() == runs[1].tobytes()
    assert runs[0]["plant.x"].std() > 0.1  # it did something


@pytest.mark.slow
def test_runs_sharing_the_extracted_fmus_are_isolated(fmus, tmp_path):
    """The process keeps each FMU extracted and its library loaded (cosim.fmu.extracted):
    a run after others with other parameters, noise and a failure is bit-identical to the
    same run in a fresh process, and a changed file is extracted anew."""
    import shutil
    import subprocess
    import sys

    from aspifmu.cosim.fmu import extracted

    def run():
        with closed_loop_system(fmus) as s:
            return simulate(s, 1.0, 1e-3)

    first = run()
    with closed_loop_system(fmus) as s:  # another run in between, which fails at its end
        s.set_start("plant.tau", 0.01)
        s.set_start("plant.noiseStd", 0.3)
        simulate(s, 0.5, 1e-3)
        s.set_start("controller.tauModel", -1.0)
        with pytest.raises(FMUError):
            simulate(s, 0.5, 1e-3)
    assert extracted(fmus["AspiActuator"]) is extracted(fmus["AspiActuator"])
    again = run()
    assert again.tobytes() == first.tobytes()
    out = tmp_path / "fresh.npy"
    code = ("import numpy as np, sys; sys.path[:0] = [sys.argv[1]]; import test_cosim as t; "
            "from aspifmu.cosim import simulate; fmus = eval(sys.argv[2]); "
            "s = t.closed_loop_system(fmus); np.save(sys.argv[3], simulate(s, 1.0, 1e-3))")
    proc = subprocess.run([sys.executable, "-c", code, str(Path(__file__).parent),
                           repr({k: str(v) for k, v in fmus.items()}), str(out)],
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert np.load(out).tobytes() == first.tobytes()
    # a file replaced at the same path is read again
    copy = tmp_path / "A.fmu"
    shutil.copy(fmus["AspiActuator"], copy)
    old = extracted(copy)
    shutil.copy(fmus["AspiController"], copy)
    os.utime(copy, ns=(1, 1))
    assert extracted(copy) is not old and extracted(copy).identifier == "AspiController"


def test_external_input_kinds(fmus):
    h, n = 0.01, 50
    t = h * np.arange(n + 1)
    table = np.array([[0.0, 0.0], [0.2, 1.0], [0.4, -1.0]])
    cases = {
        "callable": (lambda tt: math.sin(3 * tt), np.sin(3 * t)),
        "sampled": (np.cos(t), np.cos(t)),
        "table": (table, np.interp(t, table[:, 0], table[:, 1])),
        "scalar": (0.7, np.full(n + 1, 0.7)),
    }
    for label, (spec, expected) in cases.items():
        with System() as s:
            s.add("p", fmus["AspiActuator"], start_values=LINEAR)
            s.set_input("p.v", spec)
            r = simulate(s, n * h, h, outputs=["p.v", "p.u"])
        # row k+1 reports the value held over [t_k, t_k+1), i.e. the input at t_k
        assert np.max(np.abs(r["p.v"][1:] - expected[:-1])) < 1e-15, label
        assert r["p.v"][0] == expected[0], label
    with System() as s:
        s.add("p", fmus["AspiActuator"])
        s.set_input("p.v", np.zeros(7))
        with pytest.raises(ValueError, match="one value per communication point"):
            simulate(s, n * h, h)


def discard_once_at(t_discard):
    """An intercept of fmi2DoStep that really performs the step, then reports fmi2Discard
    the first time the step starts at t_discard: the instance's state has moved, so only a
    rollback with fmi2SetFMUstate can give the right result."""
    def intercept(do_step):
        seen = []

        def step(component, t, h, flag):
            status = do_step(component, t, h, flag)
            if status == 0 and abs(t - t_discard) < 1e-12 and not seen:
                seen.append(t)
                return 2
            return status
        return step
    return intercept


def chain(fmus, intercept=None):
    """External v -> A (u = p0 v) -> A.u -> B.v: A.u is constant over a macro step, so a
    macro step redone as two half steps gives the same result to rounding."""
    s = System()
    s.add("A", fmus["AspiActuator"], start_values=dict(LINEAR, x0=0.3), intercept=intercept)
    s.add("B", fmus["AspiActuator"], start_values=dict(LINEAR, x0=-0.2, tau=0.02))
    s.connect("A.u", "B.v")
    s.set_input("A.v", lambda t: math.sin(15 * t))
    return s


def test_rollback_on_discard_equals_an_undisturbed_run(fmus):
    with chain(fmus) as s:
        ref = simulate(s, 0.2, 1e-3, rollback=True)
    st = {}
    with chain(fmus, discard_once_at(0.05)) as s:
        r = simulate(s, 0.2, 1e-3, rollback=True, stats=st)
    assert st["retries"] == 1 and st["substeps"] == 2
    assert set(st["log"]) == {"A", "B"}
    for name in ref.dtype.names:
        assert np.max(np.abs(r[name] - ref[name])) < 1e-12, name
    # without the rollback the same FMU behaviour is an error naming the way out
    with chain(fmus, discard_once_at(0.05)) as s:
        with pytest.raises(FMUError, match=r"instance 'A': fmi2DoStep at t = 0.05 returned "
                                           r"fmi2Discard.*rollback=True"):
            simulate(s, 0.2, 1e-3)
    assert open_instances() == 0


def test_rollback_gives_up_after_max_retries(fmus):
    def always(do_step):
        return lambda c, t, h, f: 2
    with chain(fmus, always) as s:
        with pytest.raises(FMUError, match="after 3 halvings"):
            simulate(s, 0.01, 1e-3, rollback=True, max_retries=3)
    assert open_instances() == 0


def test_configuration_errors_name_the_cause(fmus):
    s = System()
    s.add("plant", fmus["AspiActuator"])
    s.add("controller", fmus["AspiController"])
    with pytest.raises(ValueError, match="unknown instance 'ctrl'"):
        s.connect("ctrl.v", "plant.v")
    with pytest.raises(ValueError, match=r"unknown variable 'plant.xx'.*did you mean 'x'"):
        s.connect("plant.xx", "controller.x")
    with pytest.raises(ValueError, match="cannot connect to 'controller.v': it is an output"):
        s.connect("plant.x", "controller.v")
    with pytest.raises(ValueError, match="cannot connect from 'plant.v': it is an input"):
        s.connect("plant.v", "controller.x")
    with pytest.raises(ValueError, match="type mismatch: 'controller.inFunnel' is Boolean, "
                                         "'plant.v' is Real"):
        s.connect("controller.inFunnel", "plant.v")
    s.connect("controller.v", "plant.v")
    with pytest.raises(ValueError, match="input 'plant.v' is already fed"):
        s.set_input("plant.v", 1.0)
    with pytest.raises(ValueError, match="'plant.x' is an output"):
        s.set_start("plant.x", 1.0)
    with pytest.raises(ValueError, match="'controller.mode' is Integer"):
        s.set_start("controller.mode", 0.5)
    with pytest.raises(ValueError, match="unknown variable 'plant.nope'"):
        simulate(s, 1.0, 0.1, outputs=["plant.nope"])
    with pytest.raises(ValueError, match="not a multiple of step_size"):
        simulate(s, 1.0, 0.3)
    with pytest.raises(ValueError, match="algorithm"):
        simulate(s, 1.0, 0.1, algorithm="newton")
    with pytest.raises(ValueError, match="already exists"):
        s.add("plant", fmus["AspiActuator"])
    with pytest.raises(ValueError, match="FMU file not found"):
        s.add("ghost", "/nonexistent/Ghost.fmu")
    s.close()
    assert open_instances() == 0


def test_fmu_failing_at_initialisation_is_reported_and_freed(fmus):
    with System() as s:
        s.add("controller", fmus["AspiController"], start_values={"mode": 0})
        s.add("plant", fmus["AspiActuator"], start_values={"tau": -1.0})
        s.connect("controller.v", "plant.v")
        s.set_input("controller.xd", 1.0)
        with pytest.raises(FMUError) as info:
            simulate(s, 1.0, 0.01)
    msg = str(info.value)
    assert "instance 'plant'" in msg and "fmi2ExitInitializationMode" in msg and "tau" in msg
    assert info.value.instance == "plant" and info.value.status == 3
    assert open_instances() == 0


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_fmu_failing_in_a_step_is_reported_and_freed(fmus, engine):
    with System() as s:
        s.add("controller", fmus["AspiController"], start_values={"mode": 0})
        s.add("plant", fmus["AspiActuator"])
        s.connect("controller.v", "plant.v")
        s.set_input("controller.xd", lambda t: math.nan if t >= 0.5 else 1.0)
        with pytest.raises(FMUError) as info:
            simulate(s, 1.0, 0.01, engine=engine)
    e = info.value
    assert e.instance == "controller" and e.function == "fmi2DoStep"
    assert abs(e.time - 0.5) < 1e-12 and "t = 0.5" in str(e)
    assert e.log and any("xd" in line for line in e.log), e.log
    assert open_instances() == 0


def test_csv_round_trip(fmus, tmp_path):
    with chain(fmus) as s:
        r = simulate(s, 0.05, 1e-3)
    path = cosim.write_csv(r, tmp_path / "r.csv")
    back = cosim.read_csv(path)
    assert back.dtype.names == r.dtype.names
    for name in r.dtype.names:
        assert np.array_equal(back[name], r[name]), name


def test_progress_bar_runs(fmus, capsys):
    with chain(fmus) as s:
        r = simulate(s, 0.2, 1e-3, progress=True)
    assert len(r) == 201


def test_order_rule_cuts_the_cheapest_connections():
    key = {n: (1, i) for i, n in enumerate("abcd")}
    # a -> b is a continuous plant output (cheap to read late), b -> a a held command
    assert order_nodes(list("ab"), key, {("a", "b"): 1, ("b", "a"): 10}) == ["b", "a"]
    assert order_nodes(list("ab"), key, {("a", "b"): 10, ("b", "a"): 1}) == ["a", "b"]
    # equal costs: the externally fed instance first, else the order of add()
    assert order_nodes(list("ab"), key, {("a", "b"): 1, ("b", "a"): 1}) == ["a", "b"]
    fed = dict(key, b=(0, 1))
    assert order_nodes(list("ab"), fed, {("a", "b"): 1, ("b", "a"): 1}) == ["b", "a"]
    # a chain into and out of a loop keeps the chain's direction; inside the loop the
    # direct-feedthrough connection c -> b is kept and the cheap b -> c is cut
    cost = {("d", "b"): 1, ("b", "c"): 1, ("c", "b"): 100, ("c", "a"): 1}
    assert order_nodes(list("abcd"), key, cost) == ["d", "c", "b", "a"]


def test_fmu_warnings_reach_the_user(fmus):
    with closed_loop_system(fmus) as s:
        s.set_start("plant.x0", 30.0)   # far outside the funnel: the controller warns once
        s.set_start("controller.x", 30.0)
        st = {}
        with pytest.warns(RuntimeWarning, match="instance 'controller'.*funnel"):
            r = simulate(s, 0.1, 1e-3, stats=st)
    # row 1 is the first step: the funnel exit, after which the funnel is re-initialised
    assert not r["controller.inFunnel"][1] and r["controller.funnelResets"][-1] == 1
    assert sum("[Warning]" in m for m in st["log"]["controller"]) == 1


def _fmu_with(path, files):
    import zipfile
    with zipfile.ZipFile(path, "w") as z:
        for name, text in files.items():
            z.writestr(name, text)
    return str(path)


_ME_ONLY = ('<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="2.0" '
            'modelName="m" guid="{1}" numberOfEventIndicators="0"><ModelExchange '
            'modelIdentifier="m"/><ModelVariables><ScalarVariable name="x" valueReference="0" '
            'causality="output"><Real/></ScalarVariable></ModelVariables><ModelStructure>'
            '<Outputs><Unknown index="1"/></Outputs></ModelStructure></fmiModelDescription>')
_FMI1 = ('<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="1.0" '
         'modelName="m" modelIdentifier="m" guid="{1}" numberOfContinuousStates="0" '
         'numberOfEventIndicators="0"><ModelVariables/></fmiModelDescription>')
_FMI3 = ('<?xml version="1.0" encoding="UTF-8"?><fmiModelDescription fmiVersion="3.0" '
         'modelName="m" instantiationToken="{1}"><CoSimulation modelIdentifier="m"/>'
         '<ModelVariables><Float64 name="time" valueReference="0" causality="independent" '
         'variability="continuous"/></ModelVariables><ModelStructure/></fmiModelDescription>')


def test_files_that_are_not_usable_fmi2_cosimulation_fmus_are_refused(fmus, tmp_path):
    """Each refused at add() with a ValueError naming the file and what is wrong (no raw
    zipfile/XML/fmpy exception), and nothing instantiated."""
    import zipfile
    garbage = tmp_path / "garbage.fmu"
    garbage.write_text("not a zip")
    no_binary = tmp_path / "NoBinary.fmu"
    with zipfile.ZipFile(fmus["AspiActuator"]) as zi, zipfile.ZipFile(no_binary, "w") as zo:
        for item in zi.infolist():
            if not item.filename.startswith("binaries/"):
                zo.writestr(item, zi.read(item))
    cases = {
        "not a zip": (str(garbage), "not an FMU"),
        "no modelDescription.xml": (_fmu_with(tmp_path / "empty.fmu", {"a.txt": "x"}),
                                    "not an FMU"),
        "broken XML": (_fmu_with(tmp_path / "broken.fmu", {"modelDescription.xml": "<fmi"}),
                       "not an FMU"),
        "model exchange only": (_fmu_with(tmp_path / "me.fmu", {"modelDescription.xml": _ME_ONLY}),
                                "not a co-simulation FMU"),
        "FMI 1.0": (_fmu_with(tmp_path / "fmi1.fmu", {"modelDescription.xml": _FMI1}),
                    "FMI 1.0 is not supported"),
        # FMI 3.0 is supported (tests/test_fmi3.py): its binary folder is FMI 3.0's
        "FMI 3.0 without a binary": (_fmu_with(tmp_path / "fmi3.fmu", {"modelDescription.xml": _FMI3}),
                                     r"no binary for this platform \(expected binaries/\w+-\w+/"),
        "no binary for this platform": (str(no_binary), "no binary for this platform"),
    }
    for label, (path, expected) in cases.items():
        with System() as s:
            with pytest.raises(ValueError, match=expected) as info:
                s.add("a", path)
        assert path in str(info.value) or os.path.basename(path) in str(info.value), label
        assert open_instances() == 0


def test_read_csv_without_data_rows_says_so(tmp_path):
    import warnings
    path = tmp_path / "header_only.csv"
    path.write_text('"time","v","x"\n')
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # numpy's "input contained no data" must not leak
        with pytest.raises(ValueError, match="header_only.csv: no data rows"):
            cosim.read_csv(path)


def test_a_run_too_large_for_memory_is_refused_before_anything_starts(fmus):
    with closed_loop_system(fmus) as s:
        with pytest.raises(ValueError, match=r"45000000000 steps .* GiB.*larger step_size"):
            simulate(s, 45.0, 1e-9, allow_large_output=True)
    assert open_instances() == 0


@pytest.mark.parametrize("step, stop, rows", [(1e-6, 45.0, 45_000_001), (2e-6, 10.0, 5_000_001)])
def test_a_result_over_the_output_limit_is_refused_unless_allowed(fmus, step, stop, rows):
    """45 million rows (the run that was killed for memory) and 5 million rows of every
    output (2.6 GB of CSV): refused before anything is instantiated, with the numbers."""
    from aspifmu.cosim.master import MAX_OUTPUT_BYTES, MAX_OUTPUT_ROWS, OutputTooLarge

    with closed_loop_system(fmus) as s:
        with pytest.raises(OutputTooLarge, match=f"{rows} rows.*output_interval") as info:
            simulate(s, stop, step)
        assert open_instances() == 0
        assert info.value.rows == rows
        assert info.value.rows > MAX_OUTPUT_ROWS or info.value.nbytes > MAX_OUTPUT_BYTES


def test_the_output_limit_is_exact(fmus, monkeypatch):
    """A run of exactly MAX_OUTPUT_ROWS rows runs, one more row is refused."""
    from aspifmu.cosim import master

    monkeypatch.setattr(master, "MAX_OUTPUT_ROWS", 101)
    with closed_loop_system(fmus) as s:
        assert len(simulate(s, 0.1, 1e-3)) == 101
        with pytest.raises(master.OutputTooLarge, match="102 rows"):
            simulate(s, 0.101, 1e-3)
        assert len(simulate(s, 0.101, 1e-3, allow_large_output=True)) == 102
        assert len(simulate(s, 0.2, 1e-3, output_interval=2e-3)) == 101


@pytest.mark.parametrize("engine", ["compiled", "python"])
@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_output_interval_records_every_kth_row_of_the_full_run(fmus, engine, algorithm):
    with closed_loop_system(fmus) as s:
        full = simulate(s, 0.6, 1e-3, engine=engine, algorithm=algorithm)
        for k in (1, 3, 600):
            thin = simulate(s, 0.6, 1e-3, engine=engine, algorithm=algorithm,
                            output_interval=k * 1e-3)
            assert len(thin) == 600 // k + 1
            assert thin.tobytes() == full[::k].tobytes(), k


@pytest.mark.parametrize("interval, match", [
    (1.5e-3, "multiple of step_size"), (0.0, "multiple of step_size"),
    (-2e-3, "multiple of step_size"), (float("nan"), "multiple of step_size"),
    (0.4, "not a multiple of its 400 steps")])
def test_a_bad_output_interval_is_refused(fmus, interval, match):
    with closed_loop_system(fmus) as s:
        with pytest.raises(ValueError, match=match):
            simulate(s, 1.0, 1e-3, output_interval=interval)
    assert open_instances() == 0


def test_an_fmu_that_can_be_instantiated_only_once_is_not_added_twice(fmus, tmp_path):
    import zipfile
    once = tmp_path / "Once.fmu"
    with zipfile.ZipFile(fmus["AspiActuator"]) as zi, zipfile.ZipFile(once, "w") as zo:
        for item in zi.infolist():
            data = zi.read(item)
            if item.filename == "modelDescription.xml":
                data = data.replace(b'canBeInstantiatedOnlyOncePerProcess="false"',
                                    b'canBeInstantiatedOnlyOncePerProcess="true"')
            zo.writestr(item, data)
    with System() as s:
        s.add("A", once)
        with pytest.raises(ValueError, match="can be instantiated only once per process.*'A'"):
            s.add("B", once)
        s.add("C", fmus["AspiActuator"])  # another FMU is fine
        assert list(s.instances) == ["A", "C"]
