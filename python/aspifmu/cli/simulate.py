"""``aspifmu simulate [--mode 0|1] [--stop-time S] [--step H]
[--algorithm gauss-seidel|jacobi] ...``: one co-simulation of the two FMUs.

AspiController and AspiActuator in the loop of the closed-loop experiment
(plant.x -> controller.x, controller.v -> plant.v) with xd = A sin(2 pi f t), dxd = its
derivative. Mode 1: prescribed performance adaptive control; mode 0: the inverse
compensator alone (it ignores x). Writes every output of both instances as CSV (--out) and
prints a summary.
"""

from __future__ import annotations

import math

import numpy as np

from ._common import DeprecatedOption, build_or_reuse_fmus

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``simulate`` on the argparse `subparsers`."""
    s = subparsers.add_parser("simulate", help="one closed- or open-loop co-simulation",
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
    s.add_argument("--controller-params", default=None, metavar="PARAMS.json",
                   help="parameter JSON of the controller's model (default: the paper's)")
    s.add_argument("--model", dest="controller_params", action=DeprecatedOption,
                   new="--controller-params")
    s.add_argument("--noise", type=float, default=0.0, help="sensor noise std in um (default 0)")
    s.add_argument("--resolution", type=float, default=0.0,
                   help="sensor quantisation in um (default 0; the experiment's: 0.03553)")
    s.add_argument("--seed", type=int, default=1, help="noise seed (default 1)")
    s.add_argument("--fmu-dir", default="build/fmus", help="where the FMUs are built (default build/fmus)")
    s.add_argument("--out", default="simulation.csv", help="result CSV (default simulation.csv)")
    s.add_argument("--realtime", action="store_true",
                   help="pace the run to wall-clock time (hardware in the loop) and print "
                        "its deadline misses and lateness")
    s.add_argument("--progress", action="store_true",
                   help="always show a progress bar (default: on a terminal, for runs longer than about 3 s)")
    s.set_defaults(func=run)
    return s


def run(args):
    """Run the co-simulation, write the CSV, print the summary; 0."""
    from .. import AspiParameters
    from ..cosim import write_csv
    from ..experiments.closed_loop import closed_loop
    from ..experiments.compensation import compensation_error

    fmus = build_or_reuse_fmus(args.fmu_dir)
    controller_params = (AspiParameters.load(args.controller_params)
                         if args.controller_params else None)
    freq = args.frequency
    if freq is None:
        freq = 1.0 / (2 * math.pi) if args.mode == 1 else 1.0
    stats = {}
    res, track = closed_loop(
        fmus, stop_time=args.stop_time, step=args.step, tau=args.tau, x0=args.x0,
        controller_params=controller_params, resolution=args.resolution, noise=args.noise, seed=args.seed,
        amplitude=args.amplitude, frequency=freq, algorithm=args.algorithm,
        weight_scale=args.weight_scale, mode=args.mode,
        progress=True if args.progress else None, realtime=args.realtime, stats=stats)
    write_csv(res, args.out)
    window = min(5.0, args.stop_time)
    late = track["time"] >= args.stop_time - window - 0.5 * args.step
    residual = np.max(np.abs(compensation_error(res, args.algorithm)))
    print(f"mode {args.mode}, {args.algorithm}, {len(res) - 1} steps of {args.step:g} s: "
          f"max |x - xd| {np.max(np.abs(track['e'])):.4g} um "
          f"(last {window:g} s: {np.max(np.abs(track['e'][late])):.4g} um), "
          f"max |u - ud| {residual:.3g} um, "
          f"max |v| {np.max(np.abs(track['v'])):.3g} A, "
          f"in funnel: {'yes' if np.all(track['inFunnel']) else 'no'}")
    if args.realtime:
        print(f"real time: loop {stats['loop_time']:.4f} s for {args.stop_time:g} s, "
              f"{stats['deadline_misses']} of {stats['steps']} steps started more than "
              f"h/2 late, lateness max {stats['lateness_max'] * 1e6:.0f} us, "
              f"p99 {stats['lateness_p99'] * 1e6:.0f} us")
    print(f"result written to {args.out}")
    return 0
