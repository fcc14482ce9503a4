"""The master: check the arguments, plan the data flow between instances (value slots and
set/get batches), initialise the instances in the stepping order, run the stepping loop,
and build the structured result."""

from __future__ import annotations

import math
import os
import time as _time
import warnings as _warnings

import numpy as np

from .compiled import run_compiled
from .fmu import Instance
from .fmu import vtype as _vtype
from .inputs import input_values
from .stepping import run_steps
from .system import System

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
    """
    if not isinstance(system, System):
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

    # recorded variables
    if outputs is None:
        rec = [(nm, var) for nm in names
               for var in system.instances[nm]["model"].recordable_outputs()]
    else:
        rec = []
        for p in ([outputs] if isinstance(outputs, str) else outputs):
            inst, v = system._var(p)
            rec.append((inst, v.name))
    if len(set(rec)) != len(rec):
        raise ValueError("outputs: a variable is listed twice")
    # the result (and the external inputs) are held in memory: refuse what cannot fit
    # before instantiating anything (a typo in the step size, e.g. 1e-9 for 1e-3)
    dtype = _result_dtype(system, rec)
    every = _steps_per_row(output_interval, h, n)
    rows, nbytes = output_size(n, every, dtype.itemsize)
    if not allow_large_output and (rows > MAX_OUTPUT_ROWS or nbytes > MAX_OUTPUT_BYTES):
        raise OutputTooLarge(
            f"{n} steps of {h:g} s recording {len(rec)} variables make a result of {rows} "
            f"rows, {nbytes / 1e9:.3g} GB (limit {MAX_OUTPUT_ROWS} rows, "
            f"{MAX_OUTPUT_BYTES / 1e9:.3g} GB): record every k-th step with output_interval "
            "= k * step_size, or pass allow_large_output=True", rows, nbytes, every)
    need = (n + 1) * memory_per_step(0, len(rec), len(system.inputs), len(names), engine,
                                     realtime) + nbytes
    avail = _physical_memory()
    if avail is not None and need > 0.5 * avail:
        raise ValueError(
            f"{n} steps of {h:g} s recording {len(rec)} variables need about "
            f"{need / 2**30:.3g} GiB, more than half of this machine's memory "
            f"({avail / 2**30:.3g} GiB): use a larger step_size, a shorter run or fewer "
            "outputs")
    times = t0 + h * np.arange(n + 1)

    # value slots: every variable that is recorded, connected or fed from outside
    slot = {}

    def slot_of(key):
        if key not in slot:
            slot[key] = len(slot)
        return slot[key]

    for key in rec:
        slot_of(key)
    for si, sv, _di, _dv in system.connections:
        slot_of((si, sv))
    ext_keys = sorted(system.inputs, key=lambda k: (names.index(k[0]), k[1]))
    ext_slots = np.array([slot_of(k) for k in ext_keys], dtype=np.intp)
    ext_vals = []
    for key in ext_keys:
        vals = input_values(f"{key[0]}.{key[1]}", system.inputs[key], times)
        v = system.instances[key[0]]["model"].variables[key[1]]
        ext_vals.append(vals if _vtype(v) == "Real" else np.round(vals))
    ext = np.column_stack(ext_vals) if ext_vals else np.zeros((n + 1, 0))
    del ext_vals

    slaves = {}
    t_wall = _time.perf_counter()
    try:
        # instantiate in add order
        for nm in names:
            cfg = system.instances[nm]
            slaves[nm] = Instance(nm, cfg["model"], cfg["intercept"], debug_logging)
        plans = {}
        fed = set(system.inputs) | {(c[2], c[3]) for c in system.connections}
        rec_set = set(rec)
        for nm in names:
            s = slaves[nm]
            model = s.model
            sets, gets = {}, {}
            for si, sv, di, dv in system.connections:
                if di == nm:
                    v = model.variables[dv]
                    sets.setdefault(_vtype(v), []).append((v, slot[(si, sv)]))
            for key in ext_keys:
                if key[0] == nm:
                    v = model.variables[key[1]]
                    sets.setdefault(_vtype(v), []).append((v, slot[key]))
            for key, sl in slot.items():
                # outputs (and other read-only variables) are read after each step; fed
                # inputs are set, and read back only when recorded
                if key[0] == nm and (key not in fed or key in rec_set):
                    v = model.variables[key[1]]
                    gets.setdefault(_vtype(v), []).append((v, sl))
            plans[nm] = (
                [s.batch("set", t, [a for a, _ in pairs], [b for _, b in pairs])
                 for t, pairs in sets.items()],
                [s.batch("get", t, [a for a, _ in pairs], [b for _, b in pairs])
                 for t, pairs in gets.items()],
            )
        vals = np.zeros(len(slot))
        # start values of connected inputs' sources are unknown until initialised: use the
        # destinations' own start values meanwhile
        for si, sv, di, dv in system.connections:
            st = system.instances[di]["start"].get(dv)
            if st is None:
                st = system.instances[di]["model"].variables[dv].start
            try:
                vals[slot[(si, sv)]] = float(st) if st is not None else 0.0
            except ValueError:
                vals[slot[(si, sv)]] = float(st.lower() == "true")
        vals[ext_slots] = ext[0]

        # initialise in the stepping order
        for nm in order:
            s = slaves[nm]
            cfg = system.instances[nm]
            by_type = {}
            for var, value in cfg["start"].items():
                by_type.setdefault(_vtype(s.model.variables[var]), []).append((var, value))
            for vtype, items in by_type.items():
                s.set_values(vtype, [a for a, _ in items], [b for _, b in items])
            s.setup(t0, tend)
            for io in plans[nm][0]:
                io.set(s, vals, t0)
            s.exit_initialization(t0)
            for io in plans[nm][1]:
                io.get(s, vals, t0)

        rec_slots = np.array([slot[k] for k in rec], dtype=np.intp)
        seq = [(slaves[nm], plans[nm][0], plans[nm][1]) for nm in order]
        info = {"order": list(order), "steps": n, "retries": 0, "substeps": 0}
        args = (rec_slots, ext, ext_slots, times, h, algorithm == "jacobi", rollback,
                int(max_retries), progress, info)
        if engine == "compiled":
            result = np.empty(rows, dtype=dtype)
            run_compiled(seq, vals, result, dtype.names[1:], *args, realtime=realtime,
                         spin=spin, every=every)
        else:
            out = np.empty((rows, len(rec)))
            out[0] = vals[rec_slots]
            run_steps(seq, vals, out, *args, every=every)
            result = _result_from_rows(out, dtype)
            del out
        result["time"] = times[::every]
        info["wall_time"] = _time.perf_counter() - t_wall
        if stats is not None:
            stats.update(info)
    finally:
        for nm in reversed(names):
            if nm in slaves:
                slaves[nm].free()
        if stats is not None:
            stats["log"] = {nm: list(sl.log) for nm, sl in slaves.items()}
    warned = [(nm, sl.warnings()) for nm, sl in slaves.items() if sl.warnings()]
    if warned:
        _warnings.warn("FMU warnings during the co-simulation: " + "; ".join(
            f"instance '{nm}': {w[0]}" + (f" (and {len(w) - 1} more)" if len(w) > 1 else "")
            for nm, w in warned), RuntimeWarning, stacklevel=2)

    return result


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
