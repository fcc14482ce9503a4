"""Compiler flags of the project's C code, written once.

Read by ``aspifmu.fmubuild`` (the FMU binaries) and by ``setup.py`` (the C core of the
Python extension). setup.py loads this file by path because the package cannot be
imported before it is built, so it holds plain data only: no imports, no code.

Compiler families: ``"gnu"`` is every gcc-compatible driver (gcc, clang, Apple clang,
``zig cc``); ``"msvc"`` is cl.exe, used only by setup.py when pip builds the extension
on Windows. Target systems: ``"linux"``, ``"macos"``, ``"windows"``.
"""

# Every C file of the project. Floating-point contraction is off so that every platform
# computes the same numbers: clang contracts a*b+c into one fused multiply-add by default
# wherever the target has FMA (every arm64), gcc does outside ISO C mode. MSVC's
# /fp:precise does not contract (contraction needs /fp:contract). cl has no C99 mode;
# C11 accepts the C99 the project is written in. The MSVC line is written from the
# compiler's documentation and not built by the project's CI, so it does not turn
# warnings into errors there: a warning of an untested compiler must not stop a pip
# install (gcc and clang, which CI runs, treat every warning as an error). -O3 rather
# than -O2: about 8 % fewer instructions per closed-loop step (the hysteresis loops over
# plays and shifts), the same numbers (no fast-math: no reassociation, no contraction).
C_FLAGS = {
    "gnu": ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O3", "-ffp-contract=off"],
    "msvc": ["/std:c11", "/W3", "/O2", "/fp:precise"],
}

# Code that goes into a shared library (an FMU binary, the extension module), gnu
# family. Symbols are hidden unless the code exports them (FMI2_Export in the FMI
# headers marks the fmi2 functions), so an FMU exports the fmi2 functions only. PE
# code is position independent by construction (-fPIC is rejected there).
SHARED_FLAGS = {
    "linux": ["-fPIC", "-fvisibility=hidden"],
    "macos": ["-fPIC", "-fvisibility=hidden"],
    "windows": ["-fvisibility=hidden"],
}

# Linking an FMU binary (gnu family), by target system.
FMU_LINK_FLAGS = {
    "linux": ["-shared", "-lm"],
    "macos": ["-shared"],
    "windows": ["-shared"],
}
