"""Building the FMU binaries and small C hosts outside the FMU build, with extra compiler
flags (sanitizers, debug info), for tools/sanitizer_fuzz.py and tools/step_budget.py (Linux,
gcc-compatible compiler: ``$CC``, default gcc).

The sources, include folders and base flags are the FMU build's own (aspifmu.fmubuild), so
these binaries are the FMUs' code, only compiled differently; they also export
``aspifmu_model`` (no -fvisibility=hidden), so that a host can read the variable table."""
from __future__ import annotations

import os
import subprocess
from pathlib import Path

from aspifmu.fmubuild import cflags, fmi_include_dir, fmu_src_dir, model_ids
from aspifmu.fmubuild.sources import c_sources, include_dirs

__all__ = ["HERE", "SANITIZE", "build_fmu_binary", "build_host", "model_ids"]

HERE = Path(__file__).resolve().parent
# AddressSanitizer + UndefinedBehaviorSanitizer, every report fatal
SANITIZE = ["-fsanitize=address,undefined", "-fno-sanitize-recover=all", "-fno-omit-frame-pointer", "-g", "-O1"]
C_FLAGS = cflags.C_FLAGS["gnu"]
SHARED = [f for f in cflags.SHARED_FLAGS["linux"] if not f.startswith("-fvisibility")]


def _run(cmd):
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(map(str, cmd))}\n{proc.stderr}{proc.stdout}")


def build_fmu_binary(model_id: str, out: Path, extra=()) -> Path:
    """The FMU's shared library from fmu_src, with the build's flags plus ``extra``."""
    src = fmu_src_dir()
    includes = [arg for d in include_dirs(src, model_id) for arg in ("-I", d)]
    _run([os.environ.get("CC", "gcc"), *C_FLAGS, *SHARED, *extra, *includes, *c_sources(src, model_id),
          "-o", out, *cflags.FMU_LINK_FLAGS["linux"]])
    return out


def build_host(c_file: str, out: Path, extra=(), closed_loop=False) -> Path:
    """A host program of tools/ (it includes fmi2Functions.h and model.h; dlsym casts need
    POSIX, not ISO C, so no -Wpedantic). ``closed_loop``: it runs the closed loop every C
    host shares (fmi2_loop.h), compiled in from the benchmark's copy."""
    flags = [f for f in C_FLAGS if f != "-Wpedantic"]
    loop = []
    if closed_loop:
        from aspifmu.bench.cloop import LOOP_SOURCE
        loop = ["-I", LOOP_SOURCE.parent, LOOP_SOURCE]
    _run([os.environ.get("CC", "gcc"), *flags, *extra, "-I", fmu_src_dir() / "sources", "-I", fmi_include_dir(),
          HERE / c_file, *loop, "-o", out, "-ldl", "-lm"])
    return out
