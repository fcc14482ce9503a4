"""The compiled stepping engine: hands the instances' fmi2 function addresses, value
references and slots to ``aspifmu.cosim._loop`` and turns what it reports into the same
results, statistics and ``FMUError`` as the Python loop (``aspifmu.cosim.stepping``)."""

from __future__ import annotations

import numpy as np

from . import _loop
from .fmu import address
from .stepping import Progress, discard_hint, exhausted_error

__all__ = ["run_compiled", "TICK_STEPS"]

# steps between two calls back into Python (progress bar, Ctrl-C) without pacing; with
# pacing every 50 ms of simulated time
TICK_STEPS = 4096
_TICK_SECONDS = 0.05

_KIND = {np.dtype(np.float64): 0, np.dtype(np.int32): 1, np.dtype(np.bool_): 2}


def _batches(seq, which):
    """Flat arrays of the set (which=1) or get (which=2) batches of seq, instance by
    instance, and each instance's range of batch indices."""
    fns, real, vr, vr_lo, slots, lo, hi, flat = [], [], [], [0], [], [], [], []
    for entry in seq:
        inst = entry[0]
        lo.append(len(flat))
        for io in entry[which]:
            fns.append(address(io.fn))
            real.append(1 if io.vtype == "Real" else 0)
            vr.extend(io.vr)
            slots.extend(io.slots.tolist())
            vr_lo.append(len(vr))
            flat.append((inst, io))
        hi.append(len(flat))
    return (np.array(fns, dtype=np.uintp), np.array(real, dtype=np.intc),
            np.array(vr, dtype=np.uintc), np.array(vr_lo, dtype=np.intp),
            np.array(slots, dtype=np.intp), np.array(lo, dtype=np.intp),
            np.array(hi, dtype=np.intp)), flat


def run_compiled(seq, vals, result, rec_names, rec_slots, ext, ext_slots, times, h, jacobi,
                 rollback, max_retries, progress, info, realtime=False, spin=0.0, every=1):
    """Write rows 0..n/every of the structured ``result`` (its "time" column excepted) from
    the slot values at every ``every``-th step; arguments as ``stepping.run_steps``. info receives retries, substeps,
    loop_time and, with ``realtime``, the pacing figures (see ``simulate``, also for
    ``spin``)."""
    n = len(times) - 1
    m = len(seq)
    comp = np.array([s.component for s, _, _ in seq], dtype=np.uintp)
    do_step = np.array([s.do_step_address for s, _, _ in seq], dtype=np.uintp)
    get_state = np.zeros(m, dtype=np.uintp)
    set_state = np.zeros(m, dtype=np.uintp)
    states = np.zeros(m, dtype=np.uintp)
    if rollback:
        for i, (s, _, _) in enumerate(seq):
            s.allocate_states(max_retries + 1)
            get_state[i] = address(s.fns["fmi2GetFMUstate"])
            set_state[i] = address(s.fns["fmi2SetFMUstate"])
            states[i] = s.state_address(0)
    set_arrays, set_flat = _batches(seq, 1)
    get_arrays, get_flat = _batches(seq, 2)
    fields = result.dtype.fields
    rec_off = np.array([fields[nm][1] for nm in rec_names], dtype=np.intp)
    rec_kind = np.array([_KIND[fields[nm][0]] for nm in rec_names], dtype=np.intc)
    lateness = np.zeros(n if realtime else 0)
    do_step_time = np.zeros((m, n) if realtime else (0, 0))
    bar = Progress(n, progress)
    tick_every = max(1, int(round(_TICK_SECONDS / h))) if realtime else TICK_STEPS
    try:
        error, loop_time, retries, substeps = _loop.run(
            comp, do_step, get_state, set_state, states, *set_arrays, *get_arrays,
            np.ascontiguousarray(vals), np.ascontiguousarray(times), h,
            np.ascontiguousarray(ext, dtype=np.float64), np.asarray(ext_slots, np.intp),
            result.ctypes.data, result.dtype.itemsize, int(every),
            np.asarray(rec_slots, dtype=np.intp), rec_off, rec_kind,
            bool(jacobi), bool(rollback), int(max_retries), bar.tick, tick_every,
            bool(realtime), float(spin), lateness, do_step_time)
        bar.finish()
    finally:
        bar.close()
    info["retries"] += retries
    info["substeps"] += substeps
    info["loop_time"] = loop_time
    if error is not None:
        _raise(error, seq, set_flat, get_flat, h, max_retries)
    if realtime:
        info.update(pacing_figures(lateness, h, {s.name: do_step_time[i]
                                                  for i, (s, _, _) in enumerate(seq)}))


def pacing_figures(lateness, h, do_step_times):
    """The pacing statistics of a real-time run (see ``simulate``)."""
    return {
        "deadline_misses": int(np.count_nonzero(lateness > h / 2)),
        "lateness_max": float(lateness.max()) if lateness.size else 0.0,
        "lateness_p99": float(np.percentile(lateness, 99)) if lateness.size else 0.0,
        "do_step_max": {nm: float(w.max()) for nm, w in do_step_times.items()},
        "do_step_p99": {nm: float(np.percentile(w, 99)) for nm, w in do_step_times.items()},
    }


def _raise(error, seq, set_flat, get_flat, h, max_retries):
    kind, i, batch, status, t, hh = error
    inst = seq[i][0]
    if kind == "set":
        inst.check(set_flat[batch][1].label("Set"), status, t)
    elif kind == "get":
        inst.check(get_flat[batch][1].label("Get"), status, t)
    elif kind == "fmi2DoStep":
        inst.check("fmi2DoStep", status, t, discard_hint(status, t, hh))
    elif kind == "exhausted":
        raise exhausted_error(inst, t, hh, max_retries, h)
    else:
        inst.check(kind, status, t)
    raise AssertionError(f"the compiled loop reported {error} with status {status}")
