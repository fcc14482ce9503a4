"""Builds every FMU of fmu_src/ into build/fmus/ (python build.py [--platforms native|all] [--force] [--out DIR] [IDS...]).

The logic lives in aspifmu.fmubuild; this script only makes it runnable from a checkout
without installing the package first."""
import argparse
import sys
from pathlib import Path

import importlib.util

HERE = Path(__file__).resolve().parent

# Load the package aspifmu/fmubuild/ on its own: building the FMUs must not need the
# package's compiled extension (aspifmu/__init__ imports it).
_PACKAGE = HERE / "python" / "aspifmu" / "fmubuild"
_spec = importlib.util.spec_from_file_location("aspifmu_fmubuild", _PACKAGE / "__init__.py",
                                               submodule_search_locations=[str(_PACKAGE)])
fmubuild = importlib.util.module_from_spec(_spec)
sys.modules[_spec.name] = fmubuild  # relative imports and dataclasses look it up by name
_spec.loader.exec_module(fmubuild)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("ids", nargs="*", help="model identifiers (default: every fmu_src/<Id>/model.c)")
    ap.add_argument("--out", default=str(HERE / "build" / "fmus"), help="output folder (default: build/fmus)")
    ap.add_argument("--force", action="store_true", help="rebuild even when nothing changed")
    ap.add_argument("--platforms", default="native",
                    help="native (the host's platform with $CC, default), all (linux64, win64 and darwin64 "
                         "with the Zig toolchain from the ziglang package), or names separated by commas")
    args = ap.parse_args(argv)
    try:
        fmus = fmubuild.build_fmus(args.out, ids=args.ids or None, force=args.force, platforms=args.platforms)
    except (RuntimeError, ValueError) as exc:
        print(f"build.py: {exc}", file=sys.stderr)
        return 1
    for model_id, path in fmus.items():
        print(f"{model_id}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
