"""``aspifmu ssp [--preset paper|fast|FILE] [--fmus DIR | --params P | --fmu-dir DIR]
[--fmi-version 2|3] [--out closed_loop.ssp]``: the closed loop as an SSP 1.0 archive
(reference, controller and plant FMUs, FMI 2.0 or 3.0, connections, start values and
step), for OMSimulator, OMEdit and other SSP tools (`aspifmu.ssp`).

Which FMUs the archive carries, byte for byte: ``--fmus DIR`` those in DIR as they are
(AspiReference.fmu, when DIR has none, the project's, built in a temporary folder);
``--params P`` those ``aspifmu build --params P`` makes (built in a temporary folder);
otherwise the project's, built or reused in ``--fmu-dir`` (default build/fmus, with
--fmi-version 3 build/fmus/fmi3), which refuses a folder of other FMUs (use --fmus for
those). Start values and step follow the rule of docs/presets.md ("What a run is made
of"): with --fmus or --params and no --preset, the FMUs' own defaults and
DefaultExperiment with x(0) = 1.8 um and xd = 5 sin t um, the run ``aspifmu simulate``
makes of them; otherwise the preset (default paper).
"""

from __future__ import annotations

import tempfile
from pathlib import Path

from ..run import PAPER
from ._common import build_or_reuse_fmus, fmus_as_they_are

__all__ = ["add_parser", "run"]

_IDS = ("AspiReference", "AspiController", "AspiActuator")


def add_parser(subparsers):
    """Register ``ssp`` on the argparse `subparsers`."""
    s = subparsers.add_parser("ssp", help="write the closed loop as an SSP archive",
                              description="Write the closed loop (reference, controller, plant) as an "
                                          "SSP 1.0 archive with the run's start values and step.")
    s.add_argument("--preset", default=None,
                   help="a shipped preset (paper, fast) or a preset JSON file (default: paper; "
                   "with --fmus or --params the FMUs' own defaults)")
    s.add_argument("--out", default="closed_loop.ssp", help="the archive to write (default closed_loop.ssp)")
    which = s.add_mutually_exclusive_group()
    which.add_argument("--fmus", default=None, metavar="DIR",
                       help="carry the FMUs in DIR as they are (e.g. from aspifmu build --params)")
    which.add_argument("--params", default=None, metavar="PARAMS.json",
                       help="carry FMUs built from this parameter file (aspifmu identify)")
    which.add_argument("--fmu-dir", default=None,
                       help="where the project's FMUs are built and reused (default build/fmus, "
                       "with --fmi-version 3 build/fmus/fmi3)")
    s.add_argument("--fmi-version", type=int, default=2, choices=(2, 3),
                   help="FMI 2.0 (default) or FMI 3.0 co-simulation FMUs in the archive "
                   "(with --fmus: those in DIR)")
    s.set_defaults(func=run)
    return s


def _fmus_run(controller_fmu):
    """The run of FMUs as they are (docs/presets.md): their DefaultExperiment, x(0) =
    1.8 um, xd = 5 sin t um."""
    from fmpy import read_model_description

    from .. import presets

    exp = read_model_description(str(controller_fmu)).defaultExperiment
    return presets.from_dict({
        "name": "fmus", "description": "the FMUs' own defaults", "step": float(exp.stepSize),
        "stop_time": float(exp.stopTime), "plant": {"x0": PAPER.x0},
        "controller": {"x": PAPER.x0},
        "reference": {"kind": "sine", "amplitude": PAPER.amplitude, "omega": PAPER.omega}})


def run(args):
    """Write the archive and name it; 0."""
    from .. import presets
    from ..fmubuild import build_fmus
    from ..fmubuild.actuator import build_actuator_fmus
    from ..paramfile import ActuatorParameters
    from ..ssp import write_ssp

    preset = presets.load(args.preset) if args.preset is not None else None
    version = args.fmi_version
    with tempfile.TemporaryDirectory(prefix="aspifmu-ssp-") as tmp:
        if args.params is not None:
            fmus = build_actuator_fmus(ActuatorParameters.load(args.params), tmp,
                                       fmi_version=version)
        elif args.fmus is not None:
            has_reference = (Path(args.fmus) / "AspiReference.fmu").is_file()
            fmus = fmus_as_they_are(args.fmus, [m for m in _IDS
                                                if m != "AspiReference" or has_reference])
        else:
            fmu_dir = args.fmu_dir or ("build/fmus/fmi3" if version == 3 else "build/fmus")
            fmus = build_or_reuse_fmus(fmu_dir, ids=list(_IDS), fmi_version=version)
        if "AspiReference" not in fmus:
            fmus.update(build_fmus(Path(tmp) / "reference", ids=["AspiReference"],
                                   fmi_version=version))
        if preset is None and (args.fmus is not None or args.params is not None):
            preset = _fmus_run(fmus["AspiController"])
        elif preset is None:
            preset = presets.load("paper")
        path = write_ssp(args.out, preset, fmus=fmus)
    print(f"{path}: preset {preset.name}, step {preset.step:g} s, stop {preset.stop_time:g} s")
    return 0
