"""A fit held monotone over the data's currents (docs/parameter-file.md, "What the FMUs
get from it").

The controller inverts the model, which needs it to increase with the current while the
memory is frozen; above v+ = (p0 + sum_{c_j >= 1} q_j c_j) / (2 g1)
(aspifmu.paramfile.monotone_limit) it folds back, and the controller's current limit
is cut there. An unconstrained fit of data that bend over (a saturating actuator) may
put v+ inside the data's range: the controller then could not reach currents the
actuator was driven with. ``identify(..., monotone_to=V)`` keeps v+ >= V: the bound is
linear in the weights, 2 V g1 <= p0 + sum_{c_j >= 1} q_j c_j, and when the unconstrained
solution breaks it the constrained least-squares solution (a convex problem) lies on
it, g1 = (p0 + sum q_j c_j) / (2 V). Substituting that g1 (``monotone_map``) leaves a
non-negative least-squares problem in the other weights, solved as before.
"""
from __future__ import annotations

import math

import numpy as np

__all__ = ["monotone_map", "check_monotone_to"]


def monotone_map(n_play: int, c, v_plus: float) -> np.ndarray:
    """T (n_weights, n_weights - 1) with Lambda = T y: the weights [p0, p, q, g1, g2] from
    those without g1, g1 = (p0 + sum_{c_j >= 1} q_j c_j) / (2 v_plus)."""
    c = np.asarray(c, dtype=float)
    n = 1 + n_play + c.size + 2
    g1 = n - 2
    keep = [i for i in range(n) if i != g1]
    T = np.zeros((n, n - 1))
    T[keep, np.arange(n - 1)] = 1.0
    T[g1, 0] = 1.0 / (2.0 * v_plus)
    T[g1, 1 + n_play + np.flatnonzero(c >= 1.0)] = c[c >= 1.0] / (2.0 * v_plus)
    return T


def check_monotone_to(value) -> float:
    """monotone_to as a float > 0 (ValueError naming it otherwise)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = float("nan")
    if not (math.isfinite(v) and v > 0.0):
        raise ValueError(f"monotone_to = {value!r}: a current in A, finite and > 0")
    return v
