"""The time constant tau with its interval, robust to model error (docs/parameter-file.md,
"tau and its interval").

**Weighting: prewhitening.** When the fitted structure cannot reproduce the actuator,
the residual of the least-squares fit is not the sensor's white noise but a smooth
model error, correlated over many samples, and tau takes whatever lag best fits that
error. After the ordinary search (aspifmu.tau_search) the lag-1 autocorrelation rho of
its residual is measured; when rho >= RHO_MIN (and the residual is more than EXACT =
1e-6 of the data in rms: a fit exact to the data's digits has no model error for tau
to absorb), tau is searched again on the
prewhitened problem (Cochrane-Orcutt: every series z, data and regressors, replaced by
z[i] - rho z[i-1], the generalised least squares of an AR(1) error). The filter commutes
with the lag's discretisation, so the prewhitened problem is of the same form
(its free response has another weight, so x0 is always free there). It weighs each part
of the data by its rate of change: the quasi-static stretches, where the lag hardly
acts and the model error is largest, count little; the fast ones, where the lag
dominates, count most. The weights are then the ordinary least-squares fit at that tau.

**Interval.** The residual f(s) = ||r||^2 of the problem tau was found on (s = log tau)
is profiled: with Gaussian errors of unknown variance, the likelihood-ratio statistic of
a tau is n_eff ln(f(s) / f_min), and the 95 % interval is where it is at most
LR_LEVEL = 3.84 (chi-squared, one degree of freedom):
f(s) <= f_min exp(LR_LEVEL / n_eff). n_eff = n (1 - rho_r) / (1 + rho_r) corrects the
sample count for the correlation left in that residual (rho_r its lag-1 autocorrelation,
taken >= 0: an AR(1) sequence of n samples carries that many independent ones). The
ends are found from the curvature of f at the minimum (the search's last secant), then a
few residual evaluations on the full data (regula falsi). ``tau_identifiable`` is False
when tau_hi / tau_lo > IDENTIFIABLE_RATIO or the interval reaches a bound of the search.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from .records import MultiFit
from .tau_search import DynamicFit, search_log_tau

__all__ = ["TauEstimate", "estimate_tau", "lag1_correlation", "RHO_MIN", "F_LEVEL",
           "BLOCKS", "IDENTIFIABLE_RATIO"]

RHO_MIN = 0.5             # prewhiten when the residual's lag-1 autocorrelation reaches it
EXACT = 1e-6              # ... and its rms exceeds this fraction of the data's
BLOCKS = 20               # blocks of the score's variance (batch means)
F_LEVEL = 4.380749        # F(1, BLOCKS - 1) 95 % quantile (t(0.975, 19)^2)
IDENTIFIABLE_RATIO = 1.5  # tau_hi / tau_lo above which tau counts as not identifiable
_END_XTOL = 1e-3          # tolerance of an interval end in log tau (or 1 % of its distance)
_END_STEPS = 8            # residual evaluations per end at most (beyond the bracket)
_END_FTOL = 0.1           # an end where f is this fraction of the margin off is taken
_BOUND_ATOL = 1e-9        # an end this close to a search bound touches it


@dataclass
class TauEstimate:
    """log_tau: the estimate; interval: (log tau_lo, log tau_hi); rho: the prewhitening
    coefficient (0 when the ordinary fit was kept); n_eff: the effective sample count of
    the interval; at_bound: the interval reaches a search bound; profile: the (log tau,
    f) pairs evaluated on the full data, sorted."""

    log_tau: float
    interval: Tuple[float, float]
    rho: float
    n_eff: float
    at_bound: bool
    profile: List[Tuple[float, float]] = field(default_factory=list)

    @property
    def identifiable(self) -> bool:
        lo, hi = self.interval
        return bool(not self.at_bound and math.exp(hi - lo) <= IDENTIFIABLE_RATIO)


def lag1_correlation(r: np.ndarray) -> float:
    """sum r[i] r[i-1] / sum r[i]^2 (0 for a zero series)."""
    rr = float(r @ r)
    return float(r[1:] @ r[:-1]) / rr if rr > 0.0 else 0.0


def _weights(fit: DynamicFit, s: float, solve: Optional[Callable]) -> np.ndarray:
    """fit's NNLS solution at s: from the Gram matrix, else from solve(fit, s)."""
    y = fit.weights(s)
    if y is None and solve is not None:
        y = solve(fit, s)
    if y is None:
        raise ValueError("identify: the regressors are linearly dependent at this tau "
                         "(use fewer or other thresholds r)")
    return y


def _part_residual(fit: DynamicFit, s: float, y: np.ndarray, h: float):
    """One record's residual at its unknowns y (and its derivative in s if h > 0)."""
    w = y[:fit.nw].copy()
    w[0] += fit.p0_min
    c = y[fit.nw] if fit.x0 is None else fit.x0
    u = np.ascontiguousarray(fit.C @ w)

    def series(t):
        tau = math.exp(t)
        return (_core.filter_first_order(fit.dt, tau, 0.0, u)
                + c * _core.decay_series(fit.dt, tau, fit.x.size) - fit.x)
    if h <= 0.0:
        return series(s), None
    return series(s), (series(s + h) - series(s - h)) / (2.0 * h)


def _residual(fit, s: float, solve: Optional[Callable] = None, h: float = 0.0):
    """The residual series r of fit's NNLS solution at s (model minus data, the records
    one after the other) and, when h > 0, its derivative in s at fixed weights (central
    difference of step h)."""
    y = _weights(fit, s, solve)
    if not isinstance(fit, MultiFit):
        r, dr = _part_residual(fit, s, y, h)
        return r if h <= 0.0 else (r, dr)
    pieces = [_part_residual(p, s, fit._own(y, i), h) for i, p in enumerate(fit.parts)]
    r = np.concatenate([a for a, _ in pieces])
    return r if h <= 0.0 else (r, np.concatenate([d for _, d in pieces]))


def _prewhitened(fit, rho: float):
    """fit with every series z replaced by z[i] - rho z[i-1], record by record (z[0] kept
    for the regressors, whose filtered row 0 is 0 anyway; 0 for the data, the free
    response's weight then being free)."""
    if isinstance(fit, MultiFit):
        return MultiFit([_prewhitened(p, rho) for p in fit.parts])
    C = np.empty_like(fit.C, order="F")
    x = np.empty_like(fit.x)
    for dst, src in ((C, fit.C), (x, fit.x)):  # no temporary of the data's size
        np.multiply(src[:-1], -rho, out=dst[1:])
        dst[1:] += src[1:]
        dst[0] = src[0]
    x[0] = 0.0
    return DynamicFit(C, x, fit.dt, fit.p0_min, None)


def _end(cost, s0: float, f0: float, threshold: float, step: float, bound: float,
         seen: list) -> Tuple[float, bool]:
    """Where cost(s)^2 crosses threshold going from s0 (the minimum, f0) towards bound,
    the first try `step` away; (the end, whether it is the bound). The root is sought on
    q(s) = sqrt(f(s) - f0), which is linear in |s - s0| where f is quadratic: the
    secant through the minimum then lands on the end at once."""
    target = math.sqrt(threshold - f0)

    def q(s):
        value = cost(s) ** 2
        seen.append((s, value))
        return math.sqrt(max(value - f0, 0.0)) if np.isfinite(value) else math.inf
    direction = math.copysign(1.0, bound - s0)
    xtol = min(_END_XTOL, 0.01 * step)
    a, qa = s0, 0.0
    b = s0 + direction * step
    while True:
        if direction * (b - bound) >= 0.0:
            b = bound
        qb = q(b)
        if qb >= target:
            break
        if b == bound:
            return bound, True
        grow = min(4.0, 1.2 * target / qb) if qb > 0.0 else 4.0
        a, qa, b = b, qb, s0 + grow * (b - s0)
    if not np.isfinite(qb):
        return b, b == bound
    side = 0   # Illinois regula falsi on q - target
    for _ in range(_END_STEPS):
        if abs(b - a) <= xtol or abs(qb - target) <= 0.5 * _END_FTOL * target:
            return b, False
        m = b - (qb - target) * (b - a) / (qb - qa)
        qm = q(m)
        if qm >= target:
            b, qb = m, qm
            if side == -1:
                qa = target + 0.5 * (qa - target)
            side = -1
        else:
            a, qa = m, qm
            if side == 1:
                qb = target + 0.5 * (qb - target)
            side = 1
        if abs(qm - target) <= 0.5 * _END_FTOL * target:
            return m, False
    return 0.5 * (a + b), False


def estimate_tau(levels: Sequence[DynamicFit], s: float, lo: float, hi: float,
                 solve: Optional[Callable] = None) -> TauEstimate:
    """The estimate and interval of the module docstring, from the ordinary search's
    levels (most decimated first, the full data last) and its minimum s = log tau in the
    search range [lo, hi] of log tau. solve(fit, s): the NNLS weights where the Gram
    matrix is not numerically positive definite (e.g. by a QR of fit.fill(s))."""
    full = levels[-1]
    r = _residual(full, s, solve)
    rho = lag1_correlation(r)
    s_ordinary = s
    exact = float(np.sqrt(np.mean(r * r))) <= EXACT * float(np.sqrt(np.mean(full.x ** 2)))
    if rho >= RHO_MIN and not exact:
        steps = [max(1, int(round(level.dt / full.dt))) for level in levels]
        levels = [_prewhitened(level, rho ** d) for level, d in zip(levels, steps, strict=True)]
        s = search_log_tau(levels, lo, hi)
        full = levels[-1]
    else:
        rho = 0.0
    r, dr = _residual(full, s, solve, h=1e-4)
    f0 = float(r @ r)
    curvature = 2.0 * float(dr @ dr)        # Gauss-Newton f''
    score = (r * dr)[: BLOCKS * (r.size // BLOCKS)].reshape(BLOCKS, -1).sum(axis=1)
    variance = BLOCKS / (BLOCKS - 1.0) * float(np.sum((score - score.mean()) ** 2))
    n_eff = min(float(r.size), f0 * curvature / (2.0 * variance)) if variance > 0 else float(r.size)
    n_eff = max(n_eff, 2.0)
    threshold = f0 * math.exp(F_LEVEL / n_eff)
    seen = [(s, f0)]
    step = min(math.sqrt(2.0 * (threshold - f0) / curvature), hi - lo)
    def cost(t):
        value = full.cost(t)
        if not np.isfinite(value):
            residual = _residual(full, t, solve)
            value = math.sqrt(float(residual @ residual))
        return value
    s_lo, lo_bound = _end(cost, s, f0, threshold, step, lo, seen)
    s_hi, hi_bound = _end(cost, s, f0, threshold, step, hi, seen)
    shift = abs(s - s_ordinary)
    if s - shift < s_lo:
        s_lo, lo_bound = max(lo, s - shift), lo_bound or s - shift <= lo
    if s + shift > s_hi:
        s_hi, hi_bound = min(hi, s + shift), hi_bound or s + shift >= hi
    at_bound = (lo_bound or hi_bound or s - lo <= _BOUND_ATOL or hi - s <= _BOUND_ATOL)
    return TauEstimate(log_tau=s, interval=(s_lo, s_hi), rho=rho, n_eff=n_eff,
                       at_bound=bool(at_bound), profile=sorted(seen))
