"""The model structure fitted to a user's data when they do not choose it: how many play
and shift operators, and their thresholds r and slopes c (docs/parameter-file.md).

Rule (``structure_for_range``), for data whose current spans [v_lo, v_hi] (A):

* Play thresholds: ``n_play`` (default 8) thresholds evenly inside half the span,
  r_i = i / (n_play + 1) * (v_hi - v_lo) / 2, i = 1..n_play. A play of threshold r only
  moves on a monotone stretch of the input longer than 2 r after its first one, so the
  thresholds worth fitting lie below half the span; evenly spaced ones give every
  amplitude of reversal the same resolution. Scaling the currents by s scales the
  thresholds by s, so the fitted model is the same actuator in other current units.
* Shift slopes: dimensionless (the shift operator commutes with scaling the current), so
  they do not depend on the span, only on its sign. When the data reach negative currents,
  ``n_shift`` (default 3) left shifts with c = 1.1, 1.2, 1.8 (the paper's: left
  asymmetry, a loop for v < 0); when the current never goes below 0, where a left shift
  is linear and indistinguishable from the linear term, right shifts with c = 0.9, 0.8,
  0.2 (mirrored about 1), which loop for v > 0.

The rule and its inputs are recorded in the parameter file (``Structure.rule``).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Dict, Tuple

import numpy as np

from . import _core

__all__ = ["Structure", "structure_for_range", "given_structure", "LEFT_SLOPES", "RIGHT_SLOPES", "DEFAULT_N_PLAY"]

DEFAULT_N_PLAY = 8
LEFT_SLOPES = (1.1, 1.2, 1.8)
RIGHT_SLOPES = (0.9, 0.8, 0.2)
RULE_GIVEN = "given"
RULE_RANGE = "range"


@dataclass(frozen=True)
class Structure:
    """Play thresholds r (A), shift slopes c and how they were chosen.

    rule: ``"range"`` (structure_for_range, from ``current_range``) or ``"given"``."""

    r: Tuple[float, ...]
    c: Tuple[float, ...]
    rule: str
    current_range: Tuple[float, float]

    @property
    def n_play(self) -> int:
        return len(self.r)

    @property
    def n_shift(self) -> int:
        return len(self.c)

    def describe(self) -> str:
        lo, hi = self.current_range
        if self.rule == RULE_GIVEN:
            return f"thresholds r and slopes c given by the user (data span {lo:g} .. {hi:g} A)"
        side = "left shifts (data reach v < 0)" if min(self.c, default=2.0) > 1.0 else \
            "right shifts (data stay at v >= 0)"
        return (f"r_i = i/{self.n_play + 1} * (v_max - v_min)/2 for i = 1..{self.n_play} with "
                f"v_min = {lo:g} A, v_max = {hi:g} A; c: {side}")

    def to_dict(self) -> Dict[str, Any]:
        return {"kind": "aspi", "n_play": self.n_play, "n_shift": self.n_shift,
                "rule": self.rule, "description": self.describe()}


def structure_for_range(v_lo: float, v_hi: float, n_play: int = DEFAULT_N_PLAY,
                        n_shift: int = len(LEFT_SLOPES)) -> Structure:
    """The rule of the module docstring for currents spanning [v_lo, v_hi] (A)."""
    try:
        lo, hi = float(v_lo), float(v_hi)
    except (TypeError, ValueError):
        raise ValueError(f"current range ({v_lo!r}, {v_hi!r}): expected two numbers (A)") from None
    if not (np.isfinite(lo) and np.isfinite(hi) and hi > lo):
        raise ValueError(f"v: the data's current spans {lo:g} .. {hi:g} A; fitting hysteresis "
                         "needs a current that moves (v_max > v_min)")
    if not (isinstance(n_play, (int, np.integer)) and 0 <= n_play <= _core.MAX_PLAY):
        raise ValueError(f"n_play = {n_play!r}: must be an integer 0..{_core.MAX_PLAY}")
    if not (isinstance(n_shift, (int, np.integer)) and 0 <= n_shift <= len(LEFT_SLOPES)):
        raise ValueError(f"n_shift = {n_shift!r}: must be an integer 0..{len(LEFT_SLOPES)}")
    half = 0.5 * (hi - lo)
    r = tuple(float(half * i / (n_play + 1)) for i in range(1, n_play + 1))
    slopes = LEFT_SLOPES if lo < 0.0 else RIGHT_SLOPES
    return Structure(r=r, c=tuple(slopes[:n_shift]), rule=RULE_RANGE, current_range=(lo, hi))


def given_structure(r, c, v_lo: float, v_hi: float) -> Structure:
    """A Structure for thresholds and slopes the user chose."""
    return Structure(r=tuple(float(x) for x in np.atleast_1d(r)),
                     c=tuple(float(x) for x in np.atleast_1d(c)), rule=RULE_GIVEN,
                     current_range=(float(v_lo), float(v_hi)))
