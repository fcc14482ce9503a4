"""Command line: ``aspifmu <subcommand>`` (also ``python -m aspifmu``).

Each subcommand is one module of this package with ``add_parser(subparsers)``, which
registers its arguments and ``set_defaults(func=run)``, and ``run(args)``, which returns the
exit status. To add a subcommand, add its module and its name to `SUBCOMMANDS`.

Exit status: what ``run`` returns (0 on success); 2 on a usage error or when the command
raises ValueError, RuntimeError, OSError or MemoryError, reported as one line
``aspifmu <subcommand>: error: ...`` on stderr. Warnings are printed as one line
``aspifmu <subcommand>: warning: ...``.
"""

from __future__ import annotations

import argparse
import importlib
import sys
import warnings

from .._version import __version__

__all__ = ["SUBCOMMANDS", "main", "parser"]

#: Modules of this package that are subcommands, in the order ``aspifmu --help`` lists them.
SUBCOMMANDS = [
    "reproduce",
    "identify",
    "simulate",
    "sweep",
    "ssp",
    "build",
    "excite",
]


def parser():
    """The argparse parser of ``aspifmu`` with every subcommand of `SUBCOMMANDS`."""
    p = argparse.ArgumentParser(
        prog="aspifmu", description="ASPI hysteresis FMUs: reproduce the paper's experiments, "
        "identify a model from data, run one co-simulation.")
    p.add_argument("--version", action="version", version=f"aspifmu {__version__}")
    sub = p.add_subparsers(dest="command", metavar="{" + ",".join(SUBCOMMANDS) + "}")
    for name in SUBCOMMANDS:
        importlib.import_module(f"{__name__}.{name}").add_parser(sub)
    return p


def main(argv=None):
    """Run ``aspifmu`` with `argv` (default: sys.argv[1:]); return the exit status."""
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
