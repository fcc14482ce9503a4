"""Identification of the ASPI model from (v, x) data (docs/model.md §6).

Regressor columns C = [v, F_r1[v]..F_rn[v], Psi_c1[v]..Psi_cm[v], -v^2, 1] come from the
C core; the weights Lambda = [p0, p1..pn, q1..qm, g1, g2] >= 0 solve a non-negative least
squares problem (scipy.optimize.nnls), exact while the saturation is inactive (R1 = 100
is kept fixed, as in the paper).

With the sample time dt, the data are taken to have passed through the actuator's
first-order dynamics tau x' = -x + u (docs/model.md §7): x = sum_j Lambda_j G_tau[C_j] +
x0 e^{-t/tau}, where G_tau is the C core's exact discretisation with the actuator FMU's
convention (y[0] = x0, y[i] = step(y[i-1], u[i-1])). For fixed tau this is still NNLS in
Lambda (the unknown x0 enters as two columns +-e^{-t/tau}, or is subtracted when given);
tau is found by a bounded one-dimensional search on log tau: a coarse grid, then Brent's
method in the best grid cell.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Dict, Optional, Tuple

import numpy as np
from scipy.linalg import lapack, solve_triangular
from scipy.optimize import minimize_scalar, nnls

from . import _core
from .operators import _series, hysteresis
from .params import AspiParameters, _as_scalar

__all__ = ["identify", "IdentificationReport", "DEFAULT_R1", "DEFAULT_P0_MIN"]

DEFAULT_R1 = 100.0
DEFAULT_P0_MIN = 1e-6
_GRID_PER_DECADE = 3   # coarse grid of the tau search (points per decade of tau)
_LOG_TAU_TOL = 1e-8    # Brent's tolerance on log tau (relative precision of tau)


@dataclass
class IdentificationReport:
    """What identify() found and how well the model explains the data.

    model_error_percent: max |e_m| of eq. 87, e_m = 100 (x - x_model) / max|x|, where
                         x_model is the identified model's prediction (through the
                         identified dynamics when dt was given)
    rms_error:           rms of x - x_model (units of x, um)
    rms_error_percent:   the same relative to max|x|, in %
    residual_norm:       ||x - x_model||_2 of the least-squares problem (units of x)
    tau:                 identified time constant (s), None for a quasi-static fit
    x0:                  initial displacement (given or identified), None if quasi-static
    tau_at_bound:        True when tau ended at an end of tau_bounds (widen the bounds)
    p0_at_bound:         True when p0 ended at its lower bound p0_min (the data do not
                         support a linear term: look at the fit, try dt or other r)
    saturation_active:   True when |sum q Psi + g| reached R1 somewhere (then the NNLS
                         fit is not exact for the saturated model)
    n_samples:           number of samples used
    x_model, e_m:        the prediction and eq. 87's error series (%)
    """

    model_error_percent: float
    rms_error: float
    rms_error_percent: float
    residual_norm: float
    tau: Optional[float]
    x0: Optional[float]
    tau_at_bound: bool
    p0_at_bound: bool
    saturation_active: bool
    n_samples: int
    x_model: np.ndarray = field(repr=False)
    e_m: np.ndarray = field(repr=False)

    def to_dict(self) -> Dict[str, Any]:
        """The scalar entries (no series), e.g. for JSON."""
        d = asdict(self)
        d.pop("x_model")
        d.pop("e_m")
        return d

    def __getitem__(self, key: str) -> Any:  # dict-like access: report["tau"]
        return getattr(self, key)


def _nnls_work(M: np.ndarray, free: Optional[int] = None) -> Tuple[np.ndarray, float]:
    """min ||A y - b|| over y >= 0 for the F-ordered work matrix M = [A | b] (overwritten).

    A Householder QR of M (LAPACK dgeqrf) reduces the tall problem to a small square one,
    [R | Q^T b], on which scipy's NNLS runs; the last diagonal entry of R is the part of
    b no combination of columns can reach. Columns are scaled to unit norm in the small
    system (norms are those of A, since Q is orthogonal), which keeps y >= 0. The
    coefficient of column `free` may take either sign (a +-column pair in the NNLS).
    Returns (y, residual norm)."""
    k = M.shape[1] - 1
    qr, _tau, _work, info = lapack.dgeqrf(M, overwrite_a=1)
    if info != 0:
        raise RuntimeError(f"identify: LAPACK dgeqrf failed (info = {info})")
    R = np.triu(qr[:k + 1, :k + 1])
    Rk, qb, tail = R[:k, :k], R[:k, k], R[k, k]
    if free is not None:
        Rk = np.column_stack([Rk, -Rk[:, free]])
    scale = np.linalg.norm(Rk, axis=0)
    scale[scale == 0.0] = 1.0
    y, rnorm = nnls(Rk / scale, qb, maxiter=50 * (Rk.shape[1] + 1))
    y = y / scale
    if free is not None:
        y[free] -= y[-1]
        y = y[:-1]
    return y, float(np.hypot(rnorm, tail))


def _nnls_gram_cost(M: np.ndarray, free: Optional[int] = None) -> float:
    """Residual norm of the NNLS problem of _nnls_work from the Gram matrix of M = [A | b]
    (one BLAS call instead of a QR: the tau search evaluates this many times).

    The residual comes out as sqrt(b.b - |Q^T b|^2 + r^2), which loses digits when it is
    tiny against |b|; that limits the search's resolution of tau to about 1e-8 relative
    on noise-free data, and the final fit at the chosen tau uses _nnls_work. Falls back
    to _nnls_work on a copy if the Gram matrix is not numerically positive definite."""
    k = M.shape[1] - 1
    W = M.T @ M
    G, c, bb = W[:k, :k], W[:k, k], W[k, k]
    scale = np.sqrt(np.diag(G))
    zero = scale == 0.0           # a column that never moves (e.g. a threshold out of range)
    scale[zero] = 1.0
    Gs = G / np.outer(scale, scale)
    Gs[zero, zero] = 1.0          # its weight then solves to 0 and leaves the residual alone
    try:
        L = np.linalg.cholesky(Gs)
    except np.linalg.LinAlgError:
        return _nnls_work(np.array(M, order="F"), free)[1]
    qb = solve_triangular(L, c / scale, lower=True, check_finite=False)
    R = L.T
    if free is not None:
        R = np.column_stack([R, -R[:, free]])
    _y, rnorm = nnls(R, qb, maxiter=50 * (R.shape[1] + 1))
    return float(np.sqrt(max(bb - qb @ qb, 0.0) + rnorm * rnorm))


def _polish(exact, s0: float, step: float = 1e-5):
    """One parabolic step on the exact (QR) squared residual around s0 = log tau, which
    the Gram-based search resolves only to ~1e-7: three evaluations give the vertex, a
    fourth checks it. exact(s) -> (weights, residual norm). Returns (s, weights)."""
    y0, r0 = exact(s0)
    _ym, rm = exact(s0 - step)
    _yp, rp = exact(s0 + step)
    f0, fm, fp = r0 * r0, rm * rm, rp * rp
    curvature = fm - 2.0 * f0 + fp
    if not curvature > 0.0:
        return s0, y0
    s1 = s0 + 0.5 * step * float(np.clip((fm - fp) / curvature, -2.0, 2.0))
    y1, r1 = exact(s1)
    return (s1, y1) if r1 < r0 else (s0, y0)


def _check_inputs(v, x, dt, x0, tau_bounds, n_columns):
    v = _series(v, "v")
    x = _series(x, "x")
    if v.size != x.size:
        raise ValueError(f"v and x: lengths differ ({v.size} vs {x.size}); give one x per v sample")
    needed = max(10, 2 * n_columns)
    if v.size < needed:
        raise ValueError(f"v: {v.size} samples are too few to fit {n_columns} weights "
                         f"(give at least {needed}, better thousands over several reversals)")
    if not np.any(x != 0.0):
        raise ValueError("x: all samples are 0; nothing to fit")
    if dt is None:
        if x0 is not None:
            raise ValueError("x0: an initial state only makes sense with dynamics; give dt too")
        return v, x, None, None, None
    dt = _as_scalar(dt, "dt")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt = {dt}: the sample time must be finite and > 0 (seconds)")
    try:
        lo, hi = (float(b) for b in tau_bounds)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError(f"tau_bounds = {tau_bounds!r}: need two numbers 0 < low < high (seconds)")
    if x0 is not None:
        x0 = _as_scalar(x0, "x0")
        if not np.isfinite(x0):
            raise ValueError(f"x0 = {x0}: must be finite")
    return v, x, dt, x0, (lo, hi)


def identify(v, x, r, c, dt: Optional[float] = None, *, x0: Optional[float] = None,
             tau_bounds: Tuple[float, float] = (1e-4, 10.0), R1: float = DEFAULT_R1,
             p0_min: float = DEFAULT_P0_MIN,
             structure: str = "aspi") -> Tuple[AspiParameters, IdentificationReport]:
    """Fit the ASPI weights (and, with dt, the time constant tau) to samples (v, x).

    v: input current per sample (A); x: measured displacement per sample (um);
    r: play thresholds r_1..r_n (A, the r_0 = 0 play is the linear term p0);
    c: shift slopes c_1..c_m; dt: sample time (s), None for a quasi-static fit;
    x0: the initial displacement if known (identified otherwise; dt only);
    tau_bounds: search range of tau (s); R1: the fixed saturation bound;
    p0_min: lower bound on p0 (a valid model needs p0 > 0; data that a quasi-static fit
    cannot explain may push p0 there, flagged as report.p0_at_bound);
    structure: "aspi" (default) fits the whole model; "pi" fits the symmetric PI model
    alone, p0 and the play weights (no shift operators, g1 = g2 = 0; c is ignored).
    Returns (AspiParameters, IdentificationReport).
    """
    if structure not in ("aspi", "pi"):
        raise ValueError(f"structure = {structure!r}: use 'aspi' (the whole model) or 'pi' "
                         "(the symmetric PI part alone)")
    if structure == "pi":
        c = np.zeros(0)
    # The template validates r and c (ValueError naming r[i] / c[j]) and fixes the layout.
    n_play, n_shift = np.size(r), np.size(c)
    if n_play > _core.MAX_PLAY:
        raise ValueError(f"r: {n_play} thresholds exceed the capacity of {_core.MAX_PLAY} plays")
    if n_shift > _core.MAX_SHIFT:
        raise ValueError(f"c: {n_shift} slopes exceed the capacity of {_core.MAX_SHIFT} shifts")
    template = AspiParameters(p0=1.0, p=np.ones(n_play), r=r, q=np.ones(n_shift), c=c,
                              g1=0.0, g2=0.0, R1=R1)
    # the PI model's regressors are v and the plays: the first 1 + n columns
    n_weights = 1 + n_play if structure == "pi" else template.core().n_regressors
    v, x, dt, x0, bounds = _check_inputs(v, x, dt, x0, tau_bounds,
                                         n_weights + (0 if dt is None or x0 is not None else 2))
    p0_min = _as_scalar(p0_min, "p0_min")
    if not (np.isfinite(p0_min) and p0_min > 0.0):
        raise ValueError(f"p0_min = {p0_min}: must be finite and > 0 (a valid model needs p0 > 0)")
    C = np.asfortranarray(_core.regressors(template.core(), v)[:, :n_weights])
    # p0 >= p0_min: solve for p0 - p0_min >= 0 against x minus the p0_min v contribution.
    shift0 = np.zeros(n_weights)
    shift0[0] = p0_min

    tau = None
    x0_hat = None
    if dt is None:
        M = np.empty((v.size, n_weights + 1), order="F")
        M[:, :n_weights] = C
        M[:, n_weights] = x - p0_min * C[:, 0]
        lam, _ = _nnls_work(M)
        lam = lam + shift0
    else:
        # work matrix [G_tau[C] | e^{-t/tau} (x0 unknown) | target], refilled for each tau
        k = n_weights + (1 if x0 is None else 0)
        M = np.empty((v.size, k + 1), order="F")

        def fill(log_tau: float) -> np.ndarray:
            t = float(np.exp(log_tau))
            _core.filter_columns(dt, t, 0.0, C, out=M[:, :n_weights])
            decay = _core.decay_series(dt, t, v.size)
            M[:, k] = x - p0_min * M[:, 0]
            if x0 is None:
                M[:, n_weights] = decay
            else:
                M[:, k] -= x0 * decay
            return M

        free = n_weights if x0 is None else None

        def cost(log_tau: float) -> float:
            return _nnls_gram_cost(fill(log_tau), free)

        lo, hi = np.log(bounds[0]), np.log(bounds[1])
        n_grid = max(3, int(np.ceil((hi - lo) / np.log(10) * _GRID_PER_DECADE)) + 1)
        grid = np.linspace(lo, hi, n_grid)
        costs = np.array([cost(g) for g in grid])
        i = int(np.argmin(costs))
        a, b = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
        # polish in the best grid cell with Brent's method, on the offset s = log tau - a
        # (the bounded method's tolerance grows with |s|) and on the squared residual
        # (smooth at the minimum, where the norm has a kink on noise-free data)
        best = minimize_scalar(lambda s: cost(a + s) ** 2, bounds=(0.0, b - a), method="bounded",
                               options={"xatol": _LOG_TAU_TOL, "maxiter": 200})
        log_tau = a + float(best.x) if np.sqrt(best.fun) <= costs[i] else float(grid[i])
        log_tau, y = _polish(lambda s: _nnls_work(fill(s), free), log_tau)
        lam = y[:n_weights] + shift0
        x0_hat = float(y[n_weights]) if x0 is None else x0
        tau = float(np.exp(log_tau))

    p0_at_bound = bool(lam[0] <= p0_min * (1.0 + 1e-9))
    params = AspiParameters(p0=float(lam[0]), p=lam[1:1 + n_play], r=template.r,
                            q=lam[1 + n_play:1 + n_play + n_shift], c=template.c,
                            g1=float(lam[-2]) if structure == "aspi" else 0.0,
                            g2=float(lam[-1]) if structure == "aspi" else 0.0, R1=R1)

    unsat = C[:, 1 + n_play:] @ lam[1 + n_play:]
    saturation_active = bool(np.any(np.abs(unsat) >= R1))
    u_model = hysteresis(params, v)
    x_model = u_model if dt is None else _core.filter_first_order(dt, tau, x0_hat, u_model)
    err = x - x_model
    xmax = float(np.max(np.abs(x)))
    e_m = 100.0 * err / xmax
    rms = float(np.sqrt(np.mean(err ** 2)))
    tau_at_bound = bool(tau is not None and (np.isclose(np.log(tau), np.log(bounds[0]), atol=1e-6)
                                             or np.isclose(np.log(tau), np.log(bounds[1]), atol=1e-6)))
    report = IdentificationReport(
        model_error_percent=float(np.max(np.abs(e_m))), rms_error=rms,
        rms_error_percent=100.0 * rms / xmax, residual_norm=float(np.linalg.norm(err)),
        tau=tau, x0=x0_hat, tau_at_bound=tau_at_bound, p0_at_bound=p0_at_bound,
        saturation_active=saturation_active,
        n_samples=int(v.size), x_model=x_model, e_m=e_m)
    return params, report
