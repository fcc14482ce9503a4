"""Identification times (quasi-static and with the tau search) with the BLAS thread count
the fit ran with."""
from __future__ import annotations

from typing import Dict

import numpy as np

from .. import _core, hysteresis, identify
from ..csvio import Measurements
from ..from_data import fit_actuator
from ..params import AspiParameters
from .timing import min_time

__all__ = ["excitation", "bench_identification"]


def excitation(n: int, dt: float) -> np.ndarray:
    """An amplitude-decreasing 1 Hz sine of n samples (A)."""
    t = np.arange(n) * dt
    return 6.0 * np.exp(-0.25 * t / (n * dt / 10.0)) * np.sin(2 * np.pi * t)


def _blas_threads() -> str:
    try:
        from threadpoolctl import threadpool_info
    except ImportError:  # pragma: no cover - a dependency
        return "unknown"
    pools = [f"{i.get('internal_api', '?')} {i.get('num_threads', '?')}"
             for i in threadpool_info() if i.get("user_api") == "blas"]
    return ", ".join(pools) or "no BLAS pool found"


def bench_identification(prm: AspiParameters, sizes, repeat: int, p) -> Dict[str, float]:
    """identify() on each sample count of sizes, quasi-static and with dt (tau search),
    on a first-order-lagged (tau = 0.1 s) response of the paper model, and the whole fit
    of ``aspifmu identify`` (fit_actuator: structure from the data, tau, the default
    validation and the verdict); the targets are printed next to the times."""
    f: Dict[str, float] = {}
    p(f"Identification (aspifmu.identify, paper model, r and c given, data through tau = "
      f"0.1 s); minimum of {repeat} runs; identify runs BLAS on one thread (threadpoolctl); "
      f"BLAS threads available: {_blas_threads()}")
    for n in sizes:
        dt = 1e-4
        v = excitation(n, dt)
        x = _core.filter_first_order(dt, 0.1, 0.0, hysteresis(prm, v))
        u = hysteresis(prm, v)
        f[f"identify_quasi_static_{n}_s"] = min_time(lambda: identify(v, u, prm.r, prm.c), repeat)
        f[f"identify_with_dt_{n}_s"] = min_time(
            lambda: identify(v, x, prm.r, prm.c, dt=dt), repeat)
        data = Measurements(time=np.arange(n) * dt, v=v, x=x, units={})
        f[f"fit_with_validation_{n}_s"] = min_time(lambda: fit_actuator(data), repeat)
        target = {100_000: " (target < 200 ms)", 1_000_000: " (target < 2000 ms)"}.get(n, "")
        whole = {1_000_000: " (target < 4000 ms)"}.get(n, "")
        p(f"  {n:>9d} samples: quasi-static {f[f'identify_quasi_static_{n}_s'] * 1e3:9.1f} ms, "
          f"with dt (tau search) {f[f'identify_with_dt_{n}_s'] * 1e3:9.1f} ms{target}; "
          f"as aspifmu identify fits (structure from the data, tau, the default "
          f"validation and verdict) {f[f'fit_with_validation_{n}_s'] * 1e3:9.1f} ms{whole}")
    return f
