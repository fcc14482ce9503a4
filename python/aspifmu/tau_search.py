"""The search of the time constant tau in identification (docs/model.md §6), costing a
few Gram-matrix evaluations.

For a fixed tau the weights solve a non-negative least-squares problem on the work matrix
M(s) = [G_tau[C] | e^{-t/tau} | target], s = log tau, the regressors filtered by the exact
discretisation. Its residual f(s) = min_y ||A(s) y - b(s)||^2 is smooth in s, and by the
envelope theorem (the solution y is optimal, so its own change does not count)
f'(s) = 2 r . (A'(s) y - b'(s)), r = A y - b: the derivative of the residual at fixed y. The search

1. locates the minimum on a decimated copy of the data (every D-th sample, so that about
   ``COARSE_SAMPLES`` remain): a grid of 3 points per decade and bounded Brent;
2. follows it to the full data (through one intermediate level of about
   ``LEVEL_SAMPLES`` samples for large data sets): at each level it brackets a sign
   change of f' near the previous level's minimum and finds the root with Brent's
   method, each step two passes over the data: the Gram matrix of M(s), filtered and
   accumulated block by block without forming M (_core.filter_gram), and the residual
   formed directly as one series (so it keeps its digits however small it is) with its
   derivative (_core.filter_residual_slope).
"""
from __future__ import annotations

import math
from typing import Callable, Optional, Tuple

import numpy as np
from scipy.linalg import solve_triangular
from scipy.optimize import brentq, minimize_scalar, nnls

from . import _core

__all__ = ["gram_nnls", "DynamicFit", "search_log_tau", "level_steps", "COARSE_SAMPLES",
           "LEVEL_SAMPLES"]

COARSE_SAMPLES = 8_000      # samples of the coarse search
LEVEL_SAMPLES = 100_000     # samples of an intermediate level (larger data sets)
_GRID_PER_DECADE = 3
_COARSE_XTOL = 1e-3    # the coarse minimum's tolerance on log tau
_BRACKET = 0.01        # margin of the first fine bracket in log tau (1 %)
_LEVEL_MARGIN = 1e-3   # margin of the later brackets
_LEVEL_XTOL = 1e-5     # root tolerance on log tau of an intermediate level
_ROOT_XTOL = 1e-8      # root tolerance on log tau on the full data (tau to 1e-8 relative)


def gram_nnls(W: np.ndarray, free: Optional[int] = None) -> Tuple[np.ndarray, float]:
    """min ||A y - b|| over y >= 0 (y[free] of either sign) from the Gram matrix W of
    [A | b]; returns (y, the residual norm as the Gram gives it, which loses digits when
    it is tiny against |b|). None for y when the Gram matrix is not numerically positive
    definite."""
    k = W.shape[0] - 1
    diag = np.diag(W)[:k]
    # a column that never moves (e.g. a threshold out of range) gets weight exactly 0
    keep = np.flatnonzero(diag != 0.0)
    G, c, bb = W[np.ix_(keep, keep)], W[keep, k], W[k, k]
    scale = np.sqrt(diag[keep])
    Gs = G / np.outer(scale, scale)
    try:
        L = np.linalg.cholesky(Gs)
    except np.linalg.LinAlgError:
        return None, float("nan")
    qb = solve_triangular(L, c / scale, lower=True, check_finite=False)
    R = L.T
    pair = None if free is None or diag[free] == 0.0 else int(np.searchsorted(keep, free))
    if pair is not None:
        R = np.column_stack([R, -R[:, pair]])
    z, rnorm = nnls(R, qb, maxiter=50 * (R.shape[1] + 1))
    if pair is not None:
        z[pair] -= z[-1]
        z = z[:-1]
    y = np.zeros(k)
    y[keep] = z / scale
    return y, float(np.sqrt(max(bb - qb @ qb, 0.0) + rnorm * rnorm))


class DynamicFit:
    """The work matrix M(s) of the tau search, its Gram matrix and the slope in s = log tau.

    C: regressors (n, n_weights); x: the data; p0_min: the lower bound of p0 (the target
    is x - p0_min G_tau[v]); x0: the initial displacement, None to identify it (then one
    more column, e^{-t/tau}, whose weight has either sign)."""

    def __init__(self, C: np.ndarray, x: np.ndarray, dt: float, p0_min: float,
                 x0: Optional[float]):
        self.C, self.x, self.dt, self.p0_min, self.x0 = C, x, dt, p0_min, x0
        self.nw = C.shape[1]
        self.k = self.nw + (1 if x0 is None else 0)
        self.free = self.nw if x0 is None else None
        # M = Z T for the columns Z = [G_tau[C] | e^{-t/tau} | x] of _core.filter_gram
        T = np.zeros((self.nw + 2, self.k + 1))
        T[:self.k, :self.k] = np.eye(self.k)
        T[self.nw + 1, self.k] = 1.0
        T[0, self.k] = -p0_min
        if x0 is not None:
            T[self.nw, self.k] = -x0
        self.T = T

    def fill(self, s: float) -> np.ndarray:
        """M(s) itself (n, k + 1), Fortran order, for a QR of the final fit."""
        nw, k = self.nw, self.k
        tau = math.exp(s)
        M = np.empty((self.x.size, k + 1), order="F")
        _core.filter_columns(self.dt, tau, 0.0, self.C, out=M[:, :nw])
        decay = _core.decay_series(self.dt, tau, M.shape[0])
        M[:, k] = self.x - self.p0_min * M[:, 0]
        if self.x0 is None:
            M[:, nw] = decay
        else:
            M[:, k] -= self.x0 * decay
        return M

    def gram(self, s: float) -> np.ndarray:
        """The Gram matrix M(s)^T M(s), in one pass over the data (M is never formed)."""
        T = self.T
        return T.T @ _core.filter_gram(self.dt, math.exp(s), self.C, self.x) @ T

    def cost(self, s: float) -> float:
        """The residual norm at s (from the Gram matrix)."""
        y, cost = gram_nnls(self.gram(s), self.free)
        return cost if y is not None else float("inf")

    def slope(self, s: float) -> float:
        """f'(s) of the squared residual, the weights y solved from the Gram matrix.

        With y fixed the residual is one filtered series, r = G_tau[C w] + c e^{-t/tau} - x
        (w: the regressor weights with p0_min added back, c: x0 or its weight), which
        _core.filter_residual_slope forms with its derivative in s in one pass over C."""
        y, _cost = gram_nnls(self.gram(s), self.free)
        if y is None:
            return float("nan")
        w = y[:self.nw].copy()
        w[0] += self.p0_min
        c = y[self.nw] if self.x0 is None else self.x0
        _rr, rdr = _core.filter_residual_slope(self.dt, math.exp(s), self.C, w, c, self.x)
        return 2.0 * rdr


def level_steps(n: int):
    """The decimation steps of the search's levels for n samples, coarsest first, ending
    with 1 (the full data): about COARSE_SAMPLES, then about LEVEL_SAMPLES if that is
    still well below n."""
    steps = [max(1, n // COARSE_SAMPLES)]
    if n >= 4 * LEVEL_SAMPLES:
        steps.append(n // LEVEL_SAMPLES)
    steps.append(1)
    return steps


def _coarse_minimum(cost: Callable[[float], float], lo: float, hi: float) -> float:
    """The grid of 3 points per decade, then bounded Brent in the best cell (on the offset
    from the cell's start, and on the squared residual, smooth at the minimum)."""
    n_grid = max(3, int(np.ceil((hi - lo) / np.log(10) * _GRID_PER_DECADE)) + 1)
    grid = np.linspace(lo, hi, n_grid)
    costs = np.array([cost(g) for g in grid])
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    best = minimize_scalar(lambda s: cost(a + s) ** 2, bounds=(0.0, b - a), method="bounded",
                           options={"xatol": _COARSE_XTOL, "maxiter": 200})
    return a + float(best.x) if np.sqrt(best.fun) <= costs[i] else float(grid[i])


def _root(fit: DynamicFit, a: float, b: float, lo: float, hi: float, xtol: float) -> float:
    """The root of fit's slope, bracketed from [a, b] (widened fourfold until the slope
    changes sign; a bound where the minimum is held there)."""
    seen = {}

    def slope(s):
        if s not in seen:
            seen[s] = fit.slope(s)
        return seen[s]
    mid = 0.5 * (a + b)
    a, b = max(lo, a), min(hi, b)
    ga, gb = slope(a), slope(b)
    while not (ga < 0.0 < gb):
        if not (np.isfinite(ga) and np.isfinite(gb)):
            return min((lo, mid, hi), key=fit.cost)
        if ga >= 0.0 and a <= lo:
            return lo
        if gb <= 0.0 and b >= hi:
            return hi
        if ga >= 0.0:
            a = max(lo, mid - 4.0 * (mid - a))
            ga = slope(a)
        if gb <= 0.0:
            b = min(hi, mid + 4.0 * (b - mid))
            gb = slope(b)
    return float(brentq(slope, a, b, xtol=xtol, rtol=4 * np.finfo(float).eps))


def search_log_tau(levels, lo: float, hi: float) -> float:
    """log tau minimising the residual of ``levels[-1]`` (the full data) in [lo, hi].

    levels: DynamicFits from the most decimated to the full data. The minimum is located
    on the first, then followed from level to level. A level that keeps every D-th
    sample holds each over D samples, which reads the data as delayed and puts its tau
    low by about (D - 1) dt / tau in log tau: each bracket is placed by that shift."""
    s = _coarse_minimum(levels[0].cost, lo, hi)
    margin = _BRACKET
    for i in range(1, len(levels)):
        shift = max(0.0, levels[i - 1].dt - levels[i].dt) / math.exp(s)
        last = i == len(levels) - 1
        s = _root(levels[i], s + 0.45 * shift - margin, s + 0.95 * shift + margin, lo, hi,
                  _ROOT_XTOL if last else _LEVEL_XTOL)
        margin = _LEVEL_MARGIN
    return s
