"""``aspifmu reproduce [--out DIR] [--fmu-dir DIR] [--rebuild] [--format png|svg|pdf]``: the
main job.

Builds the FMUs into DIR/fmus (or --fmu-dir) when they are missing or older than their
sources (aspifmu.fmubuild.build_fmus), runs every experiment of docs/model.md §9 as
co-simulations of the two FMUs (aspifmu.experiments.run_all), writes CSV results, figures
(PNG, or --format svg|pdf) and report.md into DIR (default: results/) and prints the
report's table. Exit status: 0 when every claim holds, 1 when at least one does not (the
report says which), 2 on a usage error or a failure to build or simulate.
"""

from __future__ import annotations

import time
from pathlib import Path

from ._common import build_or_reuse_fmus

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``reproduce`` on the argparse `subparsers`."""
    r = subparsers.add_parser(
        "reproduce", help="run every experiment and write the report",
        description="Build the FMUs if needed, run every experiment of the paper as "
        "co-simulations, write CSVs, figures and report.md. Exit status 0 when every claim "
        "holds, 1 when one does not, 2 on errors.")
    r.add_argument("--out", default="results", help="output directory (default: results)")
    r.add_argument("--fmu-dir", default=None, help="where the FMUs are built (default: OUT/fmus)")
    r.add_argument("--rebuild", action="store_true", help="rebuild the FMUs even if up to date")
    r.add_argument("--format", choices=("png", "svg", "pdf"), default="png",
                   help="figure file format (default: png)")
    r.set_defaults(func=run)
    return r


def run(args):
    """Run every experiment and write the report; 0 when every claim holds, else 1."""
    from .. import experiments, report

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    fmus = build_or_reuse_fmus(args.fmu_dir or out / "fmus", args.rebuild, use_as_is=None)
    results = experiments.run_all(fmus, progress=None)
    runtime = time.perf_counter() - t0
    path = report.write_report(results, out, runtime=runtime, fmus=fmus,
                               assumptions=experiments.ASSUMPTIONS, fmt=args.format)
    print(report.table(results, args.format))
    ok = all(r.holds for r in results)
    print(f"\n{'Every claim holds' if ok else 'SOME CLAIMS DO NOT HOLD'}; report: {path} "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0 if ok else 1
