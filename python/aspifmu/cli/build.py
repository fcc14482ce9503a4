"""``aspifmu build [--params PARAMS.json] [--out DIR] [--fmi-version 2|3|both]``: build the FMUs.

--fmi-version 3 writes FMI 3.0 co-simulation FMUs of the same sources into DIR, ``both``
writes FMI 2.0 into DIR/fmi2/ and FMI 3.0 into DIR/fmi3/; the default is FMI 2.0.

With --params, the FMUs' defaults are the actuator of that parameter file (``aspifmu
identify`` writes it): AspiActuator is its digital twin (ASPI model and tau),
AspiController has that model, tauModel = tau and current limits inside the data's current
range and the model's monotone range; both have the DefaultExperiment step derived from
tau, the parameter set in their documentation and GUIDs of their own
(aspifmu.fmubuild.actuator). A parameter file whose fit.verdict is "does not explain
the data" is refused (one line quoting the verdict) unless --force. Without --params,
the project's default FMUs (the paper's actuator).
"""

from __future__ import annotations

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``build`` on the argparse `subparsers`."""
    b = subparsers.add_parser(
        "build", help="build both FMUs (with --params: whose defaults are that actuator)",
        description="Build AspiActuator.fmu and AspiController.fmu. With --params the FMUs "
        "default to the actuator of the parameter file, so that no start value needs to be "
        "set.")
    b.add_argument("--params", default=None,
                   help="parameter file from 'aspifmu identify' (default: the paper's actuator)")
    b.add_argument("--out", default="build/fmus", help="output folder (default build/fmus)")
    b.add_argument("--force", action="store_true",
                   help="build from a parameter file whose fit.verdict is 'does not explain "
                   "the data'")
    b.add_argument("--fmi-version", default="2", choices=("2", "3", "both"),
                   help="2 (default), 3, or both (into OUT/fmi2/ and OUT/fmi3/)")
    b.set_defaults(func=run)
    return b


def run(args):
    """Build, print what was built; 0."""
    from fmpy import read_model_description

    from ..fmubuild import build_fmus, version_folders
    from ..fmubuild.actuator import build_actuator_fmus
    from ..paramfile import ActuatorParameters
    from ..verdict import DOES_NOT_EXPLAIN

    params = None
    if args.params is not None:
        params = ActuatorParameters.load(args.params)
        verdict = params.fit.get("verdict")
        if verdict == DOES_NOT_EXPLAIN and not args.force:
            why = "; ".join(params.fit.get("verdict_reasons", [])[:1])
            raise ValueError(f"{args.params}: fit.verdict = {verdict!r}"
                             + (f" ({why})" if why else "")
                             + "; the FMUs would not be this actuator: build anyway with --force")
    built = []
    for version, out in version_folders(args.out, args.fmi_version).items():
        if params is None:
            fmus = build_fmus(out, force=True, update_sources=False, fmi_version=version)
        else:
            fmus = build_actuator_fmus(params, out, fmi_version=version)
        built += fmus.values()
    for path in built:
        md = read_model_description(str(path))
        starts = {v.name: v.start for v in md.modelVariables}
        shown = ", ".join(f"{k} = {float(starts[k]):.6g}"
                          for k in ("tau", "tauModel", "tauMin", "vMin", "vMax") if k in starts)
        print(f"{path}: GUID {md.guid}, default step {float(md.defaultExperiment.stepSize):g} s"
              + (f", {shown}" if shown else ""))
    return 0
