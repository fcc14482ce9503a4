"""The controller's chatter monitor (docs/model.md §8.7) as the tools report it: the largest
``chatter`` and ``dvRms`` after the start-up transient, against the warning threshold.

The measure itself is computed in C (fmu_src/sources/chatter.c), by the FMU and, for a
command sequence, by ``series`` through the extension.
"""

from __future__ import annotations

import numpy as np

from . import _core

__all__ = ["AFTER", "THRESHOLD", "STEPS", "after_start", "series", "describe"]

AFTER = 1.0                         # s: the start-up transient the reported maxima leave out
THRESHOLD = _core.CHATTER_THRESHOLD  # chatter at which the controller warns
STEPS = _core.CHATTER_STEPS          # memory of the monitor's averages, in steps


def after_start(time, stop, tol=0.0):
    """Mask of the samples after the start-up transient (AFTER, or half of a shorter run)."""
    return np.asarray(time) >= min(AFTER, stop / 2) - tol


def series(v, v_min, v_max):
    """(chatter, dv_rms, begins) of the controller's monitor run over the commands v."""
    return _core.chatter_series(v, v_min, v_max)


def describe(chatter, dv_rms):
    """(text, chatters) for the maxima of the two outputs after the start-up transient:
    e.g. "chatter max 0.02, dvRms max 0.41 A", and whether chatter reached THRESHOLD."""
    return (f"chatter max {chatter:.2f}, dvRms max {dv_rms:.3g} A (after {AFTER:g} s)",
            bool(chatter >= THRESHOLD))
