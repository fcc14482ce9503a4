"""``aspifmu identify DATA.csv [--out PARAMS.json] [--report REPORT.json] [--quasi-static]
[--r ...] [--c ...]``: fit the ASPI model to measured data.

DATA.csv has a header row naming the columns time (s), v (A) and x (µm); other columns are
ignored. v[k] is the current applied from time[k] on, x[k] the displacement measured at
time[k]. The sample time is taken from the time column (must be uniform) and the time
constant tau is identified with the weights, unless --quasi-static. Thresholds r and slopes
c default to the paper's. Writes the parameters as JSON (aspifmu.AspiParameters.load reads
it back) and prints the report.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from ._common import read_columns

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``identify`` on the argparse `subparsers`."""
    i = subparsers.add_parser(
        "identify", help="fit the ASPI model to (time, v, x) data",
        description="Fit the ASPI weights and tau to a CSV with a header row naming the "
        "columns time (s), v (A) and x (um).")
    i.add_argument("data", help="CSV file with a header row naming time (s), v (A), x (um)")
    i.add_argument("--out", default="params.json", help="parameter JSON (default: params.json)")
    i.add_argument("--report", default=None, help="also write the fit report as JSON here")
    i.add_argument("--quasi-static", action="store_true",
                   help="fit without dynamics (ignore the sample time)")
    i.add_argument("--r", type=float, nargs="+", default=None,
                   help="play thresholds r_1..r_n in A (default: the paper's)")
    i.add_argument("--c", type=float, nargs="+", default=None,
                   help="shift slopes c_1..c_m (default: the paper's)")
    i.set_defaults(func=run)
    return i


def _uniform_step(t, data):
    """The sample time of the time column `t` of file `data`; ValueError unless uniform."""
    steps = np.diff(t)
    if len(steps) == 0 or not np.all(steps > 0):
        raise ValueError(f"{data}: the time column must increase")
    dt = float(np.mean(steps))
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise ValueError(f"{data}: the time column is not uniformly sampled "
                         f"(steps {steps.min():.6g} .. {steps.max():.6g} s); resample it "
                         "or use --quasi-static")
    return dt


def run(args):
    """Fit, write the parameter JSON (and the report), print the summary; 0."""
    from .. import identify, paper_parameters

    t, v, x = read_columns(args.data, ["time", "v", "x"])
    paper = paper_parameters()
    r = paper.r if args.r is None else np.asarray(args.r, dtype=float)
    c = paper.c if args.c is None else np.asarray(args.c, dtype=float)
    dt = None if args.quasi_static else _uniform_step(t, args.data)
    params, rep = identify(v, x, r, c, dt=dt)
    out = Path(args.out)
    params.save(out)
    summary = rep.to_dict()
    if args.report:
        Path(args.report).write_text(json.dumps(summary, indent=2) + "\n")
    print(f"identified {rep.n_samples} samples: model error (eq. 87) "
          f"{rep.model_error_percent:.3f} %, rms {rep.rms_error:.4g} um"
          + (f", tau = {rep.tau:.6g} s" if rep.tau is not None else " (quasi-static)"))
    for name in ("p0", "p", "q", "g1", "g2"):
        val = getattr(params, name)
        print(f"  {name} = {np.round(val, 5).tolist() if hasattr(val, 'tolist') else round(val, 5)}")
    for flag in ("tau_at_bound", "p0_at_bound", "saturation_active"):
        if summary.get(flag):
            print(f"  warning: {flag}")
    print(f"parameters written to {out}")
    return 0
