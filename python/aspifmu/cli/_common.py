"""Helpers shared by the subcommands of :mod:`aspifmu.cli`."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

__all__ = ["DeprecatedOption", "build_or_reuse_fmus", "fmus_as_they_are"]


class DeprecatedOption(argparse.Action):
    """An old spelling of an option: stores into the new option's dest and prints one line
    ``aspifmu <cmd>: warning: OLD is deprecated; use NEW`` (hidden from --help)."""

    def __init__(self, option_strings, dest, new, **kwargs):
        kwargs.setdefault("help", argparse.SUPPRESS)
        super().__init__(option_strings, dest, **kwargs)
        self.new = new

    def __call__(self, parser, namespace, values, option_string=None):
        print(f"{parser.prog}: warning: {option_string} is deprecated; use {self.new}",
              file=sys.stderr)
        setattr(namespace, self.dest, values)


def build_or_reuse_fmus(fmu_dir, rebuild=False, ids=None, use_as_is="--fmus", fmi_version=2):
    """The project's FMUs (FMI `fmi_version`, 2 or 3) in `fmu_dir`, reused, rebuilt or
    built there when they are missing or stale (aspifmu.fmubuild.cache); {model id: path}.

    An FMU there that is not the project's build (no stamp, changed, of ``aspifmu build
    --params``) is never replaced: ValueError, one line naming the option `use_as_is` that
    takes FMUs as they are (None: the command has none; a new folder is the way out).
    Leaves fmu_src/ as it is (``python build.py --update-sources`` is the developer's
    command that refreshes the committed modelDescription.xml).
    """
    from ..fmubuild.cache import NotProjectFmus, project_fmus

    try:
        return {k: str(v) for k, v in project_fmus(fmu_dir, ids, rebuild, fmi_version).items()}
    except NotProjectFmus as exc:
        way = (f"to use the FMUs there as they are, give {use_as_is} {fmu_dir}"
               if use_as_is else "give --fmu-dir a new folder for the project's FMUs")
        raise ValueError(f"--fmu-dir {fmu_dir}: {exc}: {way}") from None


def fmus_as_they_are(folder, ids):
    """``--fmus DIR``: {model id: path} of ``DIR/<Id>.fmu`` for `ids`, used as they are
    (nothing is built or written there); ValueError naming a missing one."""
    folder = Path(folder)
    fmus = {m: folder / f"{m}.fmu" for m in ids}
    for path in fmus.values():
        if not path.is_file():
            raise ValueError(f"--fmus {folder}: no {path.name} there "
                             "(aspifmu build --params ... --out DIR makes the actuator's)")
    return {m: str(p) for m, p in fmus.items()}
