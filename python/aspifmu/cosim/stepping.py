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

__all__ = ["run_steps", "Progress", "discard_hint", "exhausted_error"]

_TICK_STEPS = 256  # steps between two looks at the progress bar


class _Discard(Exception):
    def __init__(self, inst, t, h):
        self.inst, self.t, self.h = inst, t, h


def run_steps(seq, vals, out, rec_slots, ext, ext_slots, times, h, jacobi, rollback,
              max_retries, progress, info, every=1):
    """Run every macro step. seq: [(instance, set batches, get batches)] in the stepping
    order; vals: current value of every slot; out[j] receives vals[rec_slots] at
    t_(j*every) (row 0 is filled by the caller); ext[k]: the external inputs at t_k, for the slots ext_slots;
    info: receives the counts "retries" and "substeps" and "loop_time" (s)."""
    n = len(times) - 1
    tlist = times.tolist()
    no_prior = 0 if rollback else 1
    bar = Progress(n, progress)

    # Gauss-Seidel: each instance is one group (set, step, get, then the next instance);
    # Jacobi: all instances form one group (all set from the values at t, all step, all get).
    groups = [seq] if jacobi else [[entry] for entry in seq]

    def sweep(t, hh):
        """One sweep over [t, t + hh) with the current slot values."""
        for group in groups:
            for s, sets, _gets in group:
                for io in sets:
                    io.set(s, vals, t)
            for s, _sets, _gets in group:
                st = s.doStep(s.component, t, hh, no_prior)
                if st > WARNING:
                    if st == DISCARD and rollback:
                        raise _Discard(s, t, hh)
                    s.check("fmi2DoStep", st, t, discard_hint(st, t, hh))
            for s, _sets, gets in group:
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

    wall0 = _time.perf_counter()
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
                        raise exhausted_error(d.inst, d2.t, d2.h, max_retries, h) from None
            else:
                sweep(t, h)
            if (k + 1) % every == 0:
                out[(k + 1) // every] = vals[rec_slots]
            if (k + 1) % _TICK_STEPS == 0:
                bar.tick(k + 1)
        bar.finish()
        info["loop_time"] = _time.perf_counter() - wall0
    finally:
        bar.close()


def exhausted_error(inst, t, hh, max_retries, h):
    """The FMUError of a step still discarded after max_retries halvings of h (the first
    instance that discarded it, the last sub-step [t, t + hh) tried)."""
    return FMUError(inst.name, "fmi2DoStep", DISCARD, t, inst.log,
                    f"still discarded with step {hh:.3g} after {max_retries} halvings "
                    f"of {h:.3g}")


class Progress:
    """The progress bar of a run of n macro steps, told the step count now and then.

    progress: True (a bar from the start), False (none), None (a bar appears on a terminal
    when the run looks like it takes longer than about 3 s)."""

    def __init__(self, n, progress):
        self.n = n
        self.auto = progress is None
        self.bar = _make_bar(n, 0) if progress is True else None
        self.wall0 = _time.perf_counter()

    def tick(self, k):
        """k macro steps are done."""
        if self.bar is not None:
            self.bar.update(k - self.bar.n)
        elif self.auto:
            elapsed = _time.perf_counter() - self.wall0
            if elapsed * self.n / k > 3.0 and sys.stderr.isatty():
                self.bar = _make_bar(self.n, k)
                self.auto = False

    def finish(self):
        if self.bar is not None:
            self.bar.update(self.n - self.bar.n)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def discard_hint(status, t, h):
    """The hint an FMUError of fmi2DoStep carries."""
    if status == DISCARD:
        return "the FMU rejected the step; simulate(..., rollback=True) retries it with smaller steps"
    return f"step [{t:.12g}, {t + h:.12g})"


def _make_bar(total, initial):
    from tqdm import tqdm
    return tqdm(total=total, initial=initial, unit="step", desc="co-simulation",
                leave=False, mininterval=0.5)
