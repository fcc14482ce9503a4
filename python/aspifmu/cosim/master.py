"""The master: check the arguments, plan the data flow between instances (value slots and
set/get batches), initialise the instances in the stepping order, run the stepping loop,
and build the structured result."""

from __future__ import annotations

import math
import os
import time as _time
import warnings as _warnings
from dataclasses import dataclass
from typing import Dict, List, Tuple

import numpy as np

from .compiled import run_compiled
from .fmu import Instance
from .fmu import vtype as _vtype
from .inputs import input_values
from .stepping import run_steps

__all__ = ["simulate", "memory_per_step", "output_size", "OutputTooLarge", "DEFAULT_SPIN",
           "MAX_OUTPUT_ROWS", "MAX_OUTPUT_BYTES"]

# seconds of each paced wait that are busy-waited (see simulate)
DEFAULT_SPIN = 1e-3

#: The largest result ``simulate`` returns unless ``allow_large_output=True``: rows and
#: bytes of the structured array (a CSV of it is about 3 times larger).
MAX_OUTPUT_ROWS = 10_000_000
MAX_OUTPUT_BYTES = 2**30


class OutputTooLarge(ValueError):
    """A run whose result would exceed `MAX_OUTPUT_ROWS` or `MAX_OUTPUT_BYTES`: ``rows``,
    ``nbytes`` and the ``every`` (steps per recorded row) it was asked with."""

    def __init__(self, message, rows, nbytes, every):
        super().__init__(message)
        self.rows, self.nbytes, self.every = rows, nbytes, every


def output_size(n_steps, every, itemsize):
    """(rows, bytes) of the result of `n_steps` steps recording every `every`-th one."""
    rows = n_steps // every + 1
    return rows, rows * itemsize


def _steps_per_row(output_interval, h, n):
    """Steps per recorded row for ``output_interval`` (None: every step)."""
    if output_interval is None:
        return 1
    dt = float(output_interval)
    every = int(round(dt / h)) if math.isfinite(dt) and dt > 0 else 0
    if every < 1 or abs(every * h - dt) > 1e-9 * dt:
        raise ValueError(f"output_interval = {output_interval!r}: must be a positive "
                         f"multiple of step_size = {h!r}")
    if n % every:
        raise ValueError(f"output_interval = {output_interval!r}: the run's {n} steps are "
                         f"not a multiple of its {every} steps; choose a stop time or "
                         "interval that divide")
    return every


def simulate(system, stop_time, step_size, start_time=0.0, algorithm="gauss-seidel",
             order=None, outputs=None, rollback=False, max_retries=8, progress=None,
             debug_logging=False, stats=None, engine="compiled", realtime=False,
             spin=DEFAULT_SPIN, output_interval=None, allow_large_output=False):
    """Run a fixed-step co-simulation of ``system`` from start_time to stop_time.

    algorithm: "gauss-seidel" (default) or "jacobi"; order: explicit Gauss-Seidel order
    (list of instance names; default ``system.order()``); outputs: list of
    "<instance>.<variable>" to record (default: every output of every instance, in the order
    the instances were added); rollback/max_retries: step rejection on fmi2Discard (see
    ``aspifmu.cosim.stepping``); progress: True/False, or None = a tqdm bar on a terminal
    when the run is expected to take longer than about 3 s; debug_logging: log every category of the
    FMUs (default: only their warning and error categories; warnings logged during the run
    are repeated as one Python RuntimeWarning at the end);
    stats: optional dict that receives run statistics (order, steps, retries, substeps,
    wall_time: the whole call, loop_time: the stepping loop, in s) and ``log``: {instance:
    the FMU's log messages, e.g. its warnings};
    engine: "compiled" (default; the stepping loop in C, ``aspifmu.cosim._loop``) or
    "python" (the reference loop, ``aspifmu.cosim.stepping``); both give bit-identical
    results;
    realtime: pace the run to wall-clock time (compiled engine): macro step k starts no
    earlier than k*step_size after the loop's start (absolute deadlines, no drift) and the
    loop ends at (stop_time - start_time). stats then also receives deadline_misses (steps
    that started more than step_size/2 late), lateness_max and lateness_p99 (s), and
    do_step_max and do_step_p99: {instance: wall time of its fmi2DoStep (s)};
    spin: with realtime, the last ``spin`` seconds before each deadline are busy-waited
    (default 1 ms, the whole wait of a 1 kHz step on a light model: an operating system
    wakes a sleeping thread, and a hypervisor an idle virtual CPU, late by up to
    milliseconds; docs/realtime.md); 0 sleeps through every wait (no busy CPU, more
    deadline misses);
    output_interval: record every k-th communication point only, k = output_interval /
    step_size (a whole number dividing the run's steps; default None: every one);
    allow_large_output: run even when the result would exceed `MAX_OUTPUT_ROWS` rows or
    `MAX_OUTPUT_BYTES` bytes (by default such a run raises `OutputTooLarge`, a
    ValueError, before anything is instantiated).

    Returns a numpy structured array with a ``time`` column and one column per recorded
    variable; row j holds the values at t_(j*k) = start_time + j*k*step_size.

    The parts, in order (as fmpy's simulate_fmu): `_check` (the arguments), `_plan` (the
    recorded variables, the memory guard, the value slots and the external inputs),
    `_instantiate` (the instances and their set/get batches), `_initialise` (start values
    and initialisation in the stepping order), `_run_engine` (the stepping loop and the
    result) and `_warn_fmu_warnings`.
    """
    run = _check(system, stop_time, step_size, start_time, algorithm, order, rollback,
                 engine, realtime, spin)
    plan = _plan(system, run, outputs, output_interval, allow_large_output)
    slaves = {}
    t_wall = _time.perf_counter()
    try:
        batches = _instantiate(system, plan, slaves, debug_logging)
        vals = _initialise(system, run, plan, slaves, batches)
        info = {"order": list(run.order), "steps": run.n, "retries": 0, "substeps": 0}
        result = _run_engine(run, plan, slaves, batches, vals, max_retries, progress, info)
        info["wall_time"] = _time.perf_counter() - t_wall
        if stats is not None:
            stats.update(info)
    finally:
        for nm in reversed(run.names):
            if nm in slaves:
                slaves[nm].free()
        if stats is not None:
            stats["log"] = {nm: list(sl.log) for nm, sl in slaves.items()}
    _warn_fmu_warnings(slaves)
    return result


@dataclass(frozen=True)
class _Run:
    """The checked arguments: instance names, stepping order, algorithm, engine, the grid
    (start t0, stop tend, step h, n steps) and the stepping options."""

    names: List[str]
    order: List[str]
    algorithm: str
    engine: str
    realtime: bool
    spin: float
    rollback: bool
    h: float
    t0: float
    tend: float
    n: int


def _check(system, stop_time, step_size, start_time, algorithm, order, rollback, engine,
           realtime, spin) -> _Run:
    """The arguments checked and normalised (a ValueError or TypeError says what to fix)."""
    if not all(hasattr(system, a) for a in ("instances", "connections", "inputs", "order")):
        raise TypeError("simulate: the first argument must be a System")
    if not system.instances:
        raise ValueError("the system has no instances")
    algorithm = str(algorithm).lower().replace("_", "-")
    if algorithm in ("gs", "gaussseidel"):
        algorithm = "gauss-seidel"
    if algorithm not in ("gauss-seidel", "jacobi"):
        raise ValueError(f"algorithm {algorithm!r}: use 'gauss-seidel' or 'jacobi'")
    if engine not in ("compiled", "python"):
        raise ValueError(f"engine {engine!r}: use 'compiled' or 'python'")
    if realtime and engine != "compiled":
        raise ValueError("realtime=True paces the compiled loop: use engine='compiled'")
    spin = float(spin)
    if not (math.isfinite(spin) and spin >= 0):
        raise ValueError(f"spin = {spin!r}: must be a number of seconds >= 0")
    h = float(step_size)
    t0, tend = float(start_time), float(stop_time)
    if not (math.isfinite(h) and h > 0):
        raise ValueError(f"step_size = {step_size!r}: must be a positive number")
    if not (math.isfinite(t0) and math.isfinite(tend) and tend > t0):
        raise ValueError(f"stop_time = {stop_time!r} must be greater than start_time = "
                         f"{start_time!r}")
    n = int(round((tend - t0) / h))
    if n < 1 or abs(n * h - (tend - t0)) > 1e-9 * max(1.0, abs(tend - t0)):
        raise ValueError(f"stop_time - start_time = {tend - t0!r} is not a multiple of "
                         f"step_size = {h!r}")
    names = list(system.instances)
    if order is None:
        order = system.order()
    else:
        order = list(order)
        if sorted(order) != sorted(names):
            raise ValueError(f"order={order}: must list every instance once ({names})")
    if rollback:
        for nm in names:
            if not system.instances[nm]["model"].can_rollback:
                raise ValueError(f"rollback=True: instance '{nm}' "
                                 f"({system.instances[nm]['model'].identifier}) cannot get "
                                 "and set its FMU state")
    return _Run(names, list(order), algorithm, engine, bool(realtime), spin, bool(rollback),
                h, t0, tend, n)


@dataclass
class _Plan:
    """The data flow of a run: the recorded variables ``rec`` and the result's dtype,
    rows and steps per row; the value slot of each variable that is recorded, connected or
    fed from outside; the external inputs (their keys, slots and values on the grid)."""

    rec: List[Tuple[str, str]]
    dtype: np.dtype
    every: int
    rows: int
    times: np.ndarray
    slot: Dict[Tuple[str, str], int]
    ext_keys: List[Tuple[str, str]]
    ext_slots: np.ndarray
    ext: np.ndarray


def _recorded(system, outputs):
    """(instance, variable) of each recorded variable."""
    if outputs is None:
        rec = [(nm, var) for nm in system.instances
               for var in system.instances[nm]["model"].recordable_outputs()]
    else:
        rec = [(inst, v.name) for inst, v in
               (system._var(p) for p in ([outputs] if isinstance(outputs, str) else outputs))]
    if len(set(rec)) != len(rec):
        raise ValueError("outputs: a variable is listed twice")
    return rec


def _guard_memory(system, run, rec, dtype, every, allow_large_output):
    """The result's rows; refuses, before anything is instantiated, a result or a run
    that cannot fit (a typo in the step size, e.g. 1e-9 for 1e-3)."""
    n, h = run.n, run.h
    rows, nbytes = output_size(n, every, dtype.itemsize)
    if not allow_large_output and (rows > MAX_OUTPUT_ROWS or nbytes > MAX_OUTPUT_BYTES):
        raise OutputTooLarge(
            f"{n} steps of {h:g} s recording {len(rec)} variables make a result of {rows} "
            f"rows, {nbytes / 1e9:.3g} GB (limit {MAX_OUTPUT_ROWS} rows, "
            f"{MAX_OUTPUT_BYTES / 1e9:.3g} GB): record every k-th step with output_interval "
            "= k * step_size, or pass allow_large_output=True", rows, nbytes, every)
    need = (n + 1) * memory_per_step(0, len(rec), len(system.inputs), len(run.names),
                                     run.engine, run.realtime) + nbytes
    avail = _physical_memory()
    if avail is not None and need > 0.5 * avail:
        raise ValueError(
            f"{n} steps of {h:g} s recording {len(rec)} variables need about "
            f"{need / 2**30:.3g} GiB, more than half of this machine's memory "
            f"({avail / 2**30:.3g} GiB): use a larger step_size, a shorter run or fewer "
            "outputs")
    return rows


def _plan(system, run, outputs, output_interval, allow_large_output) -> _Plan:
    """The recorded variables, the memory guard, the value slots and the external inputs
    evaluated on the grid."""
    rec = _recorded(system, outputs)
    dtype = _result_dtype(system, rec)
    every = _steps_per_row(output_interval, run.h, run.n)
    rows = _guard_memory(system, run, rec, dtype, every, allow_large_output)
    times = run.t0 + run.h * np.arange(run.n + 1)
    slot = {}
    for key in rec + [(si, sv) for si, sv, _di, _dv in system.connections]:
        slot.setdefault(key, len(slot))
    ext_keys = sorted(system.inputs, key=lambda k: (run.names.index(k[0]), k[1]))
    for key in ext_keys:
        slot.setdefault(key, len(slot))
    ext_slots = np.array([slot[k] for k in ext_keys], dtype=np.intp)
    ext_vals = []
    for key in ext_keys:
        vals = input_values(f"{key[0]}.{key[1]}", system.inputs[key], times)
        v = system.instances[key[0]]["model"].variables[key[1]]
        ext_vals.append(vals if _vtype(v) == "Real" else np.round(vals))
    ext = np.column_stack(ext_vals) if ext_vals else np.zeros((run.n + 1, 0))
    return _Plan(rec, dtype, every, rows, times, slot, ext_keys, ext_slots, ext)


def _instantiate(system, plan, slaves, debug_logging):
    """Instantiates every instance into ``slaves`` (in add order) and returns {instance:
    (set batches, get batches)} of the planned slots."""
    for nm, cfg in system.instances.items():
        slaves[nm] = Instance(nm, cfg["model"], cfg["intercept"], debug_logging)
    fed = set(system.inputs) | {(c[2], c[3]) for c in system.connections}
    rec_set = set(plan.rec)
    batches = {}
    for nm, s in slaves.items():
        model = s.model
        sets, gets = {}, {}
        for si, sv, di, dv in system.connections:
            if di == nm:
                v = model.variables[dv]
                sets.setdefault(_vtype(v), []).append((v, plan.slot[(si, sv)]))
        for key in plan.ext_keys:
            if key[0] == nm:
                v = model.variables[key[1]]
                sets.setdefault(_vtype(v), []).append((v, plan.slot[key]))
        for key, sl in plan.slot.items():
            # outputs (and other read-only variables) are read after each step; fed
            # inputs are set, and read back only when recorded
            if key[0] == nm and (key not in fed or key in rec_set):
                v = model.variables[key[1]]
                gets.setdefault(_vtype(v), []).append((v, sl))
        batches[nm] = (
            [s.batch("set", t, [a for a, _ in pairs], [b for _, b in pairs])
             for t, pairs in sets.items()],
            [s.batch("get", t, [a for a, _ in pairs], [b for _, b in pairs])
             for t, pairs in gets.items()],
        )
    return batches


def _initialise(system, run, plan, slaves, batches):
    """Sets the start values and initialises the instances in the stepping order; returns
    the slot values at t0."""
    vals = np.zeros(len(plan.slot))
    # start values of connected inputs' sources are unknown until initialised: use the
    # destinations' own start values meanwhile
    for si, sv, di, dv in system.connections:
        st = system.instances[di]["start"].get(dv)
        if st is None:
            st = system.instances[di]["model"].variables[dv].start
        try:
            vals[plan.slot[(si, sv)]] = float(st) if st is not None else 0.0
        except ValueError:
            vals[plan.slot[(si, sv)]] = float(st.lower() == "true")
    vals[plan.ext_slots] = plan.ext[0]
    for nm in run.order:
        s = slaves[nm]
        by_type = {}
        for var, value in system.instances[nm]["start"].items():
            by_type.setdefault(_vtype(s.model.variables[var]), []).append((var, value))
        for vtype, items in by_type.items():
            s.set_values(vtype, [a for a, _ in items], [b for _, b in items])
        s.setup(run.t0, run.tend)
        for io in batches[nm][0]:
            io.set(s, vals, run.t0)
        s.exit_initialization(run.t0)
        for io in batches[nm][1]:
            io.get(s, vals, run.t0)
    return vals


def _run_engine(run, plan, slaves, batches, vals, max_retries, progress, info):
    """The stepping loop of the chosen engine from the initialised ``vals``; returns the
    structured result."""
    rec_slots = np.array([plan.slot[k] for k in plan.rec], dtype=np.intp)
    seq = [(slaves[nm], batches[nm][0], batches[nm][1]) for nm in run.order]
    args = (rec_slots, plan.ext, plan.ext_slots, plan.times, run.h,
            run.algorithm == "jacobi", run.rollback, int(max_retries), progress, info)
    if run.engine == "compiled":
        result = np.empty(plan.rows, dtype=plan.dtype)
        run_compiled(seq, vals, result, plan.dtype.names[1:], *args, realtime=run.realtime,
                     spin=run.spin, every=plan.every)
    else:
        out = np.empty((plan.rows, len(plan.rec)))
        out[0] = vals[rec_slots]
        run_steps(seq, vals, out, *args, every=plan.every)
        result = _result_from_rows(out, plan.dtype)
        del out
    result["time"] = plan.times[::plan.every]
    return result


def _warn_fmu_warnings(slaves):
    """The FMUs' warnings of the run as one RuntimeWarning (at the caller of simulate)."""
    warned = [(nm, sl.warnings()) for nm, sl in slaves.items() if sl.warnings()]
    if warned:
        _warnings.warn("FMU warnings during the co-simulation: " + "; ".join(
            f"instance '{nm}': {w[0]}" + (f" (and {len(w) - 1} more)" if len(w) > 1 else "")
            for nm, w in warned), RuntimeWarning, stacklevel=3)


def _result_dtype(system, rec):
    """The structured dtype of the result: time, then each recorded variable."""
    types = {"Real": np.float64, "Integer": np.int32, "Boolean": np.bool_}
    return np.dtype([("time", np.float64)] + [
        (f"{inst}.{var}", types[_vtype(system.instances[inst]["model"].variables[var])])
        for inst, var in rec])


def _result_from_rows(out, dtype):
    """The structured result from rows of slot values (the Python engine's record)."""
    result = np.empty(len(out), dtype=dtype)
    for j, name in enumerate(dtype.names[1:]):
        col = out[:, j]
        kind = dtype.fields[name][0]
        result[name] = col if kind == np.float64 else (
            col != 0 if kind == np.bool_ else np.round(col))
    return result


def memory_per_step(itemsize, n_recorded, n_inputs, n_instances, engine, realtime):
    """Bytes held per communication point at the peak of a run: the time grid, the
    external inputs (each evaluated, then stacked), the result rows, and for the Python
    engine its float rows, the grid as a list of Python floats and a column being
    converted; for a paced run the lateness and the doStep times (and a sorted copy)."""
    need = 8 + 16 * n_inputs + itemsize
    if engine == "python":
        need += 8 * n_recorded + 32 + 16
    if realtime:
        need += 8 + 8 * n_instances + 8
    return need


def _physical_memory():
    """Bytes of physical memory, or None where the OS does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):  # pragma: no cover - not POSIX
        return None
