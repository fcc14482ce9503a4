"""Helpers shared by the subcommands of :mod:`aspifmu.cli`."""

from __future__ import annotations

import argparse
import sys

__all__ = ["DeprecatedOption", "build_or_reuse_fmus"]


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


def build_or_reuse_fmus(fmu_dir, rebuild=False, fmi_version=2):
    """Build the FMUs (FMI `fmi_version`, 2 or 3) into `fmu_dir` when they are missing or
    stale; return {model id: path}.

    Leaves fmu_src/ as it is (``python build.py --update-sources`` is the developer's
    command that refreshes the committed modelDescription.xml).
    """
    from ..fmubuild import build_fmus
    return {k: str(v) for k, v in build_fmus(fmu_dir, force=rebuild, update_sources=False,
                                             fmi_version=fmi_version).items()}
