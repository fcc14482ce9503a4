"""A bench excitation that separates the actuator's lag from its hysteresis, so that an
identification can find tau (docs/excitation.md; ``aspifmu excite``).

Hysteresis is rate-independent: the displacement it gives depends on the sequence of the
current's extrema, not on how fast they are reached. The first-order lag is the
opposite: it delays by about tau whatever the path. One path of reversals played at
several rates therefore shows the same hysteresis loops each time and a lag that grows
with the rate; a lag cannot mimic a hysteresis-model error at all rates at once, which a
one-frequency excitation lets it do (docs/excitation.md measures it).

The signal (``excitation``) is, after an optional rest at the centre current,
segments of ``cycles`` periods of v = centre + half_span * e(t) sin(2 pi f t), the
envelope e 1 over the first period (which spans the whole range) and then falling
linearly to 0 at the segment's end, so that each segment reverses at every depth and
ends with the memory of the previous segments wiped out. The
frequencies are FACTORS times the corner frequency 1/(2 pi tau_guess): from 16 times
(where the lag dominates) down to 1/16 (nearly quasi-static), highest first, so that
the quasi-static segment, the longest, comes last. Those above 1/(MIN_SAMPLES_PER_PERIOD
dt) are left out. A tau guess 4 times off still has segments on both sides of the true
corner.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

__all__ = ["Excitation", "excitation", "write_excitation", "FACTORS", "DEFAULT_CYCLES",
           "MIN_CYCLES", "MIN_SAMPLES_PER_PERIOD"]

FACTORS = (16.0, 8.0, 4.0, 2.0, 1.0, 0.5, 0.25, 0.125, 0.0625)
DEFAULT_CYCLES = 6
MIN_CYCLES = 3
MIN_SAMPLES_PER_PERIOD = 20


@dataclass(frozen=True)
class Excitation:
    """The signal: time (s) and v (A), and the frequencies (Hz) of its segments in order,
    each with its first and last sample index and the rest at the start (s)."""

    time: np.ndarray
    v: np.ndarray
    frequencies: Tuple[float, ...]
    segments: Tuple[Tuple[int, int], ...]
    cycles: int
    rest: float


def _number(value, name, positive=True):
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r}: expected a number") from None
    if not math.isfinite(value) or (positive and value <= 0.0):
        raise ValueError(f"{name} = {value}: must be finite{' and > 0' if positive else ''}")
    return value


def excitation(current_range: Tuple[float, float], tau_guess: float, sample_time: float,
               duration: Optional[float] = None) -> Excitation:
    """The signal of the module docstring for currents in ``current_range`` (A), a guess
    of the time constant (s) and the bench's sample time (s).

    duration (s): the signal's length; the number of cycles per segment is the largest
    that fits (at least MIN_CYCLES), the rest of the time a rest at the centre current
    at the start. Default: DEFAULT_CYCLES cycles per segment, no rest.
    """
    try:
        lo, hi = (_number(x, "current range", positive=False) for x in current_range)
    except TypeError:
        raise ValueError(f"current range = {current_range!r}: expected LO HI (A)") from None
    if not hi > lo:
        raise ValueError(f"current range {lo:g} .. {hi:g} A: need LO < HI")
    tau = _number(tau_guess, "tau guess")
    dt = _number(sample_time, "sample time")
    corner = 1.0 / (2.0 * math.pi * tau)
    f_max = 1.0 / (MIN_SAMPLES_PER_PERIOD * dt)
    freqs = tuple(k * corner for k in FACTORS if k * corner <= f_max)
    if len(freqs) < 4 or freqs[0] < 2.0 * corner:
        raise ValueError(f"sample time {dt:g} s: too long for a tau guess of {tau:g} s "
                         f"(the segments up to {2.0 * corner:.4g} Hz need "
                         f"{MIN_SAMPLES_PER_PERIOD} samples a period: a sample time "
                         f"<= {1.0 / (MIN_SAMPLES_PER_PERIOD * 2.0 * corner):.3g} s)")
    per_cycle = sum(1.0 / f for f in freqs)
    if duration is None:
        cycles = DEFAULT_CYCLES
    else:
        duration = _number(duration, "duration")
        cycles = int(duration / per_cycle)
        if cycles < MIN_CYCLES:
            raise ValueError(f"duration = {duration:g} s: too short for {MIN_CYCLES} cycles "
                             f"at each frequency (give at least {MIN_CYCLES * per_cycle:.4g} s)")
    total = cycles * per_cycle if duration is None else duration
    n = int(round(total / dt)) + 1
    time = dt * np.arange(n)
    centre, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    v = np.full(n, centre)
    start = total - cycles * per_cycle   # the rest comes first
    segments = []
    for f in freqs:
        length = cycles / f
        i0 = int(math.ceil(start / dt - 1e-9))
        i1 = min(n - 1, int(math.floor((start + length) / dt + 1e-9)))
        t = time[i0:i1 + 1] - start
        peak = 0.75 / f   # the envelope falls after the first peak and trough: the range
        v[i0:i1 + 1] = centre + half * np.clip((length - t) / (length - peak), 0.0, 1.0) * \
            np.sin(2.0 * math.pi * f * t)
        segments.append((i0, i1))
        start += length
    return Excitation(time=time, v=np.clip(v, lo, hi), frequencies=freqs,
                      segments=tuple(segments), cycles=cycles,
                      rest=total - cycles * per_cycle)


def write_excitation(path: "str | os.PathLike", signal: Excitation, force: bool = False) -> None:
    """Write ``signal`` as a comma-separated CSV with the header ``time,v``; an existing
    file is never replaced unless force (it may be the user's)."""
    if os.path.exists(path) and not force:
        raise ValueError(f"{os.fspath(path)} exists: not overwritten (give --force to replace "
                         "it, or another --out)")
    data = np.column_stack([signal.time, signal.v])
    np.savetxt(path, data, delimiter=",", header="time,v", comments="", fmt="%.9g")
