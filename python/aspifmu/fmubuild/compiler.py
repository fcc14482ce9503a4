"""C compilers: the native one (``$CC``) and the Zig toolchain for cross targets.

An FMU binary for the host is built with ``$CC`` (default ``cc``); every platform of
``--platforms all`` is built with ``zig cc`` from the PyPI package ``ziglang``, which
carries the C libraries of every target (glibc 2.17 for linux64, mingw-w64 for win64,
the macOS SDK stubs for darwin64). Zig keeps its compiled C libraries in its cache,
``$ASPIFMU_ZIG_CACHE`` if set, else zig's default (``~/.cache/zig``); the first build of
a target fills it (about 80 s for Windows), later builds take seconds.
"""
from __future__ import annotations

import dataclasses
import importlib.util
import os
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

from . import cflags

__all__ = ["Compiler", "host_system", "native_compiler", "zig_compiler"]


def host_system() -> str:
    """The running system as named in `cflags`: ``"linux"``, ``"macos"`` or ``"windows"``."""
    return {"darwin": "macos", "win32": "windows", "cygwin": "windows"}.get(sys.platform, "linux")


@dataclasses.dataclass(frozen=True)
class Compiler:
    """A gcc-compatible compiler driver and the system it compiles for."""

    command: tuple[str, ...]   # e.g. ("gcc",) or (python, "-m", "ziglang", "cc", "-target", ...)
    system: str                # "linux", "macos" or "windows"
    env: tuple[tuple[str, str], ...] = ()

    def shared_library(self, c_files: list[Path], include_dirs: list[Path], out: Path, what: str,
                       libraries: list[str] = (), install_name: str | None = None) -> None:
        """Compiles and links ``c_files`` into the shared library ``out``, with the
        FMU binaries' flags (only explicitly exported symbols are visible) and extra
        ``libraries`` (``["-ldl"]``...).

        On macOS the library's install name (LC_ID_DYLIB) is ``@rpath/<install_name>``
        (default: ``out``'s file name), not the path it was linked at: the linker would
        otherwise record a temporary build path that differs per build and per slice.

        Raises
        ------
        RuntimeError
            With the command line and the compiler's output when it fails.
        """
        link = cflags.FMU_LINK_FLAGS[self.system] + list(libraries)
        if self.system == "macos":
            link.append(f"-Wl,-install_name,@rpath/{install_name or Path(out).name}")
        self._run(cflags.SHARED_FLAGS[self.system], c_files, include_dirs, out, link, what)

    def executable(self, c_files: list[Path], include_dirs: list[Path], out: Path, what: str,
                   libraries: list[str] = ()) -> None:
        """Compiles and links ``c_files`` into the program ``out`` (e.g. a test host),
        linking ``libraries`` (``["-lm"]``...)."""
        self._run([], c_files, include_dirs, out, list(libraries), what)

    def _run(self, code_flags: list[str], c_files: list[Path], include_dirs: list[Path], out: Path,
             link_flags: list[str], what: str) -> None:
        cmd = (list(self.command) + cflags.C_FLAGS["gnu"] + code_flags
               + [arg for d in include_dirs for arg in ("-I", str(d))]
               + [str(p) for p in c_files] + ["-o", str(out)] + link_flags)
        try:
            proc = subprocess.run(cmd, capture_output=True, text=True, env={**os.environ, **dict(self.env)})
        except FileNotFoundError as exc:
            raise RuntimeError(f"building {what}: compiler {self.command[0]!r} not found ({exc}); "
                               "install a C compiler or set CC") from exc
        if proc.returncode != 0:
            raise RuntimeError(f"compiling {what} failed (exit {proc.returncode}):\n{shlex.join(cmd)}\n"
                               f"{proc.stderr}{proc.stdout}")

    def identity(self) -> str:
        """What the build stamp records of this compiler: its command and version."""
        try:
            proc = subprocess.run(list(self.command) + ["--version"], capture_output=True, text=True,
                                  env={**os.environ, **dict(self.env)})
            version = proc.stdout.splitlines()[0] if proc.stdout else ""
        except OSError:
            version = "<not found>"
        return f"{shlex.join(self.command)} [{self.system}] {version}"


def native_compiler() -> Compiler:
    """The host's compiler: ``$CC`` (may hold arguments, e.g. ``"clang -m64"``), else ``cc``."""
    cc = os.environ.get("CC", "").strip()
    command = tuple(shlex.split(cc)) if cc else ("cc",)
    if not cc and shutil.which("cc") is None and shutil.which("gcc") is not None:
        command = ("gcc",)
    return Compiler(command, host_system())


def zig_compiler(target: str) -> Compiler:
    """``zig cc -target <target>`` from the ``ziglang`` package of this interpreter.

    Raises
    ------
    RuntimeError
        If ``ziglang`` is not installed.
    """
    if importlib.util.find_spec("ziglang") is None:
        raise RuntimeError(f"cross-compiling for {target} needs the Zig toolchain: "
                           f"{sys.executable} -m pip install ziglang (or aspifmu[cross])")
    system = "windows" if "windows" in target else "macos" if "macos" in target else "linux"
    cache = os.environ.get("ASPIFMU_ZIG_CACHE")
    env = (("ZIG_GLOBAL_CACHE_DIR", cache), ("ZIG_LOCAL_CACHE_DIR", cache)) if cache else ()
    return Compiler((sys.executable, "-m", "ziglang", "cc", "-target", target), system, env)
