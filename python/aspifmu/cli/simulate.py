"""``aspifmu simulate [--preset NAME] [--params PARAMS.json] [--plant-params ...]
[--controller-params ...] [--fmus DIR] [--mode 0|1|2] [--stop-time S] [--step H] ...``: one
co-simulation of the two FMUs.

AspiController and AspiActuator in the loop of the closed-loop experiment
(plant.x -> controller.x, controller.v -> plant.v) with xd = A sin(2 pi f t), dxd = its
derivative (or the preset's reference). Mode 1: prescribed performance adaptive control;
mode 0: the inverse compensator alone (it ignores x); mode 2: the inverse + feedforward + PI
baseline (docs/model.md §8.6). Writes every output of both
instances as CSV (--out) and prints a summary.

The run, one rule for every way of giving the FMUs (docs/presets.md, "What a run is
made of"): the FMUs' own defaults -- start values, and the step and stop time of the
controller's DefaultExperiment (the project's FMUs: the paper's actuator, tau = 0.1 s,
1e-3 s, 45 s) -- with the paper's experiment, x(0) = 1.8 um (plant x0, controller x) and
xd = 5 sin t um; then, each layer overriding the one before: --params (the start values
of the actuator of the file and the step that `aspifmu build --params` gives its FMUs, so
that ``--params P`` and ``--fmus DIR`` built from P are the same run), the preset
(--preset, aspifmu.presets), --plant-params / --controller-params (start values only), the
options given explicitly. --fmus DIR takes the FMUs in DIR as they are (e.g. from
``aspifmu build --params``); --fmu-dir DIR (default build/fmus) is where the project's
FMUs are built and reused, and refuses a folder holding other FMUs (use --fmus for them).

--output-interval S records one row every S seconds (a multiple of the step). A run whose
result would exceed 10 million rows or 2^30 bytes (aspifmu.cosim.master.MAX_OUTPUT_ROWS,
MAX_OUTPUT_BYTES) is refused before it starts, with the rows, the size and an interval
that fits, unless --allow-large-output.

--plant-fmu MY.fmu closes the loop around your own plant model instead of the twin: any
FMI 2.0 co-simulation FMU with a Real input for the current (--plant-input, default v,
in A) and a Real output for the displacement (--plant-output, default x, in um), run on
its own start values; the options that parameterise the twin (--plant-params, --tau,
--weight-scale, --noise, --resolution, --seed) are refused with it, --params then
applies to the controller alone (docs/validate.md).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..cosim.master import DEFAULT_SPIN, MAX_OUTPUT_BYTES, MAX_OUTPUT_ROWS, OutputTooLarge
from ..run import PAPER, SENSOR
from ._common import DeprecatedOption, build_or_reuse_fmus, fmus_as_they_are

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``simulate`` on the argparse `subparsers`."""
    s = subparsers.add_parser("simulate", help="one closed- or open-loop co-simulation",
                              description="One co-simulation of AspiController and AspiActuator.")
    s.add_argument("--preset", default=None,
                   help="start values, step, stop time and reference of a preset: paper, fast "
                   "or a preset JSON file (docs/presets.md)")
    s.add_argument("--params", default=None,
                   help="parameter file (aspifmu identify) for both FMUs: the actuator's twin "
                   "and the controller's model, tauModel and current limits")
    s.add_argument("--plant-params", default=None,
                   help="parameter file for the actuator alone (its model and tau)")
    s.add_argument("--controller-params", default=None, metavar="PARAMS.json",
                   help="parameter file for the controller alone (model, tauModel, vMin/vMax), "
                   "or a bare AspiParameters JSON of its model (default: the paper's)")
    s.add_argument("--model", dest="controller_params", action=DeprecatedOption,
                   new="--controller-params")
    s.add_argument("--fmus", default=None,
                   help="use AspiActuator.fmu and AspiController.fmu in this folder as they "
                   "are (e.g. from aspifmu build --params) and set only what is asked")
    s.add_argument("--plant-fmu", default=None, metavar="MY.fmu",
                   help="close the loop around this co-simulation FMU (your plant model) "
                   "instead of the twin AspiActuator (docs/validate.md)")
    s.add_argument("--plant-input", default="v", metavar="NAME",
                   help="with --plant-fmu: its Real input for the current in A (default v)")
    s.add_argument("--plant-output", default="x", metavar="NAME",
                   help="with --plant-fmu: its Real output for the displacement in um "
                   "(default x)")
    s.add_argument("--mode", type=int, choices=(0, 1, 2), default=None,
                   help="controller mode: 0 compensator only, 1 adaptive control (default), "
                   "2 inverse + feedforward + PI baseline")
    s.add_argument("--stop-time", type=float, default=None,
                   help="s (default: the controller's DefaultExperiment, "
                   f"{PAPER.stop_time:g} s for the project's FMUs)")
    s.add_argument("--step", type=float, default=None,
                   help="communication step in s (default: the controller's DefaultExperiment, "
                   f"{PAPER.step:g} s for the project's FMUs; with --params that of FMUs built "
                   "from it)")
    s.add_argument("--algorithm", choices=("gauss-seidel", "jacobi"), default=None)
    s.add_argument("--tau-min", type=float, default=None, metavar="S",
                   help="controller tauMin: the smallest time constant the actuator may have, "
                   "<= tauModel; the step limits and zetaHat's cap cover [tauMin, tauModel] "
                   "(default: the controller's, 0 = tauModel; docs/timescale.md)")
    s.add_argument("--filter-tau", type=float, default=None, metavar="S",
                   help="controller filterTau: the measurement filter's time constant at "
                   "tauModel = 0.1 s, 0 = off (default: the controller's; docs/timescale.md)")
    s.add_argument("--amplitude", type=float, default=None,
                   help=f"reference amplitude in um (default {PAPER.amplitude:g})")
    s.add_argument("--frequency", type=float, default=None,
                   help="reference frequency in Hz (default: 1/(2 pi) in modes 1 and 2, as xd = 5 sin t; 1 in mode 0)")
    s.add_argument("--tau", type=float, default=None,
                   help=f"actuator time constant in s (default: the FMU's, {PAPER.tau:g} for the "
                   "project's)")
    s.add_argument("--x0", type=float, default=None, help=f"initial displacement in um (default {PAPER.x0:g})")
    s.add_argument("--weight-scale", type=float, default=1.0,
                   help="scale the actuator's true weights p0, p, q (model mismatch; default 1)")
    s.add_argument("--noise", type=float, default=None, help="sensor noise std in um (default 0)")
    s.add_argument("--resolution", type=float, default=None,
                   help="sensor quantisation in um (default 0; the experiment's: "
                   f"{SENSOR.resolution:g})")
    s.add_argument("--seed", type=int, default=None, help="noise seed (default 1)")
    s.add_argument("--fmu-dir", default="build/fmus",
                   help="where the project's FMUs are built and reused (default build/fmus); "
                   "a folder of other FMUs is refused, use --fmus for those")
    s.add_argument("--out", default="simulation.csv", help="result CSV (default simulation.csv)")
    s.add_argument("--output-interval", type=float, default=None, metavar="S",
                   help="record every S seconds only (a multiple of the step; default: "
                   "every step)")
    s.add_argument("--allow-large-output", action="store_true",
                   help="run even when the result would exceed 10 million rows or 1.07 GB "
                   "(aspifmu.cosim.MAX_OUTPUT_ROWS, MAX_OUTPUT_BYTES)")
    s.add_argument("--realtime", action="store_true",
                   help="pace the run to wall-clock time (hardware in the loop) and print "
                        "its deadline misses and lateness")
    s.add_argument("--spin", type=float, default=DEFAULT_SPIN, metavar="SECONDS",
                   help=f"with --realtime, busy-wait the last SECONDS before each deadline "
                        f"(default {DEFAULT_SPIN:g}; 0: sleep through every wait)")
    s.add_argument("--progress", action="store_true",
                   help="always show a progress bar (default: on a terminal, for runs longer than about 3 s)")
    s.set_defaults(func=run)
    return s


def _given(**values):
    return {k: v for k, v in values.items() if v is not None}


def _controller_file(path):
    """Controller start values from a parameter file (model, tauModel, current limits) or
    from a bare AspiParameters file (the model alone)."""
    import json

    from .. import AspiParameters, start_values
    from ..paramfile import FORMAT, ActuatorParameters

    text = Path(path).read_text(encoding="utf-8")
    try:
        fmt = json.loads(text).get("format")
    except (json.JSONDecodeError, AttributeError):
        fmt = None
    if fmt == FORMAT:
        return ActuatorParameters.load(path).controller_start_values()
    try:
        return start_values(AspiParameters.from_json(text))
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None


def _setup(args):
    """(fmus, plant start values, controller start values, reference, stop, step,
    algorithm) by the rule of the module docstring."""
    from fmpy import read_model_description

    from .. import paper_parameters, presets, start_values
    from ..fmubuild.actuator import actuator_step
    from ..paramfile import ActuatorParameters
    from ..reference import Sine

    if not args.plant_fmu and (args.plant_input, args.plant_output) != ("v", "x"):
        raise ValueError("--plant-input/--plant-output: name the ports of --plant-fmu; give "
                         "it too")
    if args.plant_fmu:
        given = [flag for key, flag in _TWIN_OPTIONS.items() if getattr(args, key) is not None]
        if args.weight_scale != 1.0:
            given.append("--weight-scale")
        if given:
            raise ValueError(f"{', '.join(given)}: set the twin AspiActuator, not --plant-fmu "
                             "(which runs on its own start values); drop them")
    ids = ("AspiActuator", "AspiController")
    if args.fmus is not None:  # the plant of --plant-fmu replaces the folder's actuator
        fmus = fmus_as_they_are(args.fmus, [m for m in ids
                                            if not (args.plant_fmu and m == "AspiActuator")])
    else:
        fmus = build_or_reuse_fmus(args.fmu_dir, ids=list(ids))
    exp = read_model_description(fmus["AspiController"]).defaultExperiment
    run = {"stop_time": float(exp.stopTime), "step": float(exp.stepSize)}
    plant = {"x0": PAPER.x0}
    ctrl = {"x": PAPER.x0}
    if args.params:  # the run of the FMUs built from it: their defaults and their step
        actuator = ActuatorParameters.load(args.params)
        run["step"] = actuator_step(actuator, fmus["AspiController"])
    reference, algorithm = None, "gauss-seidel"
    if args.preset:
        p = presets.load(args.preset)
        run.update(stop_time=p.stop_time, step=p.step)
        plant.update(p.plant)
        ctrl.update(p.controller)
        if "x0" in p.plant:
            ctrl["x"] = p.plant["x0"]
        reference, algorithm = p.reference, p.algorithm
    plant_file = args.plant_params or args.params
    ctrl_file = args.controller_params or args.params
    truth = paper_parameters()
    if plant_file:
        actuator = ActuatorParameters.load(plant_file)
        plant.update(actuator.plant_start_values())
        truth = actuator.aspi
    if ctrl_file:
        ctrl.update(_controller_file(ctrl_file))
    if args.weight_scale != 1.0:
        s = args.weight_scale
        plant.update(start_values(truth.replace(p0=truth.p0 * s, p=truth.p * s, q=truth.q * s)))
    plant.update(_given(tau=args.tau, x0=args.x0, sensorResolution=args.resolution,
                        noiseStd=args.noise, seed=args.seed))
    ctrl.update(_given(mode=args.mode, x=args.x0, tauMin=args.tau_min, filterTau=args.filter_tau))
    run.update(_given(stop_time=args.stop_time, step=args.step))
    algorithm = args.algorithm or algorithm
    mode = ctrl.get("mode", 1)
    if reference is None or args.amplitude is not None or args.frequency is not None:
        freq = args.frequency
        if freq is None:
            freq = PAPER.omega / (2 * math.pi) if mode != 0 else 1.0
        amplitude = PAPER.amplitude if args.amplitude is None else args.amplitude
        reference = Sine(amplitude, 2 * math.pi * freq)
    if args.plant_fmu:
        fmus, plant = _own_plant(args, fmus, ctrl)
    return fmus, plant, ctrl, reference, run["stop_time"], run["step"], algorithm, mode


_TWIN_OPTIONS = {"plant_params": "--plant-params", "tau": "--tau", "noise": "--noise",
                 "resolution": "--resolution", "seed": "--seed"}


def _own_plant(args, fmus, ctrl):
    """(fmus with --plant-fmu as the plant, its start values: none) after checking that
    the FMU has the ports the loop connects."""
    from fmpy import read_model_description

    path = Path(args.plant_fmu)
    if not path.is_file():
        raise ValueError(f"--plant-fmu {path}: no such file")
    try:
        md = read_model_description(str(path))
    except Exception as exc:  # fmpy raises several kinds on a file that is no FMU
        raise ValueError(f"--plant-fmu {path}: not a readable FMU ({exc})") from None
    if md.coSimulation is None:
        raise ValueError(f"--plant-fmu {path}: not a co-simulation FMU (export it for "
                         "co-simulation)")
    for flag, name, causality in (("--plant-input", args.plant_input, "input"),
                                  ("--plant-output", args.plant_output, "output")):
        reals = [v.name for v in md.modelVariables
                 if v.causality == causality and v.type == "Real"]
        if name not in reals:
            raise ValueError(f"{flag} {name}: {path.name} has no Real {causality} of that "
                             f"name (its Real {causality}s: {', '.join(reals) or 'none'})")
    if args.x0 is None:
        ctrl.pop("x", None)   # the plant starts where its own start values put it
    return {**fmus, "AspiActuator": str(path)}, {}


def _too_large(exc, stop, step):
    """The refusal of a run whose result is too large, with the option that thins it."""
    n = int(round(stop / step))
    row_bytes = exc.nbytes / exc.rows
    need = max(exc.every, math.ceil(n / (MAX_OUTPUT_ROWS - 1)),
               math.ceil(n * row_bytes / (MAX_OUTPUT_BYTES - row_bytes)))
    k = next(k for k in range(need, n + 1) if n % k == 0)
    return (f"{n} steps of {step:g} s would record {exc.rows} rows, "
            f"{exc.nbytes / 1e9:.3g} GB in memory (limit {MAX_OUTPUT_ROWS} rows, "
            f"{MAX_OUTPUT_BYTES / 1e9:.3g} GB): record fewer with --output-interval "
            f"{k * step:g} (a row every {k} steps) or more, or pass --allow-large-output")


def _with_chatter(res, stop, funnel):
    """(funnel verdict, "chatter ..., " text) from the controller's chatter monitor: a loop
    that holds its funnel while its current chatters is not reported as a plain yes."""
    from ..chatter import THRESHOLD, after_start, describe

    after = after_start(res["time"], stop)
    if not after.any():
        return funnel, ""
    peak = float(np.max(res["controller.chatter"][after]))
    text, chatters = describe(peak, float(np.max(res["controller.dvRms"][after])))
    if chatters and funnel == "yes":
        funnel = (f"yes, but the current chatters (chatter {peak:.2f} >= {THRESHOLD:g}): a "
                  "period-2 oscillation of the sampled loop; see the controller's warning")
    return funnel, text + ", "


def run(args):
    """Run the co-simulation, write the CSV, print the summary; 0."""
    from ..cosim import write_csv
    from ..experiments.closed_loop import run_loop
    from ..experiments.compensation import compensation_error

    fmus, plant, ctrl, reference, stop, step, algorithm, mode = _setup(args)
    stats = {}
    try:
        res, track = run_loop(fmus, ctrl, plant, reference, stop, step, algorithm=algorithm,
                              progress=True if args.progress else None,
                              realtime=args.realtime, stats=stats, spin=args.spin,
                              output_interval=args.output_interval,
                              plant_ports=(args.plant_input, args.plant_output),
                              allow_large_output=args.allow_large_output)
    except OutputTooLarge as exc:
        raise ValueError(_too_large(exc, stop, step)) from None
    write_csv(res, args.out)
    every = stats["steps"] // (len(res) - 1)
    window = min(5.0, stop)
    late = track["time"] >= stop - window - 0.5 * step * every
    # Jacobi pairs each u with the u_d of the row before, which thinning does not record
    if "plant.u" not in res.dtype.names:
        residual = "n/a (the plant has no output u)"
    else:
        residual = (f"{np.max(np.abs(compensation_error(res, algorithm))):.3g} um"
                    if every == 1 or algorithm == "gauss-seidel" else "n/a (thinned Jacobi)")
    resets = (f", funnel resets: {int(res['controller.funnelResets'][-1])}"
              if "controller.funnelResets" in res.dtype.names else "")
    thinned = f", a row every {every} steps" if every > 1 else ""
    funnel = "yes" if np.all(track["inFunnel"]) else "no"
    monitor = ""
    if "controller.chatter" in res.dtype.names:
        funnel, monitor = _with_chatter(res, stop, funnel)
    print(f"mode {mode}, {algorithm}, {stats['steps']} steps of {step:g} s{thinned}: "
          f"max |x - xd| {np.max(np.abs(track['e'])):.4g} um "
          f"(last {window:g} s: {np.max(np.abs(track['e'][late])):.4g} um), "
          f"max |u - ud| {residual}, "
          f"max |v| {np.max(np.abs(track['v'])):.3g} A, "
          f"{monitor}in funnel: {funnel}{resets}")
    if args.realtime:
        print(f"real time: loop {stats['loop_time']:.4f} s for {stop:g} s, "
              f"{stats['deadline_misses']} of {stats['steps']} steps started more than "
              f"h/2 late, lateness max {stats['lateness_max'] * 1e6:.0f} us, "
              f"p99 {stats['lateness_p99'] * 1e6:.0f} us")
    print(f"result written to {args.out}")
    return 0
