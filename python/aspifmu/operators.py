"""The ASPI model as series functions (docs/model.md §2-5), all computed by the C core.

hysteresis, inverse_hysteresis, pi_inverse and pi_operator are thin checks around
aspifmu._core; compensation_error assembles the analytic formula of docs/model.md §5 from
C-core series (inverse, H part, stop operators) and compares it with the simulation.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple, Tuple, Union

import numpy as np

from . import _core
from .params import AspiParameters, _as_scalar
from .run import PAPER

__all__ = [
    "hysteresis", "shift_part", "inverse_hysteresis", "inverse_hysteresis_detail",
    "InverseResult", "pi_inverse", "pi_operator", "compensation_error", "CompensationError",
    "INV_EXACT", "INV_BELOW", "INV_ABOVE", "INV_NOT_CONVERGED",
]

#: status codes of inverse_hysteresis_detail (aspi_inverse_step's AspiInverseStatus)
INV_EXACT = _core.INV_EXACT
INV_BELOW = _core.INV_BELOW
INV_ABOVE = _core.INV_ABOVE
INV_NOT_CONVERGED = _core.INV_NOT_CONVERGED


def _params(params: AspiParameters, name: str = "params") -> AspiParameters:
    if not isinstance(params, AspiParameters):
        raise ValueError(f"{name}: expected AspiParameters (e.g. aspifmu.paper_parameters()), "
                         f"got {type(params).__name__}")
    return params


def _series(x, name: str) -> np.ndarray:
    """x as a contiguous float64 1-D array of finite values."""
    try:
        a = np.ascontiguousarray(x, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected an array of numbers ({exc})") from None
    if a.ndim == 0:
        a = a.reshape(1)
    if a.ndim != 1:
        raise ValueError(f"{name}: expected a 1-D array (one sample per entry), got shape {a.shape}")
    bad = np.flatnonzero(~np.isfinite(a))
    if bad.size:
        raise ValueError(f"{name}[{bad[0]}] = {a[bad[0]]}: samples must be finite")
    return a


def _bracket(v_min: float, v_max: float) -> Tuple[float, float]:
    v_min, v_max = _as_scalar(v_min, "v_min"), _as_scalar(v_max, "v_max")
    if not (np.isfinite(v_min) and np.isfinite(v_max) and v_min < v_max):
        raise ValueError(f"v_min, v_max = {v_min}, {v_max}: need finite bounds with v_min < v_max")
    return v_min, v_max


def hysteresis(params: AspiParameters, v) -> np.ndarray:
    """Pi[v] of docs/model.md §2 for the input series v (memories start at 0)."""
    return _core.hysteresis(_params(params).core(), _series(v, "v"))


def shift_part(params: AspiParameters, v) -> np.ndarray:
    """H[v] alone (the shift and g part with its saturation) for the input series v."""
    return _core.shift_part(_params(params).core(), _series(v, "v"))


class InverseResult(NamedTuple):
    v: np.ndarray           #: the input, always inside [v_min, v_max]
    residual: np.ndarray    #: Pi_k(v) - u_d per sample (0 up to rounding when reachable)
    status: np.ndarray      #: INV_EXACT / INV_BELOW / INV_ABOVE / INV_NOT_CONVERGED per sample
    iterations: np.ndarray  #: evaluations of Pi_k used per sample


def inverse_hysteresis_detail(params: AspiParameters, ud, v_min: float = PAPER.v_min,
                              v_max: float = PAPER.v_max) -> InverseResult:
    """v = Pi^-1[u_d] step by step (docs/model.md §4) with the per-sample residual,
    status and iteration count. An out-of-reach u_d gives the bound nearest the target
    (status INV_BELOW / INV_ABOVE) and its residual; nothing is ever NaN."""
    v_min, v_max = _bracket(v_min, v_max)
    v, res, status, iters = _core.inverse(_params(params).core(), _series(ud, "ud"), v_min, v_max)
    return InverseResult(v, res, status, iters)


def inverse_hysteresis(params: AspiParameters, ud, v_min: float = PAPER.v_min, v_max: float = PAPER.v_max,
                       return_residual: bool = False
                       ) -> Union[np.ndarray, Tuple[np.ndarray, np.ndarray]]:
    """v with Pi[v] = u_d sample by sample, solved by the C core on [v_min, v_max]
    (default +-6 A, inside the paper model's monotone range). With return_residual,
    returns (v, residual) where residual = Pi_k(v) - u_d (see inverse_hysteresis_detail
    for the status per sample)."""
    result = inverse_hysteresis_detail(params, ud, v_min, v_max)
    return (result.v, result.residual) if return_residual else result.v


def pi_inverse(params: AspiParameters) -> Tuple[float, np.ndarray, np.ndarray]:
    """(p0_inv, p_inv, r_inv) of the analytic PI inverse (docs/model.md §3)."""
    return _core.pi_inverse(_params(params).core())


def pi_operator(p0: float, p, r, v) -> np.ndarray:
    """P[v] = p0 v + sum p_i F_{r_i}[v] with weights of any sign, e.g. the PI inverse
    ``P^-1 = pi_operator(*pi_inverse(params), u)``. Thresholds must be finite and >= 0."""
    p = _series(p, "p") if np.size(p) else np.zeros(0)
    r = _series(r, "r") if np.size(r) else np.zeros(0)
    if p.size != r.size:
        raise ValueError(f"r: {r.size} thresholds for {p.size} weights p")
    if p.size > _core.MAX_PLAY:
        raise ValueError(f"p: {p.size} plays exceed the capacity of {_core.MAX_PLAY}")
    if np.any(r < 0):
        raise ValueError(f"r[{int(np.argmax(r < 0)) + 1}]: thresholds must be >= 0")
    p0 = float(p0)
    if not np.isfinite(p0):
        raise ValueError(f"p0 = {p0}: must be finite")
    return _core.pi_operator(p0, p, r, _series(v, "v"))


@dataclass(frozen=True)
class CompensationError:
    """Open-loop compensation error of docs/model.md §5 for v = Pi_hat^-1[u_d], u = Pi[v].

    Attributes
    ----------
    e
        (1 - phi'(Lambda)) u_d + d_b, the analytic formula
    e_simulated
        u_d - Pi[Pi_hat^-1[u_d]], by simulation through the C core
    d_b
        phi'(Lambda) H_hat[v] - H[v] + sum_i phi''_i E_{r'_i}[u_d - H_hat[v]]
    v, ud
        the inverse's output and the target
    inverse_residual, inverse_status
        per sample, from the inverse (formula assumes exact)
    phi_slope_0, phi_slope_Lambda
        phi'(0) = p0/p0_hat, phi'(Lambda) = S_n/S_hat_n
    phi_jumps
        phi''_i = S_i/S_hat_i - S_{i-1}/S_hat_{i-1} at the breakpoints r_inv
    r_inv
        the breakpoints r'_i of phi (thresholds of P_hat^-1)
    Lambda
        the largest breakpoint r'_n (0 without plays)
    D
        Lemma 3's bound ``|(phi'(Lambda)+1) R1| + |Lambda (phi'(Lambda) - phi'(0))|``,
        R1 of the true model (the paper's form, which assumes R1 = R1_hat and
        phi'' of one sign)
    D_strict
        ``|phi'(Lambda)| R1_hat + R1 + sum |phi''_i| r'_i``, a bound on ``|d_b|``
        that holds without those assumptions
    """

    e: np.ndarray
    e_simulated: np.ndarray
    d_b: np.ndarray
    v: np.ndarray
    ud: np.ndarray
    inverse_residual: np.ndarray
    inverse_status: np.ndarray
    phi_slope_0: float
    phi_slope_Lambda: float
    phi_jumps: np.ndarray
    r_inv: np.ndarray
    Lambda: float
    D: float
    D_strict: float

    @property
    def reachable(self) -> bool:
        """True when the inverse was exact at every sample (the formula's assumption)."""
        return bool(np.all(self.inverse_status == INV_EXACT))

    @property
    def max_discrepancy(self) -> float:
        """max abs(e - e_simulated)."""
        return float(np.max(np.abs(self.e - self.e_simulated))) if self.e.size else 0.0


def compensation_error(true_params: AspiParameters, model_params: AspiParameters, ud,
                       v_min: float = PAPER.v_min, v_max: float = PAPER.v_max) -> CompensationError:
    """Compensation error of the inverse of model_params applied to the plant true_params
    (docs/model.md §5), analytically and by simulation. Both models must have the same
    play thresholds r (the formula's phi is then piecewise linear); shifts, g and R1 may
    differ freely."""
    true_params = _params(true_params, "true_params")
    model_params = _params(model_params, "model_params")
    if true_params.r.shape != model_params.r.shape or not np.array_equal(true_params.r, model_params.r):
        raise ValueError("r: true_params and model_params must share the play thresholds r "
                         f"(got {true_params.r.tolist()} and {model_params.r.tolist()}); the "
                         "analytic formula of docs/model.md §5 assumes the same thresholds")
    ud = _series(ud, "ud")
    inv = inverse_hysteresis_detail(model_params, ud, v_min, v_max)
    v = inv.v
    h_true = shift_part(true_params, v)
    h_model = shift_part(model_params, v)
    _p0_inv, _p_inv, r_inv = pi_inverse(model_params)

    # phi = phi_P o phi_hat^-1: slopes S_i / S_hat_i between the breakpoints r_inv.
    S = true_params.p0 + np.concatenate(([0.0], np.cumsum(true_params.p)))
    S_hat = model_params.p0 + np.concatenate(([0.0], np.cumsum(model_params.p)))
    slopes = S / S_hat
    jumps = np.diff(slopes)
    slope_0, slope_L = float(slopes[0]), float(slopes[-1])

    stops = _core.stop_series(r_inv, ud - h_model)
    d_b = slope_L * h_model - h_true + stops @ jumps
    e = (1.0 - slope_L) * ud + d_b
    e_sim = ud - hysteresis(true_params, v)

    Lambda = float(r_inv[-1]) if r_inv.size else 0.0
    D = abs((slope_L + 1.0) * true_params.R1) + abs(Lambda * (slope_L - slope_0))
    D_strict = abs(slope_L) * model_params.R1 + true_params.R1 + float(np.sum(np.abs(jumps) * r_inv))
    return CompensationError(e=e, e_simulated=e_sim, d_b=d_b, v=v, ud=ud,
                             inverse_residual=inv.residual, inverse_status=inv.status,
                             phi_slope_0=slope_0, phi_slope_Lambda=slope_L, phi_jumps=jumps,
                             r_inv=r_inv, Lambda=Lambda, D=D, D_strict=D_strict)
