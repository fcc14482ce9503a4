"""Builds every FMU of fmu_src/ into build/fmus/
(python build.py [--platforms native|all] [--force] [--out DIR] [--update-sources]
[--fmi-version 2|3|both] [IDS...]).

The logic lives in aspifmu.fmubuild; this script only makes it runnable from a checkout
without installing the package first (it needs markdown; the FMI headers are committed in
fmu_src/include/, and CMakeLists.txt builds the same binaries without Python).
--update-sources also rewrites the committed fmu_src/<Id>/modelDescription.xml and the FMI 3.0
copies in fmu_src/<Id>/fmi3/ (both, whatever --fmi-version). --fmi-version 3 builds FMI 3.0
FMUs of the same sources into --out, both FMI 2.0 into --out/fmi2/ and FMI 3.0 into
--out/fmi3/; the default is 2.
Exit status: 0 built, 1 a compile error (the compiler's output follows), 2 a missing
dependency or an output folder that cannot be written (one line)."""
import argparse
import importlib.util
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REQUIRED = ("markdown",)  # the build's imports beyond the standard library

_missing = [name for name in REQUIRED if importlib.util.find_spec(name) is None]
if _missing:
    print(f"build.py: missing Python package{'s' if len(_missing) > 1 else ''} "
          f"{', '.join(_missing)}; install with: {Path(sys.executable).name} -m pip install "
          + " ".join(_missing), file=sys.stderr)
    sys.exit(2)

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
    ap.add_argument("--update-sources", action="store_true",
                    help="also rewrite the committed fmu_src/<Id>/modelDescription.xml")
    ap.add_argument("--fmi-version", default="2", choices=("2", "3", "both"),
                    help="2 (default), 3, or both (into OUT/fmi2/ and OUT/fmi3/)")
    args = ap.parse_args(argv)
    versions = fmubuild.version_folders(args.out, args.fmi_version)
    try:
        fmus = {}
        for version, out in versions.items():
            built = fmubuild.build_fmus(out, ids=args.ids or None, force=args.force, platforms=args.platforms,
                                        update_sources=args.update_sources, fmi_version=version)
            fmus.update({f"{model_id} (FMI {version}.0)" if len(versions) > 1 else model_id: path
                         for model_id, path in built.items()})
    except (RuntimeError, ValueError) as exc:
        print(f"build.py: {exc}", file=sys.stderr)
        return 1
    except OSError as exc:
        print(f"build.py: cannot write the FMUs to {args.out}: "
              f"{exc.strerror or exc}", file=sys.stderr)
        return 2
    for model_id, path in fmus.items():
        print(f"{model_id}: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
