"""``aspifmu sweep SPEC.toml --out DIR [--workers N] [--scheduler ADDRESS] [--resume]
[--keep-trajectories]``: a robustness sweep on Dask, results in Parquet.

Builds the FMUs when missing (``--fmu-dir``), runs every run of the spec that DIR does not
hold yet (docs/sweeps.md), shows a progress bar (runs done, failed, time left), then
prints the summary, writes it to DIR/summary.txt and draws DIR/map.png over the spec's
[plot] axes. Exit status 0 when every run has its row (failed runs included: their row
says why), 130 when interrupted (Ctrl-C; what finished is stored, --resume completes it),
2 on errors.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ._common import build_or_reuse_fmus

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``sweep`` on the argparse `subparsers`."""
    s = subparsers.add_parser(
        "sweep", help="a robustness sweep of closed-loop runs on Dask (Parquet results)",
        description="Run a sweep specification (TOML, docs/sweeps.md) as closed-loop "
        "co-simulations on a local Dask cluster or an existing one; one Parquet row per run.")
    s.add_argument("spec", help="sweep specification (TOML)")
    s.add_argument("--out", required=True, help="results folder (Parquet dataset, summary, map)")
    s.add_argument("--workers", type=int, default=None,
                   help="worker processes of the local cluster (default: the number of cores)")
    s.add_argument("--scheduler", default=None,
                   help="address of an existing Dask scheduler (default: "
                   "$DASK_SCHEDULER_ADDRESS, else a local cluster)")
    s.add_argument("--resume", action="store_true",
                   help="complete the sweep in --out, running only the runs it lacks")
    s.add_argument("--keep-trajectories", action="store_true",
                   help="also store each run's result array in OUT/trajectories/")
    s.add_argument("--batch-size", type=int, default=None,
                   help="runs per Dask task (default: about 200 000 steps per task)")
    s.add_argument("--fmu-dir", default="build/fmus",
                   help="where the FMUs are built (default build/fmus)")
    s.add_argument("--no-progress", action="store_true", help="no progress bar")
    s.set_defaults(func=run)
    return s


def run(args):
    from ..sweep import load_spec, pass_fail_map, read_rows, run_sweep, summary

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers}: need at least one worker")
    if args.batch_size is not None and args.batch_size < 1:
        raise ValueError(f"--batch-size {args.batch_size}: need at least one run per task")
    spec = load_spec(args.spec)
    fmus = build_or_reuse_fmus(args.fmu_dir, use_as_is=None)
    outcome = run_sweep(spec, args.out, fmus, workers=args.workers, scheduler=args.scheduler,
                        resume=args.resume, keep_trajectories=args.keep_trajectories,
                        batch_size=args.batch_size, progress=not args.no_progress)
    table = read_rows(args.out)
    if outcome.interrupted:
        print(f"aspifmu sweep: interrupted; {table.num_rows} of {outcome.total} runs stored "
              f"in {args.out}; rerun with --resume to complete it", file=sys.stderr)
        return 130
    text = summary(table, spec)
    if outcome.skipped:
        text = (f"ran {len(outcome.ran)} runs, {len(outcome.skipped)} were already stored\n"
                + text)
    out = Path(args.out)
    (out / "summary.txt").write_text(text + "\n")
    print(text)
    if spec.plot.get("x") and spec.plot.get("y"):
        path = pass_fail_map(table, spec, out / "map.png")
        print(f"map: {path}")
    print(f"rows: {os.path.join(args.out, 'rows')} ({table.num_rows} runs, "
          f"{outcome.wall_time:.1f} s)")
    return 0
