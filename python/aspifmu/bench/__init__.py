"""Benchmark: ``python -m aspifmu.bench [--quick] [--repeat N]``.

Prints, measured in one run with one timer (``time.perf_counter``, or the same monotonic
clock inside C) and the minimum of the same number of runs for every contestant:

* the co-simulation of the README's 45 s closed loop at h = 1e-3 and 1e-4 s, per macro
  step: a C loop compiled now from ``cloop.c`` over ``fmi2_loop.c`` (the floor: the same
  fmi2 calls, every output recorded), ``aspifmu.cosim.simulate`` (its stepping loop, ``stats["loop_time"]``,
  and the whole call), its Python reference loop, and a plain fmpy ``FMU2Slave`` loop;
  with the ratios and how much faster than real time the run is;
* paced runs, ``simulate(..., realtime=True)``, 2 s at 1 kHz, with the default ``spin``
  and with every wait slept through: length, deadline misses and lateness, and each FMU's
  fmi2DoStep wall time;
* the C core (hysteresis, inverse) against a lean numpy per-sample loop;
* identification times on 100,000 and 1,000,000 samples with the BLAS thread count.

No figure here is asserted by the tests (timings depend on the machine and its load).
"""
from __future__ import annotations

import argparse
import sys
from typing import Dict

from .. import hysteresis, paper_parameters
from ..run import PAPER
from .closed_loop import bench_closed_loop, bench_realtime
from .core import bench_core
from .identification import bench_identification, excitation

__all__ = ["run", "main"]


def run(stop_time: float = PAPER.stop_time, steps=(1e-3, 1e-4), slow_steps: int = 45_000,
        realtime_seconds: float = 2.0, core_samples: int = 100_000,
        reference_samples: int = 2_000, identify_sizes=(100_000, 1_000_000), repeat: int = 3,
        fmus=None, out=sys.stdout) -> Dict[str, float]:
    """Runs every part, prints its table to ``out``, returns the figures (seconds, ratios,
    agreements). fmus: {model id: .fmu path}, default built now into a temporary folder."""
    import tempfile

    from ..fmubuild import build_fmus
    p = lambda *a: print(*a, file=out, flush=True)  # noqa: E731
    if fmus is None:
        fmus = build_fmus(tempfile.mkdtemp(prefix="aspifmu-bench-fmus-"),
                          update_sources=False)
    figures: Dict[str, float] = {}
    figures.update(bench_closed_loop(fmus, stop_time, steps, slow_steps, repeat, p))
    p()
    figures.update(bench_realtime(fmus, realtime_seconds, 1e-3, p))
    p()
    prm = paper_parameters()
    v = excitation(core_samples, 1e-4)
    figures.update(bench_core(prm, v, hysteresis(prm, v), reference_samples, repeat, p))
    p()
    figures.update(bench_identification(prm, identify_sizes, repeat, p))
    return figures


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aspifmu.bench",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--repeat", type=int, default=3, help="minimum of this many runs")
    ap.add_argument("--quick", action="store_true",
                    help="small sizes (a check that everything runs, not a measurement)")
    args = ap.parse_args(argv)
    if args.repeat < 1:
        ap.error("--repeat must be >= 1")
    if args.quick:
        run(stop_time=0.5, slow_steps=200, realtime_seconds=0.1, core_samples=2_000,
            reference_samples=200, identify_sizes=(2_000,), repeat=args.repeat)
    else:
        run(repeat=args.repeat)
    return 0
