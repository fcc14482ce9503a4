"""Compiler flags of the project's C code, written once.

Read by ``aspifmu.fmubuild`` (the FMU binaries) and by ``setup.py`` (the C core of the
Python extension). setup.py loads this file by path because the package cannot be
imported before it is built, so it holds plain data only: no imports, no code.
"""

# Every C file of the project (FMU binaries and the extension's core library).
C_FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2"]

# Code that goes into a shared library (the FMU binary, the extension module).
PIC_FLAGS = ["-fPIC"]

# Linking an FMU binary.
FMU_LINK_FLAGS = ["-shared", "-Wl,-Bsymbolic"]
FMU_LIBRARIES = ["-lm"]
