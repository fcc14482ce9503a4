"""One timer and one rule for every contestant: the minimum over the same number of runs
of ``time.perf_counter`` differences (or of a loop time a contestant measures itself with
the same monotonic clock)."""
from __future__ import annotations

import time
from typing import Callable

__all__ = ["min_time", "min_reported"]


def min_time(fn: Callable[[], object], repeat: int) -> float:
    """Minimum wall time (s) of ``repeat`` calls of fn."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def min_reported(fn: Callable[[], float], repeat: int) -> float:
    """Minimum over ``repeat`` calls of the time (s) fn returns (its own loop time)."""
    return min(fn() for _ in range(repeat))
