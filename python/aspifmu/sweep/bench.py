"""Benchmark: ``python -m aspifmu.sweep.bench [--runs 200] [--stop-time 10] [--step 1e-3]``.

Runs the same sweep through the same local-cluster path of ``aspifmu.sweep.run_sweep``
on one worker and on two (``--workers 1 2``), each into a fresh folder, and prints the wall
times (with and without starting the cluster), the speed-up ratio and whether both gave
the same rows. With runs a multiple of 20 the sweep is the mismatch map of
examples/mismatch_map.toml (weight_scale 5 x noise_std 4 x runs/20 noise seeds), otherwise
runs noise seeds at noise_std = 0.01. Each run is ``--stop-time`` s of the paper's loop at
step ``--step``.

It also prints how close the sweep on the first cluster size comes to its stepping loops:
the wall time of its runs (without starting the cluster) against the sum of the runs'
stepping-loop times (``stats["loop_time"]``: every configuration of the sweep run once in
this process before the sweep, after one run that warms it up), and their ratio (target
<= 3: what a run pays besides stepping -- FMUs, instances, set-up, metrics, the store --
is at most twice its loop). No figure here is asserted by the tests; run it on a quiet
machine.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from ..run import PAPER

__all__ = ["bench_spec", "run", "main"]

IGNORED = ("wall_time", "worker")


def bench_spec(runs: int, stop_time: float, step: float):
    """The benchmark's sweep specification (see the module docstring)."""
    from . import Spec

    base = {"preset": "paper", "stop_time": stop_time, "step": step}
    if runs % 20 == 0:
        factors = {"weight_scale": [0.7, 0.85, 1.0, 1.15, 1.3],
                   "noise_std": [0.0, 0.01, 0.02, 0.05],
                   "noise_seed": list(range(1, runs // 20 + 1))}
    else:
        base["noise_std"] = 0.01
        factors = {"noise_seed": list(range(1, runs + 1))}
    return Spec(base=base, factors=factors)


def _comparable(table):
    rows = table.to_pylist()
    return sorted(({k: ("NaN" if v != v else v) for k, v in r.items() if k not in IGNORED}
                   for r in rows), key=lambda r: r["run_id"])


def loop_times(configs, fmus):
    """The stepping-loop time (s) of one run of each configuration, after one run that
    warms the process up (FMUs extracted, libraries loaded)."""
    from .tasks import _simulate

    times = []
    for config in [configs[0]] + list(configs):
        stats = {}
        _simulate(config, fmus, stats=stats)
        times.append(stats["loop_time"])
    return times[1:]


def run(runs=200, stop_time=10.0, step=PAPER.step, workers=(1, 2), fmu_dir=None,
        batch_size=None, out=sys.stdout):
    """Run the benchmark; returns {"times": {workers: (wall time, startup time)}, "ratio",
    "ratio_runs_only", "same_rows", "loop_time" (the runs' stepping loops added up),
    "loop_ratio" (the first cluster size's runs against loop_time)}."""
    from ..fmubuild import build_fmus
    from . import read_rows, run_sweep

    p = lambda *a: print(*a, file=out, flush=True)  # noqa: E731
    with tempfile.TemporaryDirectory(prefix="aspifmu-sweep-bench-") as tmp:
        fmus = {k: str(v) for k, v in
                build_fmus(fmu_dir or Path(tmp) / "fmus", update_sources=False).items()}
        spec = bench_spec(runs, stop_time, step)
        steps = round(stop_time / step)
        p(f"aspifmu sweep benchmark: {len(spec)} runs of {stop_time:g} s at h = {step:g} s "
          f"({steps} steps each), local cluster")
        loops = loop_times([r.config for r in spec.runs()], fmus)
        loop = float(sum(loops))
        times, tables = {}, {}
        for n in workers:
            t0 = time.perf_counter()
            outcome = run_sweep(spec, Path(tmp) / f"w{n}", fmus, workers=n,
                                batch_size=batch_size, progress=False)
            wall = time.perf_counter() - t0
            times[n] = (wall, outcome.startup)
            tables[n] = _comparable(read_rows(Path(tmp) / f"w{n}"))
            p(f"  {n} worker{'s' if n > 1 else ' '}: {wall:8.1f} s  (cluster start "
              f"{outcome.startup:.1f} s, {len(outcome.failed)} failed runs)")
        first, last = workers[0], workers[-1]
        ratio = times[first][0] / times[last][0]
        runs_only = (times[first][0] - times[first][1]) / (times[last][0] - times[last][1])
        same = all(tables[n] == tables[first] for n in workers)
        p(f"  speed-up {last} vs {first} worker(s): {ratio:.2f}x "
          f"(runs alone, without starting the cluster: {runs_only:.2f}x; target >= 1.7x)")
        p(f"  same rows on every cluster size (except wall time, worker): "
          f"{'yes' if same else 'NO'}")
        alone = times[first][0] - times[first][1]
        loop_ratio = alone / loop
        p(f"  {first} worker{'s' if first > 1 else ''}: runs {alone:.2f} s (without the "
          f"cluster start) vs their {len(spec)} stepping loops {loop:.2f} s (one run "
          f"{loop / len(spec) * 1e3:.2f} ms on average): ratio {loop_ratio:.2f} (target <= 3)")
    return {"times": times, "ratio": ratio, "ratio_runs_only": runs_only, "same_rows": same,
            "loop_time": loop, "loop_ratio": loop_ratio}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m aspifmu.sweep.bench",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--runs", type=int, default=200, help="runs in the sweep (default 200)")
    ap.add_argument("--stop-time", type=float, default=10.0, help="s per run (default 10)")
    ap.add_argument("--step", type=float, default=PAPER.step,
                    help=f"step in s (default {PAPER.step:g})")
    ap.add_argument("--workers", type=int, nargs="+", default=[1, 2],
                    help="cluster sizes to compare, first against last (default: 1 2)")
    ap.add_argument("--batch-size", type=int, default=None, help="runs per task")
    ap.add_argument("--fmu-dir", default=None, help="use (or build) the FMUs here")
    args = ap.parse_args(argv)
    if args.runs < 1 or args.stop_time <= 0 or args.step <= 0 or min(args.workers) < 1:
        ap.error("need --runs >= 1, --stop-time > 0, --step > 0, --workers >= 1")
    run(args.runs, args.stop_time, args.step, tuple(args.workers), args.fmu_dir,
        args.batch_size)
    return 0


if __name__ == "__main__":
    sys.exit(main())
