"""Build of the aspifmu package (metadata lives in pyproject.toml).

Two things need code here:

* The C core of fmu_src/sources/ is compiled as a static library (build_clib) with the
  project's strict flags, so that -Werror applies to our C files only and not to the
  code Cython generates for aspifmu._core, which links that library.
* The whole fmu_src/ tree is copied into the package as aspifmu/_fmu_src/, and LICENSE and
  docs/model.md (which the FMUs carry) and the non-twin data set (examples/data/, which
  `aspifmu reproduce` fits) as aspifmu/_data/, so that an installed (non-editable)
  package can still build the FMUs and run the main job. Editable installs skip the
  copies: the package finds them in the checkout (aspifmu.fmubuild.metadata.repo_file).
"""
import os
import runpy
import shutil
import sys

import numpy
from Cython.Build import cythonize
from setuptools import Extension, setup
from setuptools.command.build_clib import build_clib as _build_clib
from setuptools.command.build_ext import build_ext as _build_ext
from setuptools.command.build_py import build_py as _build_py

HERE = os.path.dirname(os.path.abspath(__file__))
FMU_SRC = "fmu_src"
# repository files the installed package needs, shipped as aspifmu/_data/<name>: LICENSE and
# docs/model.md (every FMU carries them), the non-twin data set (the main job fits it)
FMU_DATA = ["LICENSE", os.path.join("docs", "model.md"),
            os.path.join("examples", "data", "nontwin.csv"),
            os.path.join("examples", "data", "nontwin_truth.json")]
CORE_DIR = os.path.join(FMU_SRC, "sources")
CORE_SOURCES = [os.path.join(CORE_DIR, name + ".c")
                for name in ("aspi_params", "hysteresis", "inverse", "dynamics", "chatter")]

# The flags are written once, in aspifmu/fmubuild/cflags.py (plain data), for the FMUs and
# this core alike, per compiler family; it is loaded by path because the package is not
# importable yet.
CFLAGS = runpy.run_path(os.path.join(HERE, "python", "aspifmu", "fmubuild", "cflags.py"))
SYSTEM = {"darwin": "macos", "win32": "windows", "cygwin": "windows"}.get(sys.platform, "linux")


def core_cflags(compiler_type):
    """The C core's flags for a distutils compiler type ("unix", "msvc", "mingw32"...)."""
    if compiler_type == "msvc":
        return CFLAGS["C_FLAGS"]["msvc"]
    return CFLAGS["C_FLAGS"]["gnu"] + CFLAGS["SHARED_FLAGS"][SYSTEM]

# Keep relative paths: setuptools rejects absolute source paths in a build from a
# checkout, and pip runs setup.py with the project folder as working directory.
os.chdir(HERE)
missing = [src for src in CORE_SOURCES if not os.path.exists(src)]
if missing:
    sys.exit("aspifmu: C core sources missing: " + ", ".join(missing)
             + " (run the build from a complete checkout of the repository)")


class build_py(_build_py):
    """build_py that also ships fmu_src/ as package data aspifmu/_fmu_src/ and FMU_DATA as
    aspifmu/_data/."""

    def run(self):
        super().run()
        if getattr(self, "editable_mode", False):
            return  # editable: the package finds <repo>/fmu_src itself
        target = os.path.join(self.build_lib, "aspifmu", "_fmu_src")
        if os.path.exists(target):
            shutil.rmtree(target)
        shutil.copytree(FMU_SRC, target,
                        ignore=shutil.ignore_patterns("__pycache__", "*.o", "*.so", "*.fmu"))
        for name in FMU_DATA:
            dest = os.path.join(self.build_lib, "aspifmu", "_data", name)
            os.makedirs(os.path.dirname(dest), exist_ok=True)
            shutil.copyfile(name, dest)

    def get_outputs(self, include_bytecode=1):
        outputs = list(super().get_outputs(include_bytecode))
        if not getattr(self, "editable_mode", False):
            target = os.path.join(self.build_lib, "aspifmu", "_fmu_src")
            for root, _dirs, files in os.walk(FMU_SRC):
                rel = os.path.relpath(root, FMU_SRC)
                outputs.extend(os.path.normpath(os.path.join(target, rel, f)) for f in files)
            outputs += [os.path.join(self.build_lib, "aspifmu", "_data", n) for n in FMU_DATA]
        return outputs


class build_clib(_build_clib):
    """build_clib that gives the core the flags of the compiler actually in use
    (gcc and clang take the gnu flags, MSVC its own)."""

    def build_libraries(self, libraries):
        flags = core_cflags(self.compiler.compiler_type)
        super().build_libraries([(name, {**info, "cflags": flags}) for name, info in libraries])


class build_ext(_build_ext):
    """build_ext that always builds the C core library first (also for a bare
    `setup.py build_ext --inplace`, which would otherwise skip build_clib)."""

    def run(self):
        self.run_command("build_clib")
        super().run()


def readme():
    path = os.path.join(HERE, "README.md")
    if not os.path.exists(path):
        return ""
    with open(path, encoding="utf-8") as fh:
        return fh.read()


core_lib = ("aspicore", {
    "sources": CORE_SOURCES,
    "include_dirs": [CORE_DIR],
})

extensions = [
    Extension(
        "aspifmu._core",
        sources=["python/aspifmu/_core.pyx"],
        include_dirs=[CORE_DIR, numpy.get_include()],
        # static core first, then libm it needs (part of the C runtime on Windows)
        libraries=["aspicore"] + ([] if SYSTEM == "windows" else ["m"]),
        define_macros=[("NPY_NO_DEPRECATED_API", "NPY_1_7_API_VERSION")],
        depends=CORE_SOURCES + ["python/aspifmu/_filters.pxi"]
        + [os.path.join(CORE_DIR, h + ".h")
           for h in ("aspi_params", "hysteresis", "inverse", "dynamics", "chatter")],
    ),
    # the co-simulation master's compiled stepping loop (calls FMU binaries by address)
    Extension(
        "aspifmu.cosim._loop",
        sources=["python/aspifmu/cosim/_loop.pyx"],
        include_dirs=["python/aspifmu/cosim"],
        depends=["python/aspifmu/cosim/_clock.h", "python/aspifmu/cosim/_fmi3_shim.h"],
    ),
]

setup(
    long_description=readme(),
    long_description_content_type="text/markdown",
    libraries=[core_lib],
    ext_modules=cythonize(extensions, language_level=3,
                          compiler_directives={"boundscheck": False, "wraparound": False,
                                               "cdivision": True, "initializedcheck": False}),
    cmdclass={"build_py": build_py, "build_clib": build_clib, "build_ext": build_ext},
)
