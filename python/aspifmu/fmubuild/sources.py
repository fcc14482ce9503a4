"""Where the FMU sources are and which files make up one FMU."""
from __future__ import annotations

import os
from pathlib import Path

__all__ = ["c_sources", "fmpy_include_dir", "fmu_src_dir", "include_dirs", "model_ids", "source_files"]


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


def fmpy_include_dir() -> Path:
    """fmpy's FMI headers (``fmi2Functions.h``), used instead of a copy in this repository."""
    import fmpy

    path = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise RuntimeError(f"fmpy's FMI 2.0 headers not found in {path}; reinstall fmpy")
    return path


def model_ids(src: Path | None = None) -> list[str]:
    """Model identifiers: every ``fmu_src/<Id>/`` that has a ``model.c``."""
    src = fmu_src_dir() if src is None else Path(src)
    return sorted(p.parent.name for p in src.glob("*/model.c"))


def source_files(src: Path, model_id: str) -> list[Path]:
    """Files that go into the FMU's flat ``sources/``: core .c/.h, then the model's .c/.h.

    Raises
    ------
    RuntimeError
        If a file name exists in both folders (``sources/`` in the FMU is flat).
    """
    core = sorted(p for p in (src / "sources").iterdir() if p.suffix in (".c", ".h") and p.is_file())
    own = sorted(p for p in (src / model_id).iterdir() if p.suffix in (".c", ".h") and p.is_file())
    names: dict[str, Path] = {}
    for p in core + own:
        if p.name in names:
            raise RuntimeError(f"{model_id}: source file name {p.name} exists in both {names[p.name].parent} "
                               f"and {p.parent}; sources/ in the FMU is flat, rename one")
        names[p.name] = p
    return core + own


def c_sources(src: Path, model_id: str) -> list[Path]:
    """The C files compiled into the model's binary: every ``.c`` of `source_files`."""
    return [p for p in source_files(src, model_id) if p.suffix == ".c"]


def include_dirs(src: Path, model_id: str) -> list[Path]:
    """Include folders of the model's compilation: core, model, fmpy's FMI headers."""
    return [src / "sources", src / model_id, fmpy_include_dir()]
