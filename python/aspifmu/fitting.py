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
tau is found by a one-dimensional search on log tau costing a few Gram matrices
(aspifmu.tau_search), weighted against model error and given its interval by
aspifmu.tau_profile. BLAS runs on one thread: its threading makes the tall QR and Gram
products slower, not faster.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any, Dict, List, Optional, Tuple

import numpy as np
from scipy.linalg import lapack
from scipy.optimize import nnls
from threadpoolctl import threadpool_limits

from . import _core
from .monotone import check_monotone_to, monotone_map
from .operators import _series, hysteresis
from .paramfile import monotone_limit
from .params import AspiParameters, _as_scalar
from .records import MultiFit, as_records
from .tau_profile import estimate_tau
from .tau_search import DynamicFit, level_steps, search_log_tau
from .verdict import eq87_error

__all__ = ["identify", "IdentificationReport", "DEFAULT_R1", "DEFAULT_P0_MIN"]

DEFAULT_R1 = 100.0
DEFAULT_P0_MIN = 1e-6
_QR_BLOCK = 8192   # rows per block of the tall QR (a block of 15 columns is 1 MB)


@dataclass
class IdentificationReport:
    """What identify() found and how well the model explains the data.

    Attributes
    ----------
    model_error_percent
        ``max |e_m|`` of eq. 87, ``e_m = 100 (x - x_model) / max|x|``, where
        x_model is the identified model's prediction (through the
        identified dynamics when dt was given), over the samples after each
        record's warm-up (aspifmu.verdict.eq87_error: its first sample, with
        dynamics its first 3 tau)
    rms_error
        rms of x - x_model (units of x, um)
    rms_error_percent
        the same relative to max|x|, in %
    residual_norm
        ||x - x_model||_2 of the least-squares problem (units of x)
    tau
        identified time constant (s), None for a quasi-static fit
    x0
        initial displacement (given or identified), None if quasi-static
    tau_at_bound
        True when tau ended at an end of tau_bounds (widen the bounds)
    tau_interval
        (tau_lo, tau_hi) in s: where the residual's profile allows tau
        (aspifmu.tau_profile); None if quasi-static
    tau_identifiable
        False when tau_hi / tau_lo exceeds tau_profile.IDENTIFIABLE_RATIO or the
        interval reaches a bound of tau_bounds; None if quasi-static
    tau_prewhitening
        the coefficient rho tau was searched with (0: the ordinary fit)
    tau_n_eff
        the effective sample count of the interval
    tau_profile
        [(tau, squared residual)] evaluated for the interval, by tau
    p0_at_bound
        True when p0 ended at its lower bound p0_min (the data do not
        support a linear term: look at the fit, try dt or other r)
    saturation_active
        True when ``|sum q Psi + g|`` reached R1 somewhere (then the NNLS
        fit is not exact for the saturated model)
    n_samples
        number of samples used (of all records)
    x_model, e_m
        the prediction and eq. 87's error series (%), the records one after the other
    record_starts
        where each record begins in those series ([0] for one series)
    x0_records
        each record's initial displacement (several records with dt; x0 is then the
        first one's), None otherwise
    monotone_bound
        True when g1 was held at the bound that keeps the model increasing up to
        monotone_to (aspifmu.monotone)
    """

    model_error_percent: float
    rms_error: float
    rms_error_percent: float
    residual_norm: float
    tau: Optional[float]
    x0: Optional[float]
    tau_at_bound: bool
    tau_interval: Optional[Tuple[float, float]]
    tau_identifiable: Optional[bool]
    tau_prewhitening: Optional[float]
    tau_n_eff: Optional[float]
    tau_profile: Optional[list]
    p0_at_bound: bool
    saturation_active: bool
    n_samples: int
    x_model: np.ndarray = field(repr=False)
    e_m: np.ndarray = field(repr=False)
    record_starts: List[int] = field(default_factory=lambda: [0])
    x0_records: Optional[List[float]] = None
    monotone_bound: bool = False

    def to_dict(self) -> Dict[str, Any]:
        """The scalar entries (no series), e.g. for JSON."""
        d = asdict(self)
        d.pop("x_model")
        d.pop("e_m")
        return d

    def __getitem__(self, key: str) -> Any:  # dict-like access: report["tau"]
        return getattr(self, key)


def _qr_r(M: np.ndarray, overwrite: bool) -> np.ndarray:
    """The upper triangle of LAPACK dgeqrf's QR of M (its first min(rows, columns) rows)."""
    qr, _tau, _work, info = lapack.dgeqrf(M, overwrite_a=int(overwrite))
    if info != 0:
        raise RuntimeError(f"identify: LAPACK dgeqrf failed (info = {info})")
    return np.triu(qr[:M.shape[1]])


def _triangle(M: np.ndarray) -> np.ndarray:
    """R of M = Q R (M tall, F order, overwritten when it is one block), by a QR of each
    block of _QR_BLOCK rows and one of their stacked triangles (TSQR): the blocks stay in
    cache, which one QR of the whole matrix does not; the R is that of one Householder
    QR up to the signs of its rows, which a least-squares problem does not see."""
    if M.shape[0] <= 2 * _QR_BLOCK:
        return _qr_r(M, True)
    parts = [_qr_r(M[i:i + _QR_BLOCK], False) for i in range(0, M.shape[0], _QR_BLOCK)]
    return _qr_r(np.asfortranarray(np.vstack(parts)), True)


def _nnls_work(M: np.ndarray, free=None) -> Tuple[np.ndarray, float]:
    """min ||A y - b|| over y >= 0 for the F-ordered work matrix M = [A | b] (overwritten).

    A Householder QR of M (_triangle) reduces the tall problem to a small square one,
    [R | Q^T b], on which scipy's NNLS runs; the last diagonal entry of R is the part of
    b no combination of columns can reach. Columns are scaled to unit norm in the small
    system (norms are those of A, since Q is orthogonal), which keeps y >= 0. The
    coefficients of the columns `free` (an index or a sequence) may take either sign (a
    +-column pair in the NNLS). Returns (y, residual norm)."""
    k = M.shape[1] - 1
    R = _triangle(M)
    Rk, qb, tail = R[:k, :k], R[:k, k], R[k, k]
    free = [] if free is None else list(np.atleast_1d(free))
    if free:
        Rk = np.column_stack([Rk, -Rk[:, free]])
    scale = np.linalg.norm(Rk, axis=0)
    scale[scale == 0.0] = 1.0
    y, rnorm = nnls(Rk / scale, qb, maxiter=50 * (Rk.shape[1] + 1))
    y = y / scale
    if free:
        y[free] -= y[k:]
        y = y[:k]
    return y, float(np.hypot(rnorm, tail))


def _check_inputs(v, x, dt, x0, tau_bounds, n_columns):
    """The records as lists of float series (one series: a list of one), whether several
    were given, dt, each record's x0 (None: identify it) and the tau bounds; ValueError
    naming what to fix."""
    vs, xs, many = as_records(v, x)
    names = [(f"v[{i}]", f"x[{i}]") if many else ("v", "x") for i in range(len(vs))]
    vs = [_series(a, nv) for a, (nv, _nx) in zip(vs, names, strict=True)]
    xs = [_series(a, nx) for a, (_nv, nx) in zip(xs, names, strict=True)]
    for a, b, (nv, nx) in zip(vs, xs, names, strict=True):
        if a.size != b.size:
            raise ValueError(f"{nv} and {nx}: lengths differ ({a.size} vs {b.size}); give one "
                             "x per v sample")
        if a.size < 2:
            raise ValueError(f"{nv}: a record needs at least 2 samples")
    total = sum(a.size for a in vs)
    needed = max(10, 2 * n_columns)
    if total < needed:
        raise ValueError(f"v: {total} samples are too few to fit {n_columns} weights "
                         f"(give at least {needed}, better thousands over several reversals)")
    if not any(np.any(b != 0.0) for b in xs):
        raise ValueError("x: all samples are 0; nothing to fit")
    if dt is None:
        if x0 is not None:
            raise ValueError("x0: an initial state only makes sense with dynamics; give dt too")
        return vs, xs, many, None, [None] * len(vs), None
    dt = _as_scalar(dt, "dt")
    if not (np.isfinite(dt) and dt > 0.0):
        raise ValueError(f"dt = {dt}: the sample time must be finite and > 0 (seconds)")
    try:
        lo, hi = (float(b) for b in tau_bounds)
    except (TypeError, ValueError):
        lo = hi = float("nan")
    if not (np.isfinite(lo) and np.isfinite(hi) and 0.0 < lo < hi):
        raise ValueError(f"tau_bounds = {tau_bounds!r}: need two numbers 0 < low < high (seconds)")
    if x0 is None:
        x0s = [None] * len(vs)
    elif many:
        if np.ndim(x0) != 1 or len(x0) != len(vs):
            raise ValueError(f"x0: give one initial displacement (or None) per record "
                             f"({len(vs)} records)")
        x0s = [None if a is None else _as_scalar(a, f"x0[{i}]") for i, a in enumerate(x0)]
    else:
        x0s = [_as_scalar(x0, "x0")]
    for i, a in enumerate(x0s):
        if a is not None and not np.isfinite(a):
            raise ValueError(f"x0{f'[{i}]' if many else ''} = {a}: must be finite")
    return vs, xs, many, dt, x0s, (lo, hi)


def identify(v, x, r, c, dt: Optional[float] = None, *, x0: Optional[float] = None,
             tau_bounds: Tuple[float, float] = (1e-4, 10.0), R1: float = DEFAULT_R1,
             p0_min: float = DEFAULT_P0_MIN, structure: str = "aspi",
             monotone_to: Optional[float] = None) -> Tuple[AspiParameters, IdentificationReport]:
    """Fit the ASPI weights (and, with dt, the time constant tau) to samples (v, x).

    v: input current per sample (A); x: measured displacement per sample (um); or
    several records, v and x lists of series, fitted with one set of weights and one
    tau, each record from its own initial state (aspifmu.records: operators from memory
    0 at its first input, its own x0);
    r: play thresholds r_1..r_n (A, the r_0 = 0 play is the linear term p0);
    c: shift slopes c_1..c_m; dt: sample time (s), None for a quasi-static fit;
    x0: the initial displacement if known (identified otherwise; dt only; for several
    records a list with one value or None per record);
    tau_bounds: search range of tau (s); R1: the fixed saturation bound;
    p0_min: lower bound on p0 (a valid model needs p0 > 0; data that a quasi-static fit
    cannot explain may push p0 there, flagged as report.p0_at_bound);
    structure: "aspi" (default) fits the whole model; "pi" fits the symmetric PI model
    alone, p0 and the play weights (no shift operators, g1 = g2 = 0; c is ignored);
    monotone_to: a current (A) up to which the model must increase for every memory
    state (aspifmu.paramfile.monotone_limit): g1 is then held at the bound that makes it
    so (aspifmu.monotone; use it when an unconstrained fit folds back inside the data).
    Returns (AspiParameters, IdentificationReport).
    """
    with threadpool_limits(limits=1, user_api="blas"):
        params, report = _identify(v, x, r, c, dt, x0, tau_bounds, R1, p0_min, structure)
        if monotone_to is None or structure != "aspi":
            return params, report
        bound = check_monotone_to(monotone_to)
        if monotone_limit(params) >= bound:
            return params, report
        params, report = _identify(v, x, r, c, dt, x0, tau_bounds, R1, p0_min, structure, bound)
        report.monotone_bound = True
        return params, report


def _identify(v, x, r, c, dt, x0, tau_bounds, R1, p0_min, structure, monotone_to=None):
    """identify() on one BLAS thread."""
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
    n_free = 0 if dt is None or x0 is not None else len(as_records(v, x)[0])
    vs, xs, many, dt, x0s, bounds = _check_inputs(v, x, dt, x0, tau_bounds,
                                                  n_weights + 2 * n_free)
    p0_min = _as_scalar(p0_min, "p0_min")
    if not (np.isfinite(p0_min) and p0_min > 0.0):
        raise ValueError(f"p0_min = {p0_min}: must be finite and > 0 (a valid model needs p0 > 0)")

    # g1 held to the monotone bound: the weights solved for are Lambda = T y (monotone.py)
    T = None if monotone_to is None else monotone_map(n_play, template.c, monotone_to)
    n_solve = n_weights if T is None else T.shape[1]

    def columns(series):  # every record's operators start from memory 0 (records.py)
        C = _core.regressors(template.core(), series)[:, :n_weights]
        return np.asfortranarray(C if T is None else C @ T)
    Cs = [columns(a) for a in vs]
    n_total = sum(a.size for a in vs)
    # p0 >= p0_min: solve for p0 - p0_min >= 0 against x minus the p0_min v contribution.
    shift0 = np.zeros(n_solve)
    shift0[0] = p0_min

    tau = None
    x0_hat = [None] * len(vs)
    estimate = None
    if dt is None:
        M = np.empty((n_total, n_solve + 1), order="F")
        row = 0
        for C, xr in zip(Cs, xs, strict=True):
            M[row:row + xr.size, :n_solve] = C
            M[row:row + xr.size, n_solve] = xr - p0_min * C[:, 0]
            row += xr.size
        lam, _ = _nnls_work(M)
        lam = lam + shift0
    else:
        def level(d):
            parts = [DynamicFit(C if d == 1 else columns(a[::d]), xr[::d], dt * d, p0_min, x0r)
                     for C, a, xr, x0r in zip(Cs, vs, xs, x0s, strict=True)]
            return MultiFit(parts) if many else parts[0]
        levels = [level(d) for d in level_steps(n_total)]
        fit = levels[-1]
        log_lo, log_hi = np.log(bounds[0]), np.log(bounds[1])
        estimate = estimate_tau(levels, search_log_tau(levels, log_lo, log_hi), log_lo, log_hi,
                                solve=lambda f, s: _nnls_work(f.fill(s), f.free)[0])
        log_tau = estimate.log_tau
        y = fit.weights(log_tau)
        if y is None:  # the Gram matrix is not numerically positive definite
            y, _ = _nnls_work(fit.fill(log_tau), fit.free)
        lam = y[:n_solve] + shift0
        if many:
            x0_hat = fit.split(y)
        else:
            x0_hat = [float(y[n_solve]) if x0s[0] is None else x0s[0]]
        tau = float(np.exp(log_tau))

    if T is not None:
        lam = T @ lam
        Cs = [np.asfortranarray(_core.regressors(template.core(), a)[:, :n_weights]) for a in vs]
    p0_at_bound = bool(lam[0] <= p0_min * (1.0 + 1e-9))
    params = AspiParameters(p0=float(lam[0]), p=lam[1:1 + n_play], r=template.r,
                            q=lam[1 + n_play:1 + n_play + n_shift], c=template.c,
                            g1=float(lam[-2]) if structure == "aspi" else 0.0,
                            g2=float(lam[-1]) if structure == "aspi" else 0.0, R1=R1)
    return params, _report(params, lam, Cs, vs, xs, many, x0_hat, dt, tau, bounds, estimate,
                           p0_at_bound)


def _report(params, lam, Cs, vs, xs, many, x0_hat, dt, tau, bounds, estimate, p0_at_bound):
    """The IdentificationReport of the fitted ``params`` (the solved weights ``lam``)
    against the records ``xs`` (Cs:
    their regressor columns; many: several records given; x0_hat: the records' initial states; estimate: tau's, or None
    for a static fit)."""
    n_play, R1 = params.n_play, params.R1
    saturation_active = any(bool(np.any(np.abs(C[:, 1 + n_play:] @ lam[1 + n_play:]) >= R1))
                            for C in Cs)
    x_models = []
    for a, x0r in zip(vs, x0_hat, strict=True):
        u_model = hysteresis(params, a)
        x_models.append(u_model if dt is None else _core.filter_first_order(dt, tau, x0r, u_model))
    x = np.concatenate(xs) if many else xs[0]
    x_model = np.concatenate(x_models) if many else x_models[0]
    err = x - x_model
    xmax = float(np.max(np.abs(x)))
    e_m = 100.0 * err / xmax
    rms = float(np.sqrt(np.mean(err ** 2)))
    tau_at_bound = bool(tau is not None and (np.isclose(np.log(tau), np.log(bounds[0]), atol=1e-6)
                                             or np.isclose(np.log(tau), np.log(bounds[1]), atol=1e-6)))
    starts = [int(k) for k in np.cumsum([0] + [a.size for a in vs[:-1]])]
    report = IdentificationReport(
        model_error_percent=eq87_error(x, x_model, xmax, starts, dt, tau), rms_error=rms,
        rms_error_percent=100.0 * rms / xmax, residual_norm=float(np.linalg.norm(err)),
        tau=tau, x0=x0_hat[0], tau_at_bound=tau_at_bound,
        tau_interval=None if estimate is None else
        tuple(float(np.exp(e)) for e in estimate.interval),
        tau_identifiable=None if estimate is None else estimate.identifiable,
        tau_prewhitening=None if estimate is None else estimate.rho,
        tau_n_eff=None if estimate is None else estimate.n_eff,
        tau_profile=None if estimate is None else
        [(float(np.exp(a)), b) for a, b in estimate.profile],
        p0_at_bound=p0_at_bound,
        saturation_active=saturation_active,
        n_samples=int(x.size), x_model=x_model, e_m=e_m,
        record_starts=starts,
        x0_records=x0_hat if many and dt is not None else None)
    return report
