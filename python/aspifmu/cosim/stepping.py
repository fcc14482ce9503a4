"""The stepping loop in Python: the only place where time advances.

Step rejection with rollback: with ``rollback=True`` every instance's state is saved
(``fmi2GetFMUstate``) before each macro step. When an instance returns ``fmi2Discard``,
every instance is restored and the interval is redone as two sweeps of h/2 (each of which
may again be halved, up to ``max_retries`` halvings), until the original communication
point t_k+1 is reached; only then is row k+1 recorded. The external inputs keep the macro
step's values in the sub-steps. Without rollback a discard raises ``FMUError``.
"""

from __future__ import annotations

import sys
import time as _time

from .fmu import DISCARD, WARNING, FMUError

__all__ = ["run_steps", "make_bar", "discard_hint"]


class _Discard(Exception):
    def __init__(self, inst, t, h):
        self.inst, self.t, self.h = inst, t, h


def run_steps(seq, vals, out, rec_slots, ext, ext_slots, times, h, jacobi, rollback,
              max_retries, progress, info):
    """Run every macro step. seq: [(instance, set batches, get batches)] in the stepping
    order; vals: current value of every slot; out[k] receives vals[rec_slots] at t_k (row 0
    is filled by the caller); ext[k]: the external inputs at t_k, for the slots ext_slots;
    info: receives the counts "retries" and "substeps"."""
    n = len(times) - 1
    tlist = times.tolist()
    no_prior = 0 if rollback else 1
    bar = None
    auto = progress is None
    if progress is True:
        bar = make_bar(n, 0)
    wall0 = _time.perf_counter()
    next_check = 256

    # Gauss-Seidel: each instance is one group (set, step, get, then the next instance);
    # Jacobi: all instances form one group (all set from the values at t, all step, all get).
    groups = [seq] if jacobi else [[entry] for entry in seq]

    def sweep(t, hh):
        """One sweep over [t, t + hh) with the current slot values."""
        for group in groups:
            for s, sets, gets in group:
                for io in sets:
                    io.set(s, vals, t)
            for s, sets, gets in group:
                st = s.doStep(s.component, t, hh, no_prior)
                if st > WARNING:
                    if st == DISCARD and rollback:
                        raise _Discard(s, t, hh)
                    s.check("fmi2DoStep", st, t, discard_hint(st, t, hh))
            for s, sets, gets in group:
                for io in gets:
                    io.get(s, vals, t + hh)

    if rollback:
        for s, _, _ in seq:
            s.allocate_states(max_retries + 1)

    def save(level, t):
        for s, _, _ in seq:
            s.save_state(level, t)
        return vals.copy()

    def restore(level, saved, t):
        for s, _, _ in seq:
            s.restore_state(level, t)
        vals[:] = saved

    def refine(t, hh, level):
        """Redo [t, t + hh) as two halves, each halved again on discard."""
        if level > max_retries:
            raise _Discard(None, t, hh)
        half = hh / 2
        for j in range(2):
            ts = t + j * half
            saved = save(level, ts)
            info["substeps"] += 1
            try:
                sweep(ts, half)
            except _Discard:
                info["retries"] += 1
                restore(level, saved, ts)
                refine(ts, half, level + 1)

    try:
        for k in range(n):
            t = tlist[k]
            if len(ext_slots):
                vals[ext_slots] = ext[k]
            if rollback:
                saved = save(0, t)
                try:
                    sweep(t, h)
                except _Discard as d:
                    info["retries"] += 1
                    restore(0, saved, t)
                    try:
                        refine(t, h, 1)
                    except _Discard as d2:
                        s = d.inst
                        raise FMUError(s.name, "fmi2DoStep", DISCARD, d2.t, s.log,
                                       f"still discarded with step {d2.h:.3g} after "
                                       f"{max_retries} halvings of {h:.3g}") from None
            else:
                sweep(t, h)
            out[k + 1] = vals[rec_slots]
            if k == next_check:
                next_check += 256
                if bar is not None:
                    bar.update(k + 1 - bar.n)
                elif auto:
                    elapsed = _time.perf_counter() - wall0
                    if elapsed * n / (k + 1) > 3.0 and sys.stderr.isatty():
                        bar = make_bar(n, k + 1)
                        auto = False
        if bar is not None:
            bar.update(n - bar.n)
    finally:
        if bar is not None:
            bar.close()


def discard_hint(status, t, h):
    """The hint an FMUError of fmi2DoStep carries."""
    if status == DISCARD:
        return "the FMU rejected the step; simulate(..., rollback=True) retries it with smaller steps"
    return f"step [{t:.12g}, {t + h:.12g})"


def make_bar(total, initial):
    """A tqdm progress bar over the macro steps."""
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, unit="step", desc="co-simulation",
                leave=False, mininterval=0.5)
