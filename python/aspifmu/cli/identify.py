"""``aspifmu identify DATA.csv [MORE.csv ...] [--out PARAMS.json] [--report REPORT.json] [--quasi-static]
[--r ...] [--c ...] [--n-play N] [--tau-min S] [--tau-max S]``: fit the actuator to measured data and write its
parameter file.

DATA.csv has a header row naming the columns time, v and x in any case, each with an
optional unit (``x [um]``, ``x [m]``, ``x [nm]``, ``v [A]``, ``v [mA]``, ``time [s]``,
``time [ms]``; aspifmu.csvio), separated by commas, semicolons or tabs; other columns are
ignored; columns named otherwise are given by --time-col, --v-col, --x-col (a header's
name with or without its unit, any case). v[k] is the current applied from time[k] on, x[k] the displacement measured at
time[k]. The sample time is taken from the time column (must be uniform) and the time
constant tau is identified with the weights, unless --quasi-static. Thresholds r and
slopes c not given are chosen from the measured current range (aspifmu.structure).
Several files are several records, each from its own initial state, fitted with one set
of weights and one tau (aspifmu.records). Writes
the parameter file (aspifmu.paramfile.ActuatorParameters: the ASPI model, tau, sample
time, structure, current range, fit summary) and prints the summary.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``identify`` on the argparse `subparsers`."""
    i = subparsers.add_parser(
        "identify", help="fit the actuator to (time, v, x) data, write its parameter file",
        description="Fit the ASPI weights and tau to a CSV with a header row naming the "
        "columns time, v and x (any case, optional units such as 'x [nm]', comma, "
        "semicolon or tab separated) and write the parameter file for 'aspifmu build'.")
    i.add_argument("data", nargs="+",
                   help="CSV file with a header row naming time, v, x; several files are "
                   "several records, each from its own initial state, fitted together")
    i.add_argument("--out", default="params.json", help="parameter file (default: params.json)")
    i.add_argument("--report", default=None, help="also write the fit report as JSON here")
    i.add_argument("--quasi-static", action="store_true",
                   help="fit without dynamics (ignore the sample time; no tau; the file "
                   "needs no time column)")
    for role, example in (("time", "'Time [ms]' or Time"), ("v", "Current"),
                          ("x", "Displacement")):
        i.add_argument(f"--{role}-col", default=None, metavar="NAME",
                       help=f"the header's name of the {role} column when it is not "
                       f"'{role}' (with or without its bracketed unit, any case; the unit "
                       f"still applies), e.g. {example}")
    i.add_argument("--validate", nargs="+", default=None, metavar="FILE",
                   help="records held out for validation (default: the last record, or the "
                   "last 20 %% of a single record, which the fit then does not see)")
    i.add_argument("--threshold", type=float, default=None, metavar="PERCENT",
                   help="validation error (eq. 87, %%) up to which the model explains the "
                   "data (default 5; recorded in the file)")
    i.add_argument("--r", type=float, nargs="+", default=None,
                   help="play thresholds r_1..r_n in A (default: chosen from the current range)")
    i.add_argument("--c", type=float, nargs="+", default=None,
                   help="shift slopes c_1..c_m (default: chosen from the current range)")
    i.add_argument("--n-play", type=int, default=None,
                   help="number of plays when the thresholds are chosen (default 8)")
    i.add_argument("--tau-min", type=float, default=None, metavar="S",
                   help="lower bound of the search of tau in s (default 1e-4)")
    i.add_argument("--tau-max", type=float, default=None, metavar="S",
                   help="upper bound of the search of tau in s (default 10)")
    i.set_defaults(func=run)
    return i


def run(args):
    """Fit, write the parameter file (and the report), print the summary; 0."""
    from ..from_data import fit_csv
    from ..structure import DEFAULT_N_PLAY
    from ..verdict import THRESHOLD_PERCENT

    tau_bounds = None
    if args.tau_min is not None or args.tau_max is not None:
        if args.quasi_static:
            raise ValueError("--tau-min/--tau-max: a quasi-static fit has no tau; drop them "
                             "or --quasi-static")
        tau_bounds = (1e-4 if args.tau_min is None else args.tau_min,
                      10.0 if args.tau_max is None else args.tau_max)
        if not 0.0 < tau_bounds[0] < tau_bounds[1]:
            raise ValueError(f"--tau-min {tau_bounds[0]:g} --tau-max {tau_bounds[1]:g}: need "
                             "0 < tau-min < tau-max (seconds)")
    params, rep = fit_csv(args.data, r=args.r, c=args.c, quasi_static=args.quasi_static,
                          time_col=args.time_col, v_col=args.v_col, x_col=args.x_col,
                          validate=args.validate or (),
                          threshold=THRESHOLD_PERCENT if args.threshold is None else args.threshold,
                          n_play=DEFAULT_N_PLAY if args.n_play is None else args.n_play,
                          tau_bounds=tau_bounds)
    out = Path(args.out)
    params.save(out)
    if args.report:
        Path(args.report).write_text(json.dumps(rep.to_dict(), indent=2) + "\n")
    lo, hi = params.current_range
    n_records = params.fit["n_records"]
    records = f" in {n_records} records" if n_records > 1 else ""
    print(f"identified {rep.n_samples} samples{records}: model error (eq. 87) "
          f"{rep.model_error_percent:.3f} %, rms {rep.rms_error:.4g} um"
          + (f", tau = {rep.tau:.6g} s" if rep.tau is not None else " (quasi-static)"))
    if rep.tau_interval is not None:
        t_lo, t_hi = rep.tau_interval
        print(f"  tau interval [{t_lo:.6g}, {t_hi:.6g}] s (ratio {t_hi / t_lo:.3g}): "
              + ("identifiable" if rep.tau_identifiable else "NOT identifiable"))
    print(f"  current range {lo:.6g} .. {hi:.6g} A; {params.structure['description']}")
    a = params.aspi
    for name in ("p0", "p", "r", "q", "c", "g1", "g2"):
        val = getattr(a, name)
        print(f"  {name} = {np.round(val, 5).tolist() if hasattr(val, 'tolist') else round(val, 5)}")
    v_min, v_max = params.current_limits()
    print(f"  FMU defaults: step <= {params.default_step():g} s, vMin {v_min:.6g} A, "
          f"vMax {v_max:.6g} A")
    for note in params.fit["warnings"]:
        print(f"  warning: {note}")
    if params.step_note():
        print(f"  note: {params.step_note()}")
    print(f"parameter file written to {out}")
    _print_verdict(params.fit)
    return 0


def _print_verdict(fit):
    """The verdict, last and set apart: what the user must read before building."""
    from ..verdict import EXPLAINS

    sign = ">" if fit["validation_error_percent"] > fit["verdict_threshold_percent"] else "<="
    print(f"VERDICT: the model {fit['verdict']} -- validation error (eq. 87) "
          f"{fit['validation_error_percent']:.3f} % {sign} {fit['verdict_threshold_percent']:g} %"
          f" on {fit['validation']}; fit error {fit['model_error_percent']:.3f} %")
    for reason in fit["verdict_reasons"]:
        print(f"  - {reason}")
    if fit["verdict"] != EXPLAINS:
        print("  'aspifmu build --params' refuses this file unless given --force")
