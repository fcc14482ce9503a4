"""Benchmark: `python -m aspifmu.bench [--samples N] [--reference-samples M]`.

Prints the per-sample cost of aspifmu.hysteresis and aspifmu.inverse_hysteresis (the C
core through the Cython extension) against a straightforward numpy per-sample Python
loop, with their ratio measured in the same run, and the time to identify N samples
(quasi-static and with the sample time, i.e. with the tau search).

The numpy loops below are the *reference being measured*, written here only: they are
what a plain Python implementation of MODEL.md sections 2 and 4 would cost per sample.
The package itself never uses them. No figure here is asserted by the tests.
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Callable, Dict

import numpy as np

from . import _core
from .fitting import identify
from .operators import hysteresis, inverse_hysteresis
from .params import AspiParameters, paper_parameters


# -- the numpy per-sample reference (benchmark only) ------------------------------------

def _numpy_frozen_eval(prm: AspiParameters, w: np.ndarray, s: np.ndarray, v: float):
    w_new = np.clip(w, v - prm.r, v + prm.r)
    s_new = np.maximum(prm.c * v, np.minimum(v, s))
    h = prm.R1 * np.clip((prm.q @ s_new - prm.g1 * v * v + prm.g2) / prm.R1, -1.0, 1.0)
    return prm.p0 * v + prm.p @ w_new + h, w_new, s_new


def numpy_loop_hysteresis(prm: AspiParameters, v: np.ndarray) -> np.ndarray:
    w, s = np.zeros(prm.n_play), np.zeros(prm.n_shift)
    out = np.empty(v.size)
    for k in range(v.size):
        out[k], w, s = _numpy_frozen_eval(prm, w, s, float(v[k]))
    return out


def numpy_loop_inverse(prm: AspiParameters, ud: np.ndarray, v_min=-6.0, v_max=6.0) -> np.ndarray:
    """Per-sample 52-step bisection of Pi_k(v) = u_d on [v_min, v_max] (MODEL.md section 4)."""
    w, s = np.zeros(prm.n_play), np.zeros(prm.n_shift)
    out = np.empty(ud.size)
    for k in range(ud.size):
        lo, hi = v_min, v_max
        for _ in range(52):
            mid = 0.5 * (lo + hi)
            if _numpy_frozen_eval(prm, w, s, mid)[0] < ud[k]:
                lo = mid
            else:
                hi = mid
        out[k] = 0.5 * (lo + hi)
        _u, w, s = _numpy_frozen_eval(prm, w, s, out[k])
    return out


# -- timing ---------------------------------------------------------------------------

def _best_time(fn: Callable[[], object], repeat: int) -> float:
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def excitation(n: int, dt: float) -> np.ndarray:
    t = np.arange(n) * dt
    return 6.0 * np.exp(-0.25 * t / (n * dt / 10.0)) * np.sin(2 * np.pi * t)


def run(samples: int = 100_000, reference_samples: int = 2_000, repeat: int = 3,
        out=sys.stdout) -> Dict[str, float]:
    """Runs the benchmark, prints a table, returns the figures (seconds and ratios)."""
    prm = paper_parameters()
    dt = 1e-4 if samples >= 100_000 else 1e-3
    v = excitation(samples, dt)
    ud = hysteresis(prm, v)
    v_ref, ud_ref = v[:reference_samples], ud[:reference_samples]
    n_inv_ref = max(10, reference_samples // 10)  # the bisection reference is ~50x slower

    # agreement first, so the figures compare like with like
    err_h = np.max(np.abs(numpy_loop_hysteresis(prm, v_ref) - hysteresis(prm, v_ref)))
    err_i = np.max(np.abs(numpy_loop_inverse(prm, ud_ref[:n_inv_ref]) - inverse_hysteresis(prm, ud_ref[:n_inv_ref])))

    f: Dict[str, float] = {"agreement_hysteresis": float(err_h), "agreement_inverse": float(err_i)}
    f["hysteresis_ext_s"] = _best_time(lambda: hysteresis(prm, v), repeat) / samples
    f["hysteresis_numpy_s"] = _best_time(lambda: numpy_loop_hysteresis(prm, v_ref), 1) / v_ref.size
    f["hysteresis_ratio"] = f["hysteresis_numpy_s"] / f["hysteresis_ext_s"]
    f["inverse_ext_s"] = _best_time(lambda: inverse_hysteresis(prm, ud), repeat) / samples
    f["inverse_numpy_s"] = _best_time(lambda: numpy_loop_inverse(prm, ud_ref[:n_inv_ref]), 1) / n_inv_ref
    f["inverse_ratio"] = f["inverse_numpy_s"] / f["inverse_ext_s"]
    f["inverse_mean_evaluations"] = float(np.mean(_core.inverse(prm.core(), ud, -6.0, 6.0)[3]))
    x_lagged = _core.filter_first_order(dt, 0.1, 0.0, ud)
    f["identify_quasi_static_s"] = _best_time(lambda: identify(v, ud, prm.r, prm.c), repeat)
    f["identify_with_dt_s"] = _best_time(lambda: identify(v, x_lagged, prm.r, prm.c, dt=dt), 1)

    p = lambda *a: print(*a, file=out)  # noqa: E731
    p(f"aspifmu benchmark: paper model (8 plays, 3 shifts), {samples} samples, "
      f"numpy reference on {v_ref.size} (hysteresis) / {n_inv_ref} (inverse) samples")
    p(f"  agreement with the numpy reference: hysteresis {err_h:.1e} um, inverse {err_i:.1e} A")
    p(f"  {'':24s}{'extension':>14s}{'numpy loop':>14s}{'ratio':>10s}")
    for key, label in (("hysteresis", "hysteresis per sample"), ("inverse", "inverse per sample")):
        p(f"  {label:24s}{f[key + '_ext_s'] * 1e9:11.0f} ns{f[key + '_numpy_s'] * 1e6:11.1f} us"
          f"{f[key + '_ratio']:9.0f}x")
    p(f"  inverse: {f['inverse_mean_evaluations']:.2f} evaluations of Pi_k per sample on average")
    p(f"  identify {samples} samples, quasi-static:     {f['identify_quasi_static_s'] * 1e3:8.1f} ms")
    p(f"  identify {samples} samples, with dt (tau):    {f['identify_with_dt_s'] * 1e3:8.1f} ms")
    return f


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aspifmu.bench", description=__doc__.split("\n\n")[0])
    ap.add_argument("--samples", type=int, default=100_000, help="samples for the extension and identify")
    ap.add_argument("--reference-samples", type=int, default=2_000,
                    help="samples for the (slow) numpy reference loop")
    ap.add_argument("--repeat", type=int, default=3, help="best of this many runs")
    args = ap.parse_args(argv)
    if args.samples < 100 or args.reference_samples < 10 or args.repeat < 1:
        ap.error("need --samples >= 100, --reference-samples >= 10, --repeat >= 1")
    run(args.samples, min(args.reference_samples, args.samples), args.repeat)
    return 0


if __name__ == "__main__":
    sys.exit(main())
