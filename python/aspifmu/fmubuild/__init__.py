"""Build the project's FMI 2.0 co-simulation FMUs from ``fmu_src/``.

Every folder ``fmu_src/<Id>/`` holding a ``model.c`` is one FMU. Its binary is compiled
from the shared C core and glue (``fmu_src/sources/*.c``) plus the model's own ``*.c``.
``modelDescription.xml`` is *generated* from the variable table compiled into that
binary (read back through ``aspifmu_model()`` with ctypes), so value references,
names, units and start values cannot drift between the XML and the C code. The
generated XML is also written to ``fmu_src/<Id>/modelDescription.xml`` (committed, so
that reviewers and tools see it; a test checks it equals what the build generates).

Each ``<Id>.fmu`` contains ``modelDescription.xml``, ``binaries/linux64/<Id>.so``,
``sources/`` (flat: every core and model source, listed in ``<SourceFiles>``, so that
``fmpy compile`` rebuilds it) and ``documentation/index.html`` (generated from the
table plus the model's fragment ``fmu_src/<Id>/documentation.html``).

``build_fmus()`` rebuilds an FMU only when one of its inputs (sources, fragment, this
package, compiler flags) changed, or when ``force`` is set.

Modules: `sources` (finding the sources), `cflags` (the compiler flags, also read by
setup.py), `compiler`, `table` (reading the compiled table), `units`, `description`
(the XML), `documentation` (the HTML, with the shared text ``interface.html``),
`archive` (zip and stamp), `builder`.
"""
from .builder import PLATFORM, build_fmu, build_fmus
from .compiler import CFLAGS
from .description import LOG_CATEGORIES, model_description_xml
from .sources import fmpy_include_dir, fmu_src_dir, model_ids
from .table import ModelInfo, Variable, read_model

__all__ = [
    "CFLAGS",
    "LOG_CATEGORIES",
    "ModelInfo",
    "PLATFORM",
    "Variable",
    "build_fmu",
    "build_fmus",
    "fmpy_include_dir",
    "fmu_src_dir",
    "model_description_xml",
    "model_ids",
    "read_model",
]
