"""The compiled stepping loop against the Python reference loop (bit-identical results,
the same errors), external inputs on the grid, real-time pacing statistics and the
memory estimate of a run."""
import math
import tracemalloc

import numpy as np
import pytest
from aspifmu.cosim import FMUError, System, open_instances, simulate
from aspifmu.cosim.inputs import input_values
from aspifmu.cosim.master import memory_per_step
from test_cosim import chain, closed_loop_system, discard_once_at, linear_loop


def both(make_system, *args, **kwargs):
    """The results of both engines on fresh systems, with their stats."""
    runs = {}
    for engine in ("python", "compiled"):
        st = {}
        with make_system() as s:
            runs[engine] = (simulate(s, *args, engine=engine, stats=st, **kwargs), st)
    return runs["python"], runs["compiled"]


def assert_identical(a, b):
    assert a.dtype == b.dtype
    assert a.tobytes() == b.tobytes()


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_engines_are_bit_identical_on_the_closed_loop(fmus, algorithm):
    (py, st_py), (cc, st_cc) = both(lambda: closed_loop_system(fmus), 1.0, 1e-3,
                                    algorithm=algorithm)
    assert_identical(py, cc)
    assert py["plant.x"].std() > 0.1                       # it did something
    assert py["controller.inFunnel"].dtype == np.bool_      # Boolean and Integer columns too
    assert st_py["loop_time"] > 0 and st_cc["loop_time"] > 0


@pytest.mark.parametrize("outputs", [
    ["controller.e", "plant.x", "controller.v"],         # a Real get whose slots have a gap
    ["controller.inverseEvaluations", "controller.v", "plant.u", "controller.e"],
])
def test_engines_are_bit_identical_on_chosen_outputs_in_any_order(fmus, outputs):
    (py, _), (cc, _) = both(lambda: closed_loop_system(fmus), 0.3, 1e-3, outputs=outputs)
    assert_identical(py, cc)
    assert list(cc.dtype.names) == ["time", *outputs]


@pytest.mark.parametrize("algorithm", ["gauss-seidel", "jacobi"])
def test_engines_are_bit_identical_on_a_loop_with_integer_and_boolean_outputs(fmus,
                                                                           algorithm):
    (py, _), (cc, _) = both(lambda: linear_loop(fmus), 0.3, 1e-3, algorithm=algorithm)
    assert_identical(py, cc)


def test_engines_are_bit_identical_with_rollback(fmus):
    (py, st_py), (cc, st_cc) = both(lambda: chain(fmus, discard_once_at(0.05)), 0.2, 1e-3,
                                    rollback=True)
    assert_identical(py, cc)
    assert st_py["retries"] == st_cc["retries"] == 1
    assert st_py["substeps"] == st_cc["substeps"] == 2


def test_engines_are_bit_identical_with_nested_halvings(fmus):
    """A discard of the first half-step too: two levels of halving."""
    def twice(do_step):
        seen = []

        def step(component, t, h, flag):
            status = do_step(component, t, h, flag)
            if status == 0 and abs(t - 0.02) < 1e-12 and h > 2.6e-4 and len(seen) < 2:
                seen.append(h)
                return 2
            return status
        return step
    (py, st_py), (cc, st_cc) = both(lambda: chain(fmus, twice), 0.05, 1e-3, rollback=True)
    assert_identical(py, cc)
    assert st_py["retries"] == st_cc["retries"] == 2
    assert st_py["substeps"] == st_cc["substeps"] == 4


@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_both_engines_report_exhausted_rollback_alike(fmus, engine):
    def always(do_step):
        return lambda c, t, h, f: 2
    with chain(fmus, always) as s:
        with pytest.raises(FMUError, match="after 3 halvings") as info:
            simulate(s, 0.01, 1e-3, rollback=True, max_retries=3, engine=engine)
    assert info.value.instance == "A" and info.value.function == "fmi2DoStep"
    assert open_instances() == 0


def test_ctrl_c_stops_the_compiled_loop_and_frees_the_instances(fmus):
    from aspifmu.cosim import compiled

    def interrupt(self, k):
        raise KeyboardInterrupt

    with closed_loop_system(fmus) as s:
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(compiled.Progress, "tick", interrupt)
            with pytest.raises(KeyboardInterrupt):
                simulate(s, 2 * compiled.TICK_STEPS * 1e-3, 1e-3)
    assert open_instances() == 0


def test_input_kinds_on_the_grid():
    t = 0.01 * np.arange(101)
    calls = []

    def pointwise(tt):
        calls.append(tt)
        return 2.0 if tt > 0.5 else -1.0       # 'if' on an array raises: point by point
    assert np.array_equal(input_values("p.v", pointwise, t), np.where(t > 0.5, 2.0, -1.0))
    assert len(calls) == len(t) + 1
    vectorised = input_values("p.v", lambda tt: 5 * np.sin(tt), t)
    assert np.array_equal(vectorised, 5 * np.sin(t))
    # a callable that returns a scalar for the grid is called point by point
    assert np.array_equal(input_values("p.v", lambda tt: math.cos(tt), t), np.cos(t))
    table = np.array([[0.0, 0.0], [1.0, 2.0]])
    assert np.array_equal(input_values("p.v", table, t), 2 * t)
    assert np.array_equal(input_values("p.v", np.asarray(0.5), t), np.full(101, 0.5))


def test_a_callable_input_cannot_change_the_grid(fmus):
    def vandal(tt):
        tt[:] = 0.0                             # refused: the grid is read-only
        return tt
    with System() as s:
        s.add("p", fmus["AspiActuator"], start_values={"nPlay": 0, "nShift": 0})
        s.set_input("p.v", lambda tt: math.sin(tt) if np.isscalar(tt) else vandal(tt))
        r = simulate(s, 0.1, 0.01, outputs=["p.v"])
    assert np.array_equal(r["time"], 0.01 * np.arange(11))
    assert np.array_equal(r["p.v"][1:], np.sin(r["time"][:-1]))


def test_realtime_run_fills_the_pacing_statistics(fmus):
    st = {}
    with closed_loop_system(fmus) as s:
        simulate(s, 0.1, 1e-3, realtime=True, stats=st)
    assert st["loop_time"] >= 0.1 - 1e-6          # the loop ends at the stop time
    assert 0 <= st["deadline_misses"] <= 100
    assert st["lateness_max"] >= st["lateness_p99"] >= 0
    assert set(st["do_step_max"]) == set(st["do_step_p99"]) == {"controller", "plant"}
    for name in ("controller", "plant"):
        assert st["do_step_max"][name] >= st["do_step_p99"][name] > 0
    with closed_loop_system(fmus) as s:
        with pytest.raises(ValueError, match="engine='compiled'"):
            simulate(s, 0.1, 1e-3, realtime=True, engine="python")


@pytest.mark.parametrize("spin", [0.0, 2e-4, 1.0])
def test_paced_waits_change_no_value_whatever_the_spin(fmus, spin):
    """Sleeping, busy-waiting part of each wait (the default), or all of it: the same
    trajectory as the unpaced run, and the loop still ends at the stop time."""
    st = {}
    with closed_loop_system(fmus) as s:
        free = simulate(s, 0.05, 1e-3)
        paced = simulate(s, 0.05, 1e-3, realtime=True, spin=spin, stats=st)
    assert paced.tobytes() == free.tobytes()
    assert st["loop_time"] >= 0.05 - 1e-6


@pytest.mark.parametrize("spin", [-1e-3, float("nan"), float("inf")])
def test_spin_must_be_a_finite_time(fmus, spin):
    with closed_loop_system(fmus) as s:
        with pytest.raises(ValueError, match="spin = "):
            simulate(s, 0.01, 1e-3, realtime=True, spin=spin)


@pytest.mark.slow
@pytest.mark.parametrize("engine", ["python", "compiled"])
def test_memory_estimate_covers_the_measured_peak(fmus, engine):
    """The guard's per-step estimate against the peak that tracemalloc sees (numpy
    reports its buffers to it) for a run with callable inputs and every output."""
    n = 20_000
    with closed_loop_system(fmus) as s:
        simulate(s, 0.01, 1e-3, engine=engine)   # warm up: imports, caches
        tracemalloc.start()
        try:
            base = tracemalloc.get_traced_memory()[0]
            r = simulate(s, n * 1e-3, 1e-3, engine=engine)
            peak = tracemalloc.get_traced_memory()[1] - base
        finally:
            tracemalloc.stop()
        estimate = (n + 1) * memory_per_step(r.dtype.itemsize, len(r.dtype.names) - 1,
                                             len(s.inputs), len(s.instances), engine, False)
    assert peak <= estimate <= 1.5 * peak, (peak / (n + 1), estimate / (n + 1))
