"""Target platforms: the FMI 2.0 ``binaries/`` folders and how each one's binary is built.

``native`` is the host's platform built with the host's compiler (`native_compiler`);
``all`` is linux64, win64 and darwin64, each built with the Zig toolchain: linux64
against glibc 2.17 (it loads on distributions from 2014 on), win64 with mingw-w64
(imports KERNEL32 and the Universal C Runtime of Windows 10 and later only), darwin64 as a
universal binary of an x86_64 and an arm64
slice (macOS 11 or later), joined with ``llvm-lipo``. Zig signs the arm64 slice ad
hoc, which Apple Silicon requires before it loads any code.

FMI 2.0 names no folder for Linux on aarch64 (or any other system): there the native
build ships no binary, and importers compile the FMU's ``sources/`` (``fmpy compile``).
"""
from __future__ import annotations

import dataclasses
import glob
import platform as _platform
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from .compiler import Compiler, native_compiler, zig_compiler

__all__ = ["PLATFORMS", "PLATFORMS3", "Platform", "native_platform", "resolve_platforms"]


@dataclasses.dataclass(frozen=True)
class Platform:
    """One FMI 2.0 ``binaries/<name>/`` folder."""

    name: str                    # "linux64", "win64", "darwin64"
    suffix: str                  # ".so", ".dll", ".dylib"
    zig_targets: tuple[str, ...]  # one per slice of the binary
    native: bool = False         # built with the host's compiler instead of zig

    def compilers(self) -> list[Compiler]:
        """The compilers of the slices of this platform's binary."""
        if self.native:
            return [native_compiler()]
        return [zig_compiler(t) for t in self.zig_targets]

    def build(self, c_files: list[Path], include_dirs: list[Path], out: Path, what: str) -> None:
        """Builds the binary ``out``: one slice per compiler, joined by lipo when several."""
        compilers = self.compilers()
        if len(compilers) == 1:
            compilers[0].shared_library(c_files, include_dirs, out, what)
            return
        with tempfile.TemporaryDirectory(prefix="aspifmu-slices-") as tmp:
            slices = []
            for i, cc in enumerate(compilers):
                part = Path(tmp) / f"slice{i}{self.suffix}"
                cc.shared_library(c_files, include_dirs, part, f"{what} ({self.zig_targets[i]})",
                                  install_name=out.name)  # every slice named as the binary
                slices.append(part)
            _lipo_create(slices, out, what)


PLATFORMS = {
    "linux64": Platform("linux64", ".so", ("x86_64-linux-gnu.2.17",)),
    "win64": Platform("win64", ".dll", ("x86_64-windows-gnu",)),
    "darwin64": Platform("darwin64", ".dylib", ("x86_64-macos.11.0", "aarch64-macos.11.0")),
}


# FMI 3.0's binaries/ folders, <architecture>-<system>: darwin has one folder (and one
# slice) per architecture. An FMI 2.0 name stands for its FMI 3.0 counterparts.
PLATFORMS3 = {
    "x86_64-linux": Platform("x86_64-linux", ".so", ("x86_64-linux-gnu.2.17",)),
    "x86_64-windows": Platform("x86_64-windows", ".dll", ("x86_64-windows-gnu",)),
    "x86_64-darwin": Platform("x86_64-darwin", ".dylib", ("x86_64-macos.11.0",)),
    "aarch64-darwin": Platform("aarch64-darwin", ".dylib", ("aarch64-macos.11.0",)),
}
_FMI3_NAMES = {"linux64": ["x86_64-linux"], "win64": ["x86_64-windows"],
               "darwin64": ["x86_64-darwin", "aarch64-darwin"]}


def native_platform(fmi_version: int = 2) -> Platform | None:
    """The host's platform built with its own compiler, or None where FMI 2.0 names no
    ``binaries/`` folder (e.g. Linux on aarch64; FMI 3.0 names one for every machine)."""
    machine = _platform.machine().lower()
    if fmi_version == 3:
        arch = {"amd64": "x86_64", "x64": "x86_64", "arm64": "aarch64"}.get(machine, machine)
        system = {"darwin": "darwin", "win32": "windows"}.get(sys.platform, "linux")
        suffix = {"darwin": ".dylib", "windows": ".dll"}.get(system, ".so")
        return Platform(f"{arch}-{system}", suffix, (), native=True)
    if sys.platform.startswith("linux") and machine in ("x86_64", "amd64"):
        name = "linux64"
    elif sys.platform == "win32" and machine in ("amd64", "x86_64"):
        name = "win64"
    elif sys.platform == "darwin":
        name = "darwin64"
    else:
        return None
    return dataclasses.replace(PLATFORMS[name], native=True)


def resolve_platforms(spec: str | list[str] | tuple[str, ...] = "native", fmi_version: int = 2) -> list[Platform]:
    """The platforms named by ``spec``: ``"native"``, ``"all"``, or platform names
    (a list, or one string separated by commas), as FMI ``fmi_version`` names their
    folders (for FMI 3.0 an FMI 2.0 name stands for its counterparts: darwin64 is
    x86_64-darwin and aarch64-darwin).

    Raises
    ------
    ValueError
        For an unknown name.
    """
    names = [s.strip() for s in spec.split(",")] if isinstance(spec, str) else list(spec)
    table = PLATFORMS3 if fmi_version == 3 else PLATFORMS
    result: list[Platform] = []
    for name in names:
        if name == "native":
            nat = native_platform(fmi_version)
            chosen = [nat] if nat is not None else []
        elif name == "all":
            chosen = list(table.values())
        elif name in table:
            chosen = [table[name]]
        elif fmi_version == 3 and name in _FMI3_NAMES:
            chosen = [PLATFORMS3[n] for n in _FMI3_NAMES[name]]
        else:
            raise ValueError(f"unknown platform {name!r}: use native, all or one of {', '.join(table)}")
        result += [p for p in chosen if p.name not in {q.name for q in result}]
    return result


def _lipo() -> str | None:
    for name in ("llvm-lipo", "lipo"):
        if shutil.which(name):
            return shutil.which(name)
    versioned = sorted(glob.glob("/usr/bin/llvm-lipo-*") + glob.glob("/usr/lib/llvm-*/bin/llvm-lipo"))
    return versioned[-1] if versioned else None


def _lipo_create(slices: list[Path], out: Path, what: str) -> None:
    tool = _lipo()
    if tool is None:
        raise RuntimeError(f"building {what}: joining the darwin64 slices needs llvm-lipo "
                           "(Debian/Ubuntu: apt-get install llvm; macOS: lipo from the Xcode tools)")
    cmd = [tool, "-create", *map(str, slices), "-output", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise RuntimeError(f"building {what}: {' '.join(cmd)} failed:\n{proc.stderr}{proc.stdout}")
