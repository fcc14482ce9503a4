"""Where the FMU sources are and which files make up one FMU."""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["FMI_VERSIONS", "c_sources", "fmi_include_dir", "fmu_src_dir", "include_dirs", "model_ids",
           "source_files"]

FMI_VERSIONS = (2, 3)  # the FMI versions the FMUs are built for


def fmu_src_dir() -> Path:
    """The ``fmu_src`` tree.

    Returns
    -------
    Path
        ``$ASPIFMU_FMU_SRC``, else ``<repo>/fmu_src`` next to the package (editable
        install or checkout), else the copy shipped as package data ``aspifmu/_fmu_src``.
    """
    env = os.environ.get("ASPIFMU_FMU_SRC")
    candidates = [Path(env)] if env else []
    package = Path(__file__).resolve().parent.parent
    candidates += [package.parent.parent / "fmu_src", package / "_fmu_src"]
    for cand in candidates:
        if (cand / "sources" / "model.h").is_file():
            return cand
    tried = ", ".join(str(c) for c in candidates)
    raise RuntimeError(f"cannot find the FMU sources (fmu_src/sources/model.h); tried {tried}. "
                       "Set ASPIFMU_FMU_SRC to the fmu_src folder of a checkout.")


def fmi_include_dir(version: int = 2, src: Path | None = None) -> Path:
    """The FMI headers of ``version`` (2 or 3) committed in ``fmu_src/include/fmi<version>``
    (the Modelica Association's, BSD-2-Clause; the CMake build uses the same copies)."""
    src = fmu_src_dir() if src is None else Path(src)
    path = src / "include" / f"fmi{version}"
    if not (path / f"fmi{version}Functions.h").is_file():
        raise RuntimeError(f"the FMI {version}.0 headers are missing: {path}/fmi{version}Functions.h "
                           "(restore fmu_src/include/ from the repository)")
    return path


def model_ids(src: Path | None = None) -> list[str]:
    """Model identifiers: every ``fmu_src/<Id>/`` that has a ``model.c``."""
    src = fmu_src_dir() if src is None else Path(src)
    return sorted(p.parent.name for p in src.glob("*/model.c"))


def source_files(src: Path, model_id: str, fmi_version: int = 2) -> list[Path]:
    """Files that go into the FMU's flat ``sources/``: core .c/.h, then the model's .c/.h.

    FMI 2.0 leaves out the FMI 3.0 glue (``fmi3_*``); FMI 3.0 takes every core file (its
    glue is built on the FMI 2.0 one) and the FMI headers, which a toolchain compiling
    ``sources/`` then finds next to the code.

    Raises
    ------
    RuntimeError
        If a file name exists in two folders (``sources/`` in the FMU is flat).
    """
    core = sorted(p for p in (src / "sources").iterdir() if p.suffix in (".c", ".h") and p.is_file()
                  and (fmi_version == 3 or not p.name.startswith("fmi3_")))
    if fmi_version == 3:
        core += sorted(p for v in FMI_VERSIONS for p in fmi_include_dir(v, src).glob("*.h"))
    own = sorted(p for p in (src / model_id).iterdir() if p.suffix in (".c", ".h") and p.is_file())
    names: dict[str, Path] = {}
    for p in core + own:
        if p.name in names:
            raise RuntimeError(f"{model_id}: source file name {p.name} exists in both {names[p.name].parent} "
                               f"and {p.parent}; sources/ in the FMU is flat, rename one")
        names[p.name] = p
    return core + own


def c_sources(src: Path, model_id: str, fmi_version: int = 2) -> list[Path]:
    """The C files compiled into the model's binary: every ``.c`` of `source_files`, but
    for FMI 3.0 the FMI 2.0 glue, which its ``fmi3_glue_layer_*.c`` include (so that its
    fmi2 functions stay internal)."""
    return [p for p in source_files(src, model_id, fmi_version) if p.suffix == ".c"
            and not (fmi_version == 3 and p.name.startswith("fmi2_glue_"))]


def include_dirs(src: Path, model_id: str, fmi_version: int = 2) -> list[Path]:
    """Include folders of the model's compilation: core, model, the FMI headers."""
    return [src / "sources", src / model_id] + [fmi_include_dir(v, src) for v in FMI_VERSIONS
                                                 if v <= fmi_version]
