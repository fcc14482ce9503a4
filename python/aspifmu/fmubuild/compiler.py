"""Compiling an FMU binary from the core, glue and model sources."""
from __future__ import annotations

import subprocess
from pathlib import Path

from . import cflags
from .sources import fmpy_include_dir

__all__ = ["CFLAGS", "compile_fmu_binary"]

CFLAGS = cflags.C_FLAGS + cflags.PIC_FLAGS + cflags.FMU_LINK_FLAGS


def compile_fmu_binary(src: Path, model_id: str, out: Path) -> None:
    """Compiles ``fmu_src/sources/*.c`` and ``fmu_src/<model_id>/*.c`` into the shared
    library ``out``.

    Raises
    ------
    RuntimeError
        With the command line and the compiler's output when compilation fails.
    """
    c_files = [str(p) for p in (sorted((src / "sources").glob("*.c")) + sorted((src / model_id).glob("*.c")))]
    cmd = (["gcc"] + CFLAGS + ["-I", str(src / "sources"), "-I", str(src / model_id),
                               "-I", str(fmpy_include_dir())]
           + c_files + ["-o", str(out)] + cflags.FMU_LIBRARIES)
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError as exc:
        raise RuntimeError(f"building {model_id}: gcc not found ({exc}); install a C compiler") from exc
    if proc.returncode != 0:
        raise RuntimeError(f"compiling {model_id} failed (exit {proc.returncode}):\n{' '.join(cmd)}\n"
                           f"{proc.stderr}{proc.stdout}")
