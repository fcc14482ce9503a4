"""The saturation bound R1 fitted when the data saturate (docs/parameter-file.md,
"The saturation bound R1").

The model's shift part saturates, H = R1 sat(S / R1) with S = sum q Psi + g
(docs/model.md §2). With R1 = 100 um (the paper's, kept by identify) it never acts on an actuator of a
few tens of um. For a fixed R1 the fit is a non-negative least-squares problem once it
is known which samples saturate: there H contributes the constant +-R1 and its columns
drop out. ``fit_R1`` alternates the two (samples with ``|S| >= R1`` from the weights, the
weights by NNLS with those samples saturated) until the set of saturated samples stops
changing, and searches log R1 like tau, on a decimated copy of the data (at most
``SEARCH_SAMPLES`` samples): a look at three bounds (0.8, 0.5 and 0.3 of the largest
``|S|`` of the fit without saturation, above which R1 acts nowhere) that must gain half of
``GAIN`` already, then a grid of ``GRID`` points between ``LOWEST_SHARE`` times ``max|x|`` and
that largest ``|S|``, then bounded Brent in the best cell. The data **saturate** when the
best R1 acts (lies below the largest ``|S|``) and lowers the residual norm by at least
``GAIN`` (a tenth) against R1 = 100; only then is R1 kept and the weights refitted with
it on all the data. With dynamics tau stays the one of the fit without saturation. The
alternation finds a consistent set of saturated samples, not always the best one: on
data of the model with R1 acting it finds R1 to about 1 % (tests/test_saturation.py).
"""
from __future__ import annotations

import math
from dataclasses import replace
from typing import List, Optional, Sequence, Tuple

import numpy as np
from scipy.optimize import minimize_scalar
from threadpoolctl import threadpool_limits

from . import _core
from .fitting import IdentificationReport, _nnls_work
from .monotone import monotone_map
from .paramfile import monotone_limit
from .params import AspiParameters
from .records import MultiFit
from .tau_search import DynamicFit
from .verdict import eq87_error

__all__ = ["fit_R1", "GRID", "LOWEST_SHARE", "SEARCH_SAMPLES", "GAIN"]

GRID = 10
LOWEST_SHARE = 0.02
SEARCH_SAMPLES = 10_000
GAIN = 0.1
_ITERATIONS = 12
_PROBES = (0.8, 0.5, 0.3)     # shares of the largest |S| looked at first
_PROBE_ITERATIONS = 3
_XTOL = 0.01     # on log R1


class _Problem:
    """The records (decimated by d) and what a fixed-R1 fit of them needs."""

    def __init__(self, aspi: AspiParameters, vs, xs, dt, tau, x0s, p0_min, T, d):
        self.vs = [np.ascontiguousarray(v[::d]) for v in vs]
        self.xs = [np.ascontiguousarray(x[::d]) for x in xs]
        n_w = aspi.core().n_regressors
        self.Cs = [np.asfortranarray(_core.regressors(aspi.core(), v)[:, :n_w]) for v in self.vs]
        self.n_p = 1 + aspi.n_play
        self.dt = None if dt is None else dt * d
        self.tau, self.x0s, self.p0_min, self.T = tau, x0s, p0_min, T
        self.n_solve = n_w if T is None else T.shape[1]

    def solve(self, R1: float, lam: np.ndarray, iterations: int = _ITERATIONS):
        """(weights, each record's x0, residual norm) at R1, from the weights lam."""
        best = None
        mask = None
        for _ in range(iterations):
            S = [C[:, self.n_p:] @ lam[self.n_p:] for C in self.Cs]
            new = [np.where(s >= R1, 1.0, np.where(s <= -R1, -1.0, 0.0)) for s in S]
            if mask is not None and all(np.array_equal(a, b) for a, b in zip(mask, new, strict=True)):
                break
            mask = new
            lam, x0s = self._weights(R1, mask)
            cost = self.residual(R1, lam, x0s)
            if best is None or cost < best[2]:
                best = (lam, x0s, cost)
        return best

    def _weights(self, R1, mask) -> Tuple[np.ndarray, List[Optional[float]]]:
        cols, targets = [], []
        for C, m, x in zip(self.Cs, mask, self.xs, strict=True):
            M = C.copy(order="F")
            M[m != 0.0, self.n_p:] = 0.0
            cols.append(np.asfortranarray(M if self.T is None else M @ self.T))
            drive = R1 * m
            targets.append(x - (drive if self.dt is None else
                                _core.filter_first_order(self.dt, self.tau, 0.0, drive)))
        shift0 = np.zeros(self.n_solve)
        shift0[0] = self.p0_min
        if self.dt is None:
            W = np.empty((sum(x.size for x in targets), self.n_solve + 1), order="F")
            row = 0
            for M, b in zip(cols, targets, strict=True):
                W[row:row + b.size, :self.n_solve] = M
                W[row:row + b.size, self.n_solve] = b - self.p0_min * M[:, 0]
                row += b.size
            y, _ = _nnls_work(W)
            x0s: List[Optional[float]] = [None] * len(cols)
        else:
            parts = [DynamicFit(M, b, self.dt, self.p0_min, x0)
                     for M, b, x0 in zip(cols, targets, self.x0s, strict=True)]
            fit = MultiFit(parts) if len(parts) > 1 else parts[0]
            s = math.log(self.tau)
            y = fit.weights(s)
            if y is None:
                y, _ = _nnls_work(fit.fill(s), fit.free)
            if len(parts) > 1:
                x0s = fit.split(y)
            else:
                x0s = [float(y[self.n_solve]) if self.x0s[0] is None else self.x0s[0]]
        lam = y[:self.n_solve] + shift0
        return (lam if self.T is None else self.T @ lam), x0s

    def predict(self, R1, lam, x0s) -> List[np.ndarray]:
        out = []
        for C, x0 in zip(self.Cs, x0s, strict=True):
            u = C[:, :self.n_p] @ lam[:self.n_p] + R1 * np.clip(C[:, self.n_p:] @ lam[self.n_p:] / R1, -1, 1)
            out.append(u if self.dt is None else _core.filter_first_order(self.dt, self.tau, x0, u))
        return out

    def residual(self, R1, lam, x0s) -> float:
        return math.sqrt(sum(float(np.sum((x - p) ** 2))
                             for x, p in zip(self.xs, self.predict(R1, lam, x0s), strict=True)))


def _weights_of(aspi: AspiParameters) -> np.ndarray:
    return np.concatenate(([aspi.p0], aspi.p, aspi.q, [aspi.g1, aspi.g2]))


def fit_R1(aspi: AspiParameters, report: IdentificationReport, vs: Sequence[np.ndarray],
           xs: Sequence[np.ndarray], dt: Optional[float], p0_min: float,
           monotone_to: Optional[float] = None) -> Tuple[AspiParameters, IdentificationReport, bool]:
    """The module docstring's search from the fit (aspi, report) of the records (vs, xs)
    without saturation; monotone_to: the current the model must stay monotone up to
    (aspifmu.monotone; g1 held at its bound when the fit was, or when the fit with R1
    would break it). Returns (aspi, report, whether R1 was fitted): unchanged when the
    data do not saturate. BLAS on one thread, as in identify."""
    T = monotone_map(aspi.n_play, aspi.c, monotone_to) if report.monotone_bound else None
    with threadpool_limits(limits=1, user_api="blas"):
        return _fit_R1(aspi, report, vs, xs, dt, p0_min, T, monotone_to)


def _fit_R1(aspi, report, vs, xs, dt, p0_min, T, monotone_to):
    """fit_R1 on one BLAS thread."""
    total = sum(v.size for v in vs)
    d = max(1, int(math.ceil(total / SEARCH_SAMPLES)))
    x0s = [None] * len(vs)   # identified, as in the fit without saturation
    coarse = _Problem(aspi, vs, xs, dt, report.tau, x0s, p0_min, T, d)
    lam0 = _weights_of(aspi)
    S_max = max(float(np.max(np.abs(C[:, coarse.n_p:] @ lam0[coarse.n_p:]))) for C in coarse.Cs)
    x_max = max(float(np.max(np.abs(x))) for x in xs)
    lo = LOWEST_SHARE * x_max
    if not S_max > lo:
        return aspi, report, False
    base = coarse.solve(aspi.R1, lam0)[2]
    # a cheap look first: saturating data gain already from a bound a little below |S|
    probes = [share * S_max for share in _PROBES if share * S_max > lo]
    if not probes or min(coarse.solve(R1, lam0, _PROBE_ITERATIONS)[2]
                         for R1 in probes) > (1.0 - 0.5 * GAIN) * base:
        return aspi, report, False
    grid = np.linspace(math.log(lo), math.log(S_max), GRID)
    costs = [coarse.solve(math.exp(g), lam0)[2] for g in grid]
    i = int(np.argmin(costs))
    a, b = grid[max(i - 1, 0)], grid[min(i + 1, GRID - 1)]
    found = minimize_scalar(lambda g: coarse.solve(math.exp(g), lam0)[2], bounds=(a, b),
                            method="bounded", options={"xatol": _XTOL})
    log_R1, cost = (float(found.x), float(found.fun)) if found.fun < costs[i] else (grid[i], costs[i])
    # saturating: a bound that acts (below the largest |S|) and a tenth off a residual that
    # is more than rounding
    floor = 1e-9 * math.sqrt(sum(float(np.sum(x ** 2)) for x in coarse.xs))
    if not (cost <= (1.0 - GAIN) * base and base > floor and log_R1 < grid[-1] - _XTOL):
        return aspi, report, False
    R1 = float(math.exp(log_R1))
    full = _Problem(aspi, vs, xs, dt, report.tau, x0s, p0_min, T, 1)
    fitted, x0_hat = _final(aspi, full, R1, lam0)
    if T is None and monotone_to is not None and monotone_limit(fitted) < monotone_to:
        full = _Problem(aspi, vs, xs, dt, report.tau, x0s, p0_min,
                        monotone_map(aspi.n_play, aspi.c, monotone_to), 1)
        fitted, x0_hat = _final(aspi, full, R1, lam0)
        report = replace(report, monotone_bound=True)
    return fitted, _report(report, full, fitted, x0_hat, p0_min), True


def _final(aspi: AspiParameters, problem: _Problem, R1: float, lam0):
    """The model with R1 and its weights solved on ``problem``, and each record's x0."""
    lam, x0_hat, _cost = problem.solve(R1, lam0)
    n_p, n_q = 1 + aspi.n_play, aspi.n_shift
    return aspi.replace(p0=float(lam[0]), p=lam[1:n_p], q=lam[n_p:n_p + n_q],
                        g1=float(lam[-2]), g2=float(lam[-1]), R1=R1), x0_hat


def _report(report, problem: _Problem, aspi: AspiParameters, x0s, p0_min) -> IdentificationReport:
    """The report of the fit with R1: its prediction and errors (eq. 87 as identify)."""
    x = np.concatenate(problem.xs)
    x_model = np.concatenate(problem.predict(aspi.R1, _weights_of(aspi), x0s))
    err = x - x_model
    xmax = float(np.max(np.abs(x)))
    rms = float(np.sqrt(np.mean(err ** 2)))
    return replace(report, model_error_percent=eq87_error(x, x_model, xmax, report.record_starts,
                                                          problem.dt, problem.tau),
                   rms_error=rms, rms_error_percent=100.0 * rms / xmax,
                   residual_norm=float(np.linalg.norm(err)), x0=x0s[0],
                   x0_records=x0s if report.x0_records is not None else None,
                   p0_at_bound=bool(aspi.p0 <= p0_min * (1.0 + 1e-9)), saturation_active=True,
                   x_model=x_model, e_m=100.0 * err / xmax)
