"""The C core (through the extension) against a lean numpy per-sample loop.

The numpy loops are the *reference being measured*, written here only: what a plain
Python implementation of docs/model.md §2 costs per sample, written lean (elementwise
np.minimum/np.maximum on the operator states, scalar arithmetic for the rest). The
inverse reference is a 52-step bisection of Pi_k (docs/model.md §4): a different algorithm
from the core's exact per-step inverse, and the table says so.
"""
from __future__ import annotations

from typing import Dict

import numpy as np

from .. import _core, hysteresis, inverse_hysteresis
from ..params import AspiParameters
from ..run import PAPER
from .timing import min_time

__all__ = ["numpy_loop_hysteresis", "numpy_loop_inverse", "bench_core"]

_BISECTION_STEPS = 52


class _Frozen:
    """Pi_k(v) for the operator states of the previous sample, in plain numpy."""

    def __init__(self, prm: AspiParameters):
        self.p0, self.p, self.r = float(prm.p0), prm.p, prm.r
        self.q, self.c = prm.q, prm.c
        self.g1, self.g2, self.R1 = float(prm.g1), float(prm.g2), float(prm.R1)

    def __call__(self, w, s, v):
        w_new = np.minimum(np.maximum(w, v - self.r), v + self.r)
        s_new = np.maximum(self.c * v, np.minimum(v, s))
        z = (float(self.q @ s_new) - self.g1 * v * v + self.g2) / self.R1
        h = self.R1 * (1.0 if z > 1.0 else (-1.0 if z < -1.0 else z))
        return self.p0 * v + float(self.p @ w_new) + h, w_new, s_new


def numpy_loop_hysteresis(prm: AspiParameters, v: np.ndarray) -> np.ndarray:
    """u_k = Pi[v]_k sample by sample."""
    f = _Frozen(prm)
    w, s = np.zeros(prm.n_play), np.zeros(prm.n_shift)
    out = np.empty(v.size)
    for k, vk in enumerate(v.tolist()):
        out[k], w, s = f(w, s, vk)
    return out


def numpy_loop_inverse(prm: AspiParameters, ud: np.ndarray, v_min=PAPER.v_min, v_max=PAPER.v_max) -> np.ndarray:
    """Per sample a 52-step bisection of Pi_k(v) = u_d on [v_min, v_max]."""
    f = _Frozen(prm)
    w, s = np.zeros(prm.n_play), np.zeros(prm.n_shift)
    out = np.empty(ud.size)
    for k, target in enumerate(ud.tolist()):
        lo, hi = v_min, v_max
        for _ in range(_BISECTION_STEPS):
            mid = 0.5 * (lo + hi)
            if f(w, s, mid)[0] < target:
                lo = mid
            else:
                hi = mid
        out[k] = 0.5 * (lo + hi)
        _u, w, s = f(w, s, out[k])
    return out


def bench_core(prm: AspiParameters, v: np.ndarray, ud: np.ndarray, reference_samples: int,
               repeat: int, p) -> Dict[str, float]:
    """Per-sample times of the extension (all of v) and the numpy loops (the first
    reference_samples samples; the bisection on a tenth of them), printed with p."""
    v_ref, ud_ref = v[:reference_samples], ud[:reference_samples]
    n_inv = max(10, reference_samples // 10)  # the bisection is ~50x slower per sample
    f: Dict[str, float] = {
        "agreement_hysteresis": float(np.max(np.abs(
            numpy_loop_hysteresis(prm, v_ref) - hysteresis(prm, v_ref)))),
        "agreement_inverse": float(np.max(np.abs(
            numpy_loop_inverse(prm, ud_ref[:n_inv]) - inverse_hysteresis(prm, ud_ref[:n_inv])))),
    }
    f["hysteresis_ext_s"] = min_time(lambda: hysteresis(prm, v), repeat) / v.size
    f["hysteresis_numpy_s"] = min_time(lambda: numpy_loop_hysteresis(prm, v_ref), repeat) / v_ref.size
    f["hysteresis_ratio"] = f["hysteresis_numpy_s"] / f["hysteresis_ext_s"]
    f["inverse_ext_s"] = min_time(lambda: inverse_hysteresis(prm, ud), repeat) / ud.size
    f["inverse_numpy_s"] = min_time(lambda: numpy_loop_inverse(prm, ud_ref[:n_inv]), repeat) / n_inv
    f["inverse_ratio"] = f["inverse_numpy_s"] / f["inverse_ext_s"]
    f["inverse_mean_evaluations"] = float(np.mean(_core.inverse(prm.core(), ud, -6.0, 6.0)[3]))

    p(f"C core (extension) against a lean numpy per-sample loop, paper model "
      f"({prm.n_play} plays, {prm.n_shift} shifts); extension on {v.size} samples, numpy on "
      f"{v_ref.size} (hysteresis) / {n_inv} (inverse); minimum of {repeat} runs each")
    p(f"  agreement: hysteresis {f['agreement_hysteresis']:.1e} um, inverse "
      f"{f['agreement_inverse']:.1e} A")
    p(f"  {'':24s}{'extension':>14s}{'numpy loop':>14s}{'ratio':>10s}")
    for key, label in (("hysteresis", "hysteresis per sample"), ("inverse", "inverse per sample")):
        p(f"  {label:24s}{f[key + '_ext_s'] * 1e9:11.0f} ns{f[key + '_numpy_s'] * 1e6:11.1f} us"
          f"{f[key + '_ratio']:9.0f}x")
    p(f"  inverse: the extension's exact per-step inverse ({f['inverse_mean_evaluations']:.2f} "
      f"evaluations of Pi_k per sample on average) against a {_BISECTION_STEPS}-step "
      "bisection in numpy (a different algorithm: the ratio compares the two methods)")
    return f
