"""``aspifmu ssp [--preset paper|fast] [--out closed_loop.ssp] [--fmi-version 2|3]``: the
closed loop as an SSP 1.0 archive (reference, controller and plant FMUs, FMI 2.0 or 3.0,
connections, the preset's start values and step), for OMSimulator, OMEdit and other SSP
tools (`aspifmu.ssp`)."""

from __future__ import annotations

from ._common import build_or_reuse_fmus

__all__ = ["add_parser", "run"]


def add_parser(subparsers):
    """Register ``ssp`` on the argparse `subparsers`."""
    s = subparsers.add_parser("ssp", help="write the closed loop as an SSP archive",
                              description="Write the closed loop (reference, controller, plant) as an "
                                          "SSP 1.0 archive with the preset's start values and step.")
    s.add_argument("--preset", default="paper",
                   help="a shipped preset (paper, fast) or a preset JSON file (default paper)")
    s.add_argument("--out", default="closed_loop.ssp", help="the archive to write (default closed_loop.ssp)")
    s.add_argument("--fmu-dir", default=None,
                   help="where the FMUs are built (default build/fmus, with --fmi-version 3 build/fmus/fmi3)")
    s.add_argument("--fmi-version", type=int, default=2, choices=(2, 3),
                   help="FMI 2.0 (default) or FMI 3.0 co-simulation FMUs in the archive")
    s.set_defaults(func=run)
    return s


def run(args):
    """Write the archive and name it; 0."""
    from .. import presets
    from ..ssp import write_ssp

    preset = presets.load(args.preset)
    fmu_dir = args.fmu_dir or ("build/fmus/fmi3" if args.fmi_version == 3 else "build/fmus")
    path = write_ssp(args.out, preset, fmus=build_or_reuse_fmus(fmu_dir, fmi_version=args.fmi_version))
    print(f"{path}: preset {preset.name}, step {preset.step:g} s, stop {preset.stop_time:g} s")
    return 0
