"""Command line: ``aspifmu reproduce | identify | simulate`` (also ``python -m aspifmu``).

reproduce [--out DIR] [--fmu-dir DIR] [--rebuild]
    The main job. Builds the FMUs into DIR/fmus (or --fmu-dir) when they are missing or
    older than their sources (aspifmu.fmubuild.build_fmus), runs every experiment of
    MODEL.md section 9 as co-simulations of the two FMUs (aspifmu.experiments.run_all),
    writes CSV results, PNG figures and report.md into DIR (default: results/) and prints
    the report's table. Exit status: 0 when every claim holds, 1 when at least one does not
    (the report says which), 2 on a usage error or a failure to build or simulate.

identify DATA.csv [--out PARAMS.json] [--report REPORT.json] [--quasi-static] [--r ...] [--c ...]
    Fits the ASPI model to measured data: a CSV with a header row naming the columns
    time, v, x (other columns are ignored); v[k] is the current applied from time[k] on,
    x[k] the displacement measured at time[k]. The sample time is taken from the time
    column (must be uniform) and the time constant tau is identified with the weights,
    unless --quasi-static. Thresholds r and slopes c default to the paper's. Writes the
    parameters as JSON (aspifmu.AspiParameters.load reads it back) and prints the report.

simulate [--mode 0|1] [--stop-time S] [--step H] [--algorithm gauss-seidel|jacobi] ...
    One co-simulation of AspiController and AspiActuator in the loop of the closed-loop
    experiment (plant.x -> controller.x, controller.v -> plant.v) with
    xd = A sin(2 pi f t), dxd = its derivative. Mode 1: prescribed performance adaptive
    control; mode 0: the inverse compensator alone (it ignores x). Writes every output of
    both instances as CSV (--out) and prints a summary.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
import warnings
from pathlib import Path

import numpy as np


def _fmus(fmu_dir, rebuild=False):
    """Build (only when missing or stale) and return {model id: path}; leaves fmu_src/ as
    it is (``python build.py`` is the developer's command that also refreshes the
    committed modelDescription.xml)."""
    from .fmubuild import build_fmus
    return {k: str(v) for k, v in build_fmus(fmu_dir, force=rebuild, update_sources=False).items()}


def cmd_reproduce(args):
    from . import experiments, report

    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    fmus = _fmus(args.fmu_dir or out / "fmus", args.rebuild)
    results = experiments.run_all(fmus, progress=None)
    runtime = time.perf_counter() - t0
    path = report.write_report(results, out, runtime=runtime, fmus=fmus)
    print(report.table(results))
    ok = all(r.holds for r in results)
    print(f"\n{'Every claim holds' if ok else 'SOME CLAIMS DO NOT HOLD'}; report: {path} "
          f"({time.perf_counter() - t0:.1f} s)")
    return 0 if ok else 1


def _read_columns(path, names):
    from .cosim import read_csv
    data = read_csv(path)
    missing = [n for n in names if n not in data.dtype.names]
    if missing:
        raise ValueError(f"{path}: no column {missing[0]!r} (columns: "
                         f"{', '.join(data.dtype.names)}); the header must name time, v, x")
    return [np.asarray(data[n], dtype=float) for n in names]


def cmd_identify(args):
    from . import identify, paper_parameters

    t, v, x = _read_columns(args.data, ["time", "v", "x"])
    paper = paper_parameters()
    r = paper.r if args.r is None else np.asarray(args.r, dtype=float)
    c = paper.c if args.c is None else np.asarray(args.c, dtype=float)
    dt = None
    if not args.quasi_static:
        steps = np.diff(t)
        if len(steps) == 0 or not np.all(steps > 0):
            raise ValueError(f"{args.data}: the time column must increase")
        dt = float(np.mean(steps))
        if np.max(np.abs(steps - dt)) > 1e-6 * dt:
            raise ValueError(f"{args.data}: the time column is not uniformly sampled "
                             f"(steps {steps.min():.6g} .. {steps.max():.6g} s); resample it "
                             "or use --quasi-static")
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


def cmd_simulate(args):
    from . import AspiParameters
    from .cosim import write_csv
    from .experiments.closed_loop import closed_loop

    fmus = _fmus(args.fmu_dir)
    model = AspiParameters.load(args.model) if args.model else None
    freq = args.frequency
    if freq is None:
        freq = 1.0 / (2 * math.pi) if args.mode == 1 else 1.0
    res, track = closed_loop(
        fmus, stop_time=args.stop_time, step=args.step, tau=args.tau, x0=args.x0,
        model=model, resolution=args.resolution, noise=args.noise, seed=args.seed,
        amplitude=args.amplitude, frequency=freq, algorithm=args.algorithm,
        weight_scale=args.weight_scale, mode=args.mode,
        progress=True if args.progress else None)
    write_csv(res, args.out)
    window = min(5.0, args.stop_time)
    late = track["time"] >= args.stop_time - window - 0.5 * args.step
    # Row k+1 of the controller holds sample t_k's u_d and v. Gauss-Seidel (controller
    # first): the plant holds that v over [t_k, t_k+1), so its u = Pi[v] is in row k+1 too;
    # Jacobi: the plant holds the previous sample's v, so the matching u is one row later.
    lag = 1 if args.algorithm == "jacobi" else 0
    u, ud = res["plant.u"][1 + lag:], res["controller.ud"][1:len(res) - lag]
    print(f"mode {args.mode}, {args.algorithm}, {len(res) - 1} steps of {args.step:g} s: "
          f"max |x - xd| {np.max(np.abs(track['e'])):.4g} um "
          f"(last {window:g} s: {np.max(np.abs(track['e'][late])):.4g} um), "
          f"max |u - ud| {np.max(np.abs(u - ud)):.3g} um, "
          f"max |v| {np.max(np.abs(track['v'])):.3g} A, "
          f"in funnel: {'yes' if np.all(track['inFunnel']) else 'no'}")
    print(f"result written to {args.out}")
    return 0


def parser():
    p = argparse.ArgumentParser(
        prog="aspifmu", description="ASPI hysteresis FMUs: reproduce the paper's experiments, "
        "identify a model from data, run one co-simulation.")
    sub = p.add_subparsers(dest="command", metavar="{reproduce,identify,simulate}")

    r = sub.add_parser("reproduce", help="run every experiment and write the report",
                       description="Build the FMUs if needed, run every experiment of the paper "
                       "as co-simulations, write CSVs, PNGs and report.md. Exit status 0 when "
                       "every claim holds, 1 when one does not, 2 on errors.")
    r.add_argument("--out", default="results", help="output directory (default: results)")
    r.add_argument("--fmu-dir", default=None, help="where the FMUs are built (default: OUT/fmus)")
    r.add_argument("--rebuild", action="store_true", help="rebuild the FMUs even if up to date")
    r.set_defaults(func=cmd_reproduce)

    i = sub.add_parser("identify", help="fit the ASPI model to (time, v, x) data",
                       description="Fit the ASPI weights and tau to a CSV with columns "
                       "time, v, x (header row).")
    i.add_argument("data", help="CSV file with a header row naming time, v, x")
    i.add_argument("--out", default="params.json", help="parameter JSON (default: params.json)")
    i.add_argument("--report", default=None, help="also write the fit report as JSON here")
    i.add_argument("--quasi-static", action="store_true",
                   help="fit without dynamics (ignore the sample time)")
    i.add_argument("--r", type=float, nargs="+", default=None,
                   help="play thresholds r_1..r_n in A (default: the paper's)")
    i.add_argument("--c", type=float, nargs="+", default=None,
                   help="shift slopes c_1..c_m (default: the paper's)")
    i.set_defaults(func=cmd_identify)

    s = sub.add_parser("simulate", help="one closed- or open-loop co-simulation",
                       description="One co-simulation of AspiController and AspiActuator.")
    s.add_argument("--mode", type=int, choices=(0, 1), default=1,
                   help="controller mode: 0 compensator only, 1 adaptive control (default)")
    s.add_argument("--stop-time", type=float, default=45.0, help="s (default 45)")
    s.add_argument("--step", type=float, default=1e-3, help="communication step in s (default 1e-3)")
    s.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default="gauss-seidel")
    s.add_argument("--amplitude", type=float, default=5.0, help="reference amplitude in um (default 5)")
    s.add_argument("--frequency", type=float, default=None,
                   help="reference frequency in Hz (default: 1/(2 pi) in mode 1, as xd = 5 sin t; 1 in mode 0)")
    s.add_argument("--tau", type=float, default=0.1, help="actuator time constant in s (default 0.1)")
    s.add_argument("--x0", type=float, default=1.8, help="initial displacement in um (default 1.8)")
    s.add_argument("--weight-scale", type=float, default=1.0,
                   help="scale the actuator's true weights p0, p, q (model mismatch; default 1)")
    s.add_argument("--model", default=None,
                   help="parameter JSON of the controller's model (default: the paper's)")
    s.add_argument("--noise", type=float, default=0.0, help="sensor noise std in um (default 0)")
    s.add_argument("--resolution", type=float, default=0.0,
                   help="sensor quantisation in um (default 0; the experiment's: 0.03553)")
    s.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
    s.add_argument("--fmu-dir", default="build/fmus", help="where the FMUs are built (default build/fmus)")
    s.add_argument("--out", default="simulation.csv", help="result CSV (default simulation.csv)")
    s.add_argument("--progress", action="store_true",
                   help="always show a progress bar (default: on a terminal, for runs longer than about 3 s)")
    s.set_defaults(func=cmd_simulate)
    return p


def main(argv=None):
    p = parser()
    args = p.parse_args(argv)
    if not getattr(args, "command", None):
        p.print_help()
        return 2
    def show_warning(message, category, filename, lineno, file=None, line=None):
        # a user-facing message, not Python's "file:line: Category: ... source line" dump
        print(f"aspifmu {args.command}: warning: {message}", file=sys.stderr)

    with warnings.catch_warnings():
        warnings.showwarning = show_warning
        try:
            return args.func(args)
        except (ValueError, RuntimeError, OSError) as exc:
            print(f"aspifmu {args.command}: error: {exc}", file=sys.stderr)
            return 2
        except MemoryError:
            print(f"aspifmu {args.command}: error: out of memory; use a larger --step or a "
                  "shorter --stop-time", file=sys.stderr)
            return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
