"""Whether an identified model explains the data: eq. 87 defined robustly, the data held
out for validation, and the verdict recorded in the parameter file
(docs/parameter-file.md, "Validation and the verdict").

* **The error** (eq. 87): ``e_m = 100 (x - x_model) / max|x|`` in %, and its maximum over the
  samples -- except each record's warm-up, where the model's state is an assumption and
  not the data's: the first sample, and with dynamics the first 3 tau (the initial
  displacement's decay to 5 %), at most a tenth of the record (``warmup_samples``).
  A record's first sample (the operators' memories at 0, a real actuator's remanence
  unknown) can then no longer set the error on its own.
* **The split** (``HOLDOUT_FRACTION``): the fit does not see the validation data. With
  ``--validate FILE...`` those files; otherwise the last record when there are several;
  for a single record its last fifth, the model then run over the whole record so that
  its state where the validation part begins is the one the data left.
* **The verdict**: ``EXPLAINS`` when the validation error is at most the threshold
  (``THRESHOLD_PERCENT`` = 5 % by default) and nothing else says otherwise -- tau not
  identifiable (``fit.tau_identifiable`` false), a displacement whose scale no actuator
  has; ``DOES_NOT_EXPLAIN`` otherwise, with the reasons, the numbers and what to try.
"""
from __future__ import annotations

import math
from typing import List, Optional, Sequence

import numpy as np

__all__ = ["EXPLAINS", "DOES_NOT_EXPLAIN", "THRESHOLD_PERCENT", "HOLDOUT_FRACTION",
           "WARMUP_TAUS", "warmup_samples", "eq87_error", "family_mismatch", "judge"]

EXPLAINS = "explains the data"
DOES_NOT_EXPLAIN = "does not explain the data"
THRESHOLD_PERCENT = 5.0
HOLDOUT_FRACTION = 0.2
WARMUP_TAUS = 3.0
_WARMUP_SHARE = 0.1    # the warm-up is at most this share of a record
_SMALLEST_STROKE = 0.05   # um: below it no actuator moves (aspifmu.csvio.PLAUSIBLE)
_TRY = ("try another structure (--n-play, --r, --c), an excitation that reverses at many "
        "depths and several frequencies (aspifmu excite), or {other}")
_OTHER = {False: "a quasi-static fit (--quasi-static) of data slow against tau",
          True: "a fit with dynamics (a time column) of data recorded faster than quasi-statically"}


def warmup_samples(n: int, dt: Optional[float], tau: Optional[float]) -> int:
    """Samples at the start of a record of n that eq87_error leaves out: the first, and
    with dynamics those within WARMUP_TAUS tau, at most a tenth of the record."""
    if dt is None or tau is None:
        return 1 if n > 1 else 0
    return max(1, min(int(math.ceil(WARMUP_TAUS * tau / dt)), int(_WARMUP_SHARE * n)))


def eq87_error(x: np.ndarray, x_model: np.ndarray, scale: float,
               starts: Sequence[int] = (0,), dt: Optional[float] = None,
               tau: Optional[float] = None) -> float:
    """``max |100 (x - x_model) / scale|`` in % over the samples after each record's warm-up
    (records begin at ``starts``; warmup_samples)."""
    keep = np.ones(x.size, dtype=bool)
    ends = list(starts[1:]) + [x.size]
    for a, b in zip(starts, ends, strict=True):
        keep[a:a + warmup_samples(b - a, dt, tau)] = False
    if not np.any(keep):
        keep[:] = True
    return float(100.0 * np.max(np.abs(x[keep] - x_model[keep])) / scale)


def family_mismatch(v: np.ndarray, x: np.ndarray) -> Optional[str]:
    """A sentence when the data have a shape the ASPI family cannot follow: a dead zone
    and then a saturation on currents of one sign (crossing zero by at most 2 % of their
    span; docs/parameter-file.md), told by the
    median displacement over ten bins of the current rising by less than a quarter of
    its largest rise in both the first and the last bin; None otherwise."""
    lo, hi = float(np.min(v)), float(np.max(v))
    # one sign: a current that crosses zero by no more than 2 % of its span (noise)
    slack = 0.02 * (hi - lo)
    if hi - lo <= 0.0 or (lo < -slack and hi > slack):
        return None
    edges = np.linspace(lo, hi, 11)
    idx = np.clip(np.digitize(v, edges) - 1, 0, 9)
    level = np.array([np.median(x[idx == i]) if np.any(idx == i) else np.nan for i in range(10)])
    if not np.all(np.isfinite(level)):
        return None
    steps = np.abs(np.diff(level))
    big = float(np.max(steps))
    if big <= 0.0 or not (steps[0] < 0.25 * big and steps[-1] < 0.25 * big):
        return None
    return ("the data look like a dead zone and then a saturation on currents of one sign, "
            "a shape the ASPI family cannot describe: after each reversal its branches start "
            "with the slope of the linear, shift and quadratic terms and only steepen as the "
            "plays engage, so they cannot be flat both in the dead zone and in the "
            "saturation; a model with a saturating output is needed")


def judge(validation_error: float, model_error: float, threshold: float,
          tau_identifiable: Optional[bool] = None, max_abs_x: Optional[float] = None,
          mismatch: Optional[str] = None, quasi_static: bool = False) -> "tuple[str, List[str]]":
    """(verdict, reasons): EXPLAINS with no reasons, or DOES_NOT_EXPLAIN with each reason,
    its numbers and what to try. tau_identifiable None (not computed) counts as true."""
    reasons = []
    if validation_error > threshold:
        reasons.append(f"validation error (eq. 87) {validation_error:.3g} % > threshold "
                       f"{threshold:g} % (fit error {model_error:.3g} %): "
                       + _TRY.format(other=_OTHER[bool(quasi_static)]))
        if mismatch:
            reasons.append(mismatch)
    if tau_identifiable is False:
        reasons.append("tau is not identifiable from these data (fit.tau_identifiable false: "
                       "its interval is too wide or touches a search bound); record an "
                       "excitation that separates the lag from the hysteresis (aspifmu "
                       "excite) or fit quasi-statically")
    if max_abs_x is not None and max_abs_x < _SMALLEST_STROKE:
        reasons.append(f"max |x| = {max_abs_x:.3g} um is below any actuator's stroke: the "
                       "displacement's unit is likely wrong (metres labelled um?); fix the "
                       "unit in the header")
    return (DOES_NOT_EXPLAIN, reasons) if reasons else (EXPLAINS, [])
