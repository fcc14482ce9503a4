"""The search of the time constant tau in identification (docs/model.md §6), costing a
few Gram-matrix evaluations.

For a fixed tau the weights solve a non-negative least-squares problem on the work matrix
M(s) = [G_tau[C] | e^{-t/tau} | target], s = log tau, the regressors filtered by the exact
discretisation. Its residual f(s) = min_y ||A(s) y - b(s)||^2 is smooth in s, and by the
envelope theorem (the solution y is optimal, so its own change does not count)
f'(s) = 2 r . (A'(s) y - b'(s)), r = A y - b: the derivative of the residual at fixed y.

One evaluation of f' costs two passes over the data and never forms M: the Gram matrix
of M(s), its rows filtered and accumulated block by block (_core.filter_gram), gives y by
NNLS on a small system; the residual with its derivative is then formed directly as one
series (_core.filter_residual_slope), so it keeps its digits however small it is. The
search

1. locates the minimum on a decimated copy of the data (every D-th sample, so that about
   ``COARSE_SAMPLES`` remain): a grid of 3 points per decade (the Gram residual only),
   then the root of f' in the best cell by Newton and secant steps from the vertex of
   the parabola through the cell's three points;
2. follows it to the full data (through one intermediate level of about
   ``LEVEL_SAMPLES`` samples for large data sets): at each level a Newton step from the
   previous level's minimum moved by the expected decimation shift, with the previous
   curvature scaled to the new sample count, then secant steps until the next step is
   below the level's tolerance: about three evaluations of f' per level, the last one's
   weights being the fit's. Where those steps leave the bounds or f' is not increasing,
   the level brackets a sign change of f' and finds the root with Brent's method.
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
_COARSE_XTOL = 1e-4    # the coarse minimum's tolerance on log tau
_BRENT_XTOL = 1e-3     # the same for bounded Brent where the secant steps do not apply
_SHIFT_FACTOR = 0.7    # the expected shift of the minimum between levels, of (D - 1) dt / tau
_PROBE = 1e-3          # the first step in log tau where no curvature is known
_SECANT_STEPS = 12     # slope evaluations before a level falls back to bracketing
_BRACKET = 0.01        # margin of the first fine bracket in log tau (1 %)
_LEVEL_MARGIN = 1e-3   # margin of the later brackets
_LEVEL_XTOL = 1e-5     # root tolerance on log tau of an intermediate level
_ROOT_XTOL = 1e-8      # root tolerance on log tau on the full data (tau to 1e-8 relative)


def gram_nnls(W: np.ndarray, free=None) -> Tuple[np.ndarray, float]:
    """min ||A y - b|| over y >= 0 (y[free] of either sign; free an index or a sequence
    of them) from the Gram matrix W of [A | b]; returns (y, the residual norm as the Gram
    gives it, which loses digits when it is tiny against ``|b|``). None for y when the
    Gram matrix is not numerically positive definite."""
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
    free = [] if free is None else np.atleast_1d(free)
    pairs = [int(np.searchsorted(keep, j)) for j in free if diag[j] != 0.0]
    if pairs:
        R = np.column_stack([R, -R[:, pairs]])
    z, rnorm = nnls(R, qb, maxiter=50 * (R.shape[1] + 1))
    if pairs:
        z[pairs] -= z[len(keep):]
        z = z[:len(keep)]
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
        self._solved = (None, None)   # (s, y) of the last slope evaluation

    def weights(self, s: float) -> Optional[np.ndarray]:
        """The NNLS solution y at s (that of the last slope evaluation when it was at s);
        None when the Gram matrix is not numerically positive definite."""
        if self._solved[0] == s:
            return self._solved[1]
        return gram_nnls(self.gram(s), self.free)[0]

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
        self._solved = (s, y)
        if y is None:
            return float("nan")
        return self.residual_slope(s, y)

    def residual_slope(self, s: float, y: np.ndarray) -> float:
        """f'(s) of the squared residual at fixed unknowns y (this fit's layout)."""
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


def _coarse_minimum(fit: DynamicFit, lo: float, hi: float) -> Tuple[float, Optional[float]]:
    """The grid of 3 points per decade, then the slope's root in the best cell by
    _secant_root from the vertex of the parabola through the cell's three squared
    residuals; bounded Brent on the squared residual (smooth at the minimum) where the
    best point is an end of the grid or the secant steps leave the cell. Returns the
    minimum and the curvature of the squared residual there (None after Brent)."""
    n_grid = max(3, int(np.ceil((hi - lo) / np.log(10) * _GRID_PER_DECADE)) + 1)
    grid = np.linspace(lo, hi, n_grid)
    costs = np.array([fit.cost(g) for g in grid])
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    if 0 < i < grid.size - 1 and np.all(np.isfinite(costs[i - 1:i + 2])):
        f_a, f_i, f_b = costs[i - 1:i + 2] ** 2
        h = grid[1] - grid[0]
        second = f_a - 2.0 * f_i + f_b
        if second > 0.0:
            vertex = grid[i] - 0.5 * h * (f_b - f_a) / second
            found = _secant_root(fit.slope, vertex, second / h ** 2, a, b, _COARSE_XTOL)
            if found is not None:
                return found
    best = minimize_scalar(lambda s: fit.cost(a + s) ** 2, bounds=(0.0, b - a),
                           method="bounded", options={"xatol": _BRENT_XTOL, "maxiter": 200})
    return (a + float(best.x) if np.sqrt(best.fun) <= costs[i] else float(grid[i])), None


def _secant_root(slope: Callable[[float], float], s: float, curvature: Optional[float],
                 lo: float, hi: float, xtol: float) -> Optional[Tuple[float, float]]:
    """The root of the slope f' from s: a Newton step with the given curvature f'' (a
    probe of _PROBE downhill when None), then secant steps, until the next step would
    be at most xtol; returns (that last evaluated point, the secant's f'' there).

    None when a step leaves [lo, hi], f' is not finite, does not increase between two
    points (no convex minimum here) or has not converged in _SECANT_STEPS evaluations:
    the caller then brackets. Near the root each step's error is about f'''/(2 f'')
    times the product of the two previous errors, so from a start within 1e-3 it takes
    about three evaluations to reach 1e-8."""
    g = slope(s)
    previous = None
    for _ in range(_SECANT_STEPS):
        if not np.isfinite(g):
            return None
        if previous is not None:
            curvature = (g - previous[1]) / (s - previous[0])
            if not (np.isfinite(curvature) and curvature > 0.0):
                return None
        if curvature is None:
            step = -math.copysign(_PROBE, g)
        else:
            step = -g / curvature
            if abs(step) <= xtol:
                return s, curvature
        previous = (s, g)
        s += step
        if not lo <= s <= hi:
            return None
        g = slope(s)
    return None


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
    low by about (0.7 +- 0.25) (D - 1) dt / tau in log tau: each level starts from the
    previous minimum moved by 0.7 of that shift, with the previous curvature scaled by
    the ratio of the sample counts (the squared residual is a sum over the samples), and
    brackets within the spread of the shift if the secant steps do not converge."""
    s, curvature = _coarse_minimum(levels[0], lo, hi)
    margin = _BRACKET
    for i in range(1, len(levels)):
        fit = levels[i]
        shift = max(0.0, levels[i - 1].dt - fit.dt) / math.exp(s)
        xtol = _ROOT_XTOL if i == len(levels) - 1 else _LEVEL_XTOL
        if curvature is not None:
            curvature *= fit.x.size / levels[i - 1].x.size
        start = min(max(s + _SHIFT_FACTOR * shift, lo), hi)
        found = _secant_root(fit.slope, start, curvature, lo, hi, xtol)
        if found is None:
            s = _root(fit, s + 0.45 * shift - margin, s + 0.95 * shift + margin, lo, hi, xtol)
            curvature = None
        else:
            s, curvature = found
        margin = _LEVEL_MARGIN
    return s
