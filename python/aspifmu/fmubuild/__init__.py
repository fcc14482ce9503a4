"""Build the project's FMI 2.0 (and, with ``fmi_version=3``, FMI 3.0) co-simulation FMUs
from ``fmu_src/``; the FMI 3.0 variant is described in docs/fmi3.md (`description3`).

Every folder ``fmu_src/<Id>/`` holding a ``model.c`` is one FMU. Its binaries are
compiled from the shared C core and glue (``fmu_src/sources/*.c``) plus the model's own
``*.c``: for the host with ``$CC`` (``platforms="native"``, the default), or for linux64
(glibc 2.17), win64 and darwin64 (universal x86_64 + arm64) with the Zig toolchain
(``platforms="all"``). Each binary exports the fmi2 functions only.

``modelDescription.xml`` is *generated* from the variable table, read with ctypes from a
table-reader library that the build compiles from the same sources for the host and
never ships, so value references, names, units and start values cannot drift between the
XML and the C code; ``<InitialUnknowns>`` dependencies are found by running the model's
initialisation. A copy is committed as ``fmu_src/<Id>/modelDescription.xml`` for
reviewers and tools; a build writes only into its output folder, ``python build.py
--update-sources`` refreshes that copy, and a test fails when it is stale.

Each ``<Id>.fmu`` contains ``modelDescription.xml``, ``binaries/<platform>/<Id>.<so|dll|dylib>``,
``sources/`` (flat: every core and model source, listed in ``<SourceFiles>``, so that
``fmpy compile`` rebuilds it, also on platforms FMI 2.0 names no folder for, such as
Linux on aarch64) and ``documentation/index.html`` (generated from the table plus the
model's fragment ``fmu_src/<Id>/documentation.html`` and the sections of
``docs/model.md`` the fragment names) with ``documentation/LICENSE.txt``. The XML's
``version``, ``copyright`` and ``license`` come from the package (`metadata`).

``build_fmus()`` rebuilds an FMU only when one of its inputs (sources, fragment, this
package, compilers, platforms) changed, or when ``force`` is set, and never replaces an
``<Id>.fmu`` it did not write (its stamp records the FMU's hash).

Modules: `sources` (finding the sources), `cflags` (the compiler flags, also read by
setup.py), `compiler` (``$CC`` and zig), `platforms`, `table` (the table reader),
`dependencies` (initial dependencies), `units`, `description` (the XML),
`documentation` (the HTML, with the shared text ``interface.html``), `metadata`
(version, license, model sections), `archive` (zip and stamp), `builder`, `cache` (the
commands' build folder, which never replaces an FMU it did not build).
"""
from .builder import build_fmu, build_fmus, version_folders
from .description import LOG_CATEGORIES, model_description_xml
from .platforms import PLATFORMS, native_platform, resolve_platforms
from .sources import fmi_include_dir, fmu_src_dir, model_ids
from .table import ModelInfo, Variable, build_table_reader, model_table, read_model

__all__ = [
    "LOG_CATEGORIES",
    "ModelInfo",
    "PLATFORMS",
    "Variable",
    "build_table_reader",
    "build_fmu",
    "build_fmus",
    "fmi_include_dir",
    "fmu_src_dir",
    "model_description_xml",
    "model_ids",
    "model_table",
    "native_platform",
    "read_model",
    "resolve_platforms",
    "version_folders",
]
