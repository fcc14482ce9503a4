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
module, compiler flags) changed, or when ``force`` is set.
"""
from __future__ import annotations

import ctypes
import dataclasses
import hashlib
import html
import os
import re
import shutil
import subprocess
import tempfile
import zipfile
from pathlib import Path
from xml.sax.saxutils import quoteattr

__all__ = [
    "ModelInfo",
    "Variable",
    "build_fmus",
    "fmpy_include_dir",
    "fmu_src_dir",
    "model_ids",
    "read_model",
    "model_description_xml",
]

CFLAGS = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Werror", "-O2", "-fPIC", "-shared",
          "-Wl,-Bsymbolic"]
PLATFORM = "linux64"
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # fixed timestamps: identical inputs give identical FMUs

_TYPES = {0: "Real", 1: "Integer", 2: "Boolean"}
_CAUSALITIES = {0: "parameter", 1: "input", 2: "output", 3: "local"}
_VARIABILITIES = {0: "fixed", 1: "tunable", 2: "discrete", 3: "continuous"}

LOG_CATEGORIES = [
    ("logEvents", "informational messages (instantiation, initialization)"),
    ("logStatusWarning", "warnings, e.g. a model reporting a recoverable condition"),
    ("logStatusError", "errors; always reported, whatever fmi2SetDebugLogging says"),
    ("logAll", "all of the above"),
]


# ------------------------------------------------------------------ locations ---

def fmu_src_dir() -> Path:
    """The ``fmu_src`` tree: ``$ASPIFMU_FMU_SRC``, else ``<repo>/fmu_src`` next to this
    package (editable install / checkout), else the copy shipped as package data."""
    env = os.environ.get("ASPIFMU_FMU_SRC")
    candidates = [Path(env)] if env else []
    here = Path(__file__).resolve().parent
    candidates += [here.parent.parent / "fmu_src", here / "_fmu_src"]
    for cand in candidates:
        if (cand / "sources" / "model.h").is_file():
            return cand
    tried = ", ".join(str(c) for c in candidates)
    raise RuntimeError(f"cannot find the FMU sources (fmu_src/sources/model.h); tried {tried}. "
                       "Set ASPIFMU_FMU_SRC to the fmu_src folder of a checkout.")


def fmpy_include_dir() -> Path:
    """fmpy's FMI headers (fmi2Functions.h), used instead of a copy in this repository."""
    import fmpy

    path = Path(fmpy.__file__).resolve().parent / "c-code"
    if not (path / "fmi2Functions.h").is_file():
        raise RuntimeError(f"fmpy's FMI 2.0 headers not found in {path}; reinstall fmpy")
    return path


def model_ids(src: Path | None = None) -> list[str]:
    """Model identifiers: every ``fmu_src/<Id>/`` that has a ``model.c``."""
    src = fmu_src_dir() if src is None else Path(src)
    return sorted(p.parent.name for p in src.glob("*/model.c"))


def _source_files(src: Path, model_id: str) -> list[Path]:
    """Files that go into sources/ (flat): core .c/.h, then the model's .c/.h."""
    core = sorted(p for p in (src / "sources").iterdir() if p.suffix in (".c", ".h") and p.is_file())
    own = sorted(p for p in (src / model_id).iterdir() if p.suffix in (".c", ".h") and p.is_file())
    names: dict[str, Path] = {}
    for p in core + own:
        if p.name in names:
            raise RuntimeError(f"{model_id}: source file name {p.name} exists in both {names[p.name].parent} "
                               f"and {p.parent}; sources/ in the FMU is flat, rename one")
        names[p.name] = p
    return core + own


# --------------------------------------------------------- the compiled table ---

@dataclasses.dataclass(frozen=True)
class Variable:
    name: str
    type: str          # "Real", "Integer", "Boolean"
    vr: int
    causality: str     # "parameter", "input", "output", "local"
    variability: str   # "fixed", "tunable", "discrete", "continuous"
    start: float | int | bool
    unit: str
    description: str
    offset: int


@dataclasses.dataclass(frozen=True)
class ModelInfo:
    identifier: str
    guid: str
    description: str
    data_size: int
    state_version: int
    variables: tuple[Variable, ...]
    default_step: float
    default_stop: float

    def variable(self, name: str) -> Variable:
        for v in self.variables:
            if v.name == name:
                return v
        raise KeyError(f"{self.identifier} has no variable {name!r}")


class _CModelVariable(ctypes.Structure):
    _fields_ = [("name", ctypes.c_char_p), ("type", ctypes.c_int), ("vr", ctypes.c_uint),
                ("causality", ctypes.c_int), ("variability", ctypes.c_int), ("start", ctypes.c_double),
                ("unit", ctypes.c_char_p), ("description", ctypes.c_char_p), ("offset", ctypes.c_size_t)]


class _CModelInterface(ctypes.Structure):
    _fields_ = [("identifier", ctypes.c_char_p), ("guid", ctypes.c_char_p), ("description", ctypes.c_char_p),
                ("data_size", ctypes.c_size_t), ("state_version", ctypes.c_uint),
                ("variables", ctypes.POINTER(_CModelVariable)), ("n_variables", ctypes.c_size_t),
                ("default_step", ctypes.c_double), ("default_stop", ctypes.c_double),
                ("reset", ctypes.c_void_p), ("initialize", ctypes.c_void_p), ("do_step", ctypes.c_void_p)]


def _text(b: bytes | None) -> str:
    return "" if b is None else b.decode("utf-8")


def read_model(library: str | os.PathLike) -> ModelInfo:
    """Reads the model interface (identifier, GUID, variable table) of a compiled FMU
    binary through its ``aspifmu_model()``."""
    library = str(library)
    lib = ctypes.CDLL(library)
    try:
        fn = lib.aspifmu_model
        fn.restype = ctypes.POINTER(_CModelInterface)
        ptr = fn()
        if not ptr:
            raise RuntimeError(f"{library}: aspifmu_model() returned NULL")
        m = ptr.contents
        variables = []
        for i in range(m.n_variables):
            cv = m.variables[i]
            if cv.type not in _TYPES or cv.causality not in _CAUSALITIES or cv.variability not in _VARIABILITIES:
                raise RuntimeError(f"{library}: variable {i} has an invalid type/causality/variability")
            typ = _TYPES[cv.type]
            start: float | int | bool = cv.start
            if typ == "Integer":
                start = int(cv.start)
            elif typ == "Boolean":
                start = cv.start != 0.0
            variables.append(Variable(_text(cv.name), typ, int(cv.vr), _CAUSALITIES[cv.causality],
                                      _VARIABILITIES[cv.variability], start, _text(cv.unit),
                                      _text(cv.description), int(cv.offset)))
        info = ModelInfo(_text(m.identifier), _text(m.guid), _text(m.description), int(m.data_size),
                         int(m.state_version), tuple(variables), float(m.default_step), float(m.default_stop))
    finally:
        handle = lib._handle
        del lib
        try:
            import _ctypes

            _ctypes.dlclose(handle)
        except Exception:  # pragma: no cover - unloading is only a courtesy
            pass
    _check_model(info)
    return info


def _check_model(info: ModelInfo) -> None:
    """Consistency of the table (the glue checks the same at fmi2Instantiate)."""
    where = info.identifier or "model"
    if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", info.identifier):
        raise RuntimeError(f"{where}: modelIdentifier {info.identifier!r} is not a C identifier")
    if not re.fullmatch(r"\{[0-9a-fA-F-]{36}\}", info.guid):
        raise RuntimeError(f"{where}: GUID {info.guid!r} is not of the form {{8-4-4-4-12 hex digits}}")
    names: set[str] = set()
    refs: set[tuple[str, int]] = set()
    for v in info.variables:
        if v.name in names:
            raise RuntimeError(f"{where}: variable name {v.name} appears twice")
        if (v.type, v.vr) in refs:
            raise RuntimeError(f"{where}: {v.type} value reference {v.vr} of {v.name} is used twice")
        names.add(v.name)
        refs.add((v.type, v.vr))
        size = 8 if v.type == "Real" else 4
        if v.offset + size > info.data_size:
            raise RuntimeError(f"{where}: variable {v.name} lies outside the model data")
        if v.type != "Real" and v.variability == "continuous":
            raise RuntimeError(f"{where}: {v.type} variable {v.name} cannot be continuous")
        if v.causality == "parameter" and v.variability not in ("fixed", "tunable"):
            raise RuntimeError(f"{where}: parameter {v.name} must be fixed or tunable")
        if v.causality in ("input", "output", "local") and v.variability in ("fixed", "tunable"):
            raise RuntimeError(f"{where}: {v.causality} {v.name} must be discrete or continuous")
        _unit_definition(v.unit)  # raises for units it cannot express


# ---------------------------------------------------------- modelDescription ---

_UNIT_TOKENS = {  # token -> (SI base exponents, factor)
    "m": ({"m": 1}, 1.0), "mm": ({"m": 1}, 1e-3), "um": ({"m": 1}, 1e-6), "nm": ({"m": 1}, 1e-9),
    "A": ({"A": 1}, 1.0), "mA": ({"A": 1}, 1e-3),
    "s": ({"s": 1}, 1.0), "ms": ({"s": 1}, 1e-3),
    "V": ({"kg": 1, "m": 2, "s": -3, "A": -1}, 1.0),
    "rad": ({"rad": 1}, 1.0), "1": ({}, 1.0),
}
_BASE_ORDER = ["kg", "m", "s", "A", "K", "mol", "cd", "rad"]


def _unit_definition(unit: str) -> tuple[dict[str, int], float] | None:
    """SI base exponents and factor of a unit like "um/A2", "um2/s2", "1/s"."""
    if not unit:
        return None
    num, _, den = unit.partition("/")
    exps: dict[str, int] = {}
    factor = 1.0
    for part, sign in ((num, 1), (den, -1)):
        if not part and sign == -1:
            continue
        for tok in part.split("."):
            m = re.fullmatch(r"([A-Za-z]+|1)(\d*)", tok)
            if not m or m.group(1) not in _UNIT_TOKENS:
                raise RuntimeError(f"unit {unit!r}: cannot express {tok!r} in SI base units; "
                                   f"known: {', '.join(sorted(_UNIT_TOKENS))} with integer powers")
            base, f = _UNIT_TOKENS[m.group(1)]
            power = int(m.group(2) or 1) * sign
            for k, e in base.items():
                exps[k] = exps.get(k, 0) + e * power
            factor *= f ** power
    return {k: v for k, v in exps.items() if v}, factor


def _fmt_real(x: float) -> str:
    return repr(float(x))


def model_description_xml(info: ModelInfo, source_files: list[str]) -> str:
    """modelDescription.xml (FMI 2.0 co-simulation) generated from the compiled table."""
    q = quoteattr
    lines = [
        '<?xml version="1.0" encoding="UTF-8"?>',
        f"<!-- Generated by aspifmu.fmubuild (python build.py) from the variable table compiled from "
        f"fmu_src/{info.identifier}/model.c. Do not edit: change the table and rebuild. -->",
        f'<fmiModelDescription fmiVersion="2.0" modelName={q(info.identifier)} guid={q(info.guid)}',
        f"  description={q(info.description)}",
        '  generationTool="aspifmu build.py" variableNamingConvention="structured" numberOfEventIndicators="0">',
        f'  <CoSimulation modelIdentifier={q(info.identifier)} needsExecutionTool="false"',
        '    canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false"',
        '    maxOutputDerivativeOrder="0" canRunAsynchronuously="false"',
        '    canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="false"',
        '    canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false">',
        "    <SourceFiles>",
    ]
    lines += [f"      <File name={q(name)}/>" for name in source_files if name.endswith(".c")]
    lines += ["    </SourceFiles>", "  </CoSimulation>"]
    units = sorted({v.unit for v in info.variables if v.unit})
    if units:
        lines.append("  <UnitDefinitions>")
        for unit in units:
            exps, factor = _unit_definition(unit)  # type: ignore[misc]
            attrs = " ".join(f'{k}="{exps[k]}"' for k in _BASE_ORDER if k in exps)
            if factor != 1.0:
                attrs += f' factor="{_fmt_real(factor)}"'
            lines.append(f"    <Unit name={q(unit)}><BaseUnit {attrs.strip()}/></Unit>")
        lines.append("  </UnitDefinitions>")
    lines.append("  <LogCategories>")
    lines += [f"    <Category name={q(n)} description={q(d)}/>" for n, d in LOG_CATEGORIES]
    lines.append("  </LogCategories>")
    lines.append(f'  <DefaultExperiment startTime="0.0" stopTime="{_fmt_real(info.default_stop)}" '
                 f'stepSize="{_fmt_real(info.default_step)}"/>')
    lines.append("  <ModelVariables>")
    for i, v in enumerate(info.variables, start=1):
        attrs = f"name={q(v.name)} valueReference=\"{v.vr}\" description={q(v.description)} " \
                f"causality=\"{v.causality}\" variability=\"{v.variability}\""
        if v.causality == "parameter":
            attrs += ' initial="exact"'
        elif v.causality in ("output", "local"):
            attrs += ' initial="calculated"'
        elem = f"<{v.type}"
        if v.type == "Real" and v.unit:
            elem += f" unit={q(v.unit)}"
        if v.causality in ("parameter", "input"):
            if v.type == "Real":
                elem += f' start="{_fmt_real(v.start)}"'
            elif v.type == "Integer":
                elem += f' start="{int(v.start)}"'
            else:
                elem += f' start="{"true" if v.start else "false"}"'
        elem += "/>"
        lines.append(f"    <!-- {i} --><ScalarVariable {attrs}>{elem}</ScalarVariable>")
    lines.append("  </ModelVariables>")
    lines.append("  <ModelStructure>")
    outputs = [i for i, v in enumerate(info.variables, start=1) if v.causality == "output"]
    if outputs:
        # outputs are computed by doStep only: no direct feedthrough from any input
        lines.append("    <Outputs>")
        lines += [f'      <Unknown index="{i}" dependencies=""/>' for i in outputs]
        lines.append("    </Outputs>")
        lines.append("    <InitialUnknowns>")
        lines += [f'      <Unknown index="{i}"/>' for i in outputs]
        lines.append("    </InitialUnknowns>")
    lines.append("  </ModelStructure>")
    lines.append("</fmiModelDescription>")
    return "\n".join(lines) + "\n"


# -------------------------------------------------------------- documentation ---

_GLUE_DOC = """
<h2>FMI 2.0 co-simulation interface</h2>
<ul>
<li>State machine: Instantiated &rarr; InitializationMode &rarr; StepComplete &rarr; Terminated, and Error.
Every function checks the states it may be called in; any other call logs
&ldquo;&lt;function&gt;: illegal call sequence&rdquo; and returns fmi2Error.</li>
<li>Every fmi2Error moves the instance to the Error state (FMI 2.0: the simulation cannot be continued
with this instance). The variables are never left half-changed: a refused fmi2Set changes nothing, a
refused fmi2DoStep or fmi2ExitInitializationMode leaves the state as it was before the call.
From Error, fmi2SetFMUstate (with a state saved earlier) or fmi2Reset recover; fmi2Get* still work.</li>
<li>Fixed parameters can be set only before fmi2ExitInitializationMode; inputs at any time before a step;
outputs never. Parameters are checked at fmi2ExitInitializationMode; the error message names the
variable. A non-finite input at fmi2DoStep is refused, naming the input.</li>
<li>fmi2DoStep: <code>currentCommunicationPoint</code> must equal the FMU's time (relative tolerance
1e-9); the step size must be finite and &gt; 0 and may change from step to step
(canHandleVariableCommunicationStepSize). Steps are synchronous: fmi2CancelStep is an illegal call,
fmi2GetStatus(fmi2DoStepStatus) returns the status of the last step,
fmi2GetRealStatus(fmi2LastSuccessfulTime) the end of the last successful step,
fmi2GetBooleanStatus(fmi2Terminated) false.</li>
<li>Outputs are computed at fmi2ExitInitializationMode and by fmi2DoStep only (no direct feedthrough;
ModelStructure/Outputs have empty dependencies). In InitializationMode fmi2Get* evaluates the initial
outputs from the current inputs and parameters.</li>
<li>Logging categories: logEvents, logStatusWarning, logStatusError, logAll. Errors are always logged.
With loggingOn true and no categories given, all categories are on.</li>
<li>FMU state: fmi2GetFMUstate/SetFMUstate/FreeFMUstate save everything (variables, internal state, noise
generator, time, state machine). Freeing a NULL state is a no-op; a freed or foreign state is refused.
The serialized form is a self-checking blob: magic <code>ASPIFMUS</code>, format version, the model's
state version, a hash of modelIdentifier and GUID, payload size, payload and an FNV-1a 64 checksum over
all of it. Truncated, oversized, corrupted or other-model blobs are refused with fmi2Error.
The payload holds the model data in native layout: a blob moves between instances of the same binary
build on the same platform.</li>
<li>No global state: instances are independent, also in parallel threads. All memory comes from the
environment's allocateMemory/freeMemory; nothing is allocated after fmi2Instantiate except FMU states.</li>
<li>Rebuilding: <code>fmpy compile &lt;fmu&gt;</code> compiles sources/ (listed in SourceFiles) with
fmpy's FMI headers. The sources use libm (exp, expm1, log, sqrt, cos, round); fmpy's CMake project does
not link it explicitly, which works in every host that has libm loaded (any Python process, most C
programs); otherwise add <code>-lm</code> to the link.</li>
</ul>
"""


def _doc_html(info: ModelInfo, fragment: str) -> str:
    e = html.escape
    rows = []
    for v in info.variables:
        start = "" if v.causality in ("output", "local") else (
            _fmt_real(v.start) if v.type == "Real" else str(v.start).lower() if v.type == "Boolean" else str(v.start))
        rows.append(f"<tr><td><code>{e(v.name)}</code></td><td>{v.vr}</td><td>{v.type}</td>"
                    f"<td>{v.causality}</td><td>{v.variability}</td><td>{e(v.unit)}</td>"
                    f"<td>{e(start)}</td><td>{e(v.description)}</td></tr>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(info.identifier)}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:auto}} table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:2px 6px;font-size:90%}}</style></head><body>
<h1>{e(info.identifier)}</h1>
<p>{e(info.description)}</p>
<p>FMI 2.0 co-simulation, GUID <code>{e(info.guid)}</code>. Default experiment: 0 to
{_fmt_real(info.default_stop)} s, step {_fmt_real(info.default_step)} s.</p>
{fragment}
<h2>Variables</h2>
<p>Generated from the variable table compiled into the binary (the same table the FMU uses for
fmi2Get/fmi2Set and start values).</p>
<table><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th>
<th>start</th><th>description</th></tr>
{chr(10).join(rows)}
</table>
{_GLUE_DOC}
</body></html>
"""


# ---------------------------------------------------------------------- build ---

def _digest(model_id: str, files: list[Path], extra: list[Path]) -> str:
    h = hashlib.sha256()
    h.update(" ".join(CFLAGS).encode())
    h.update(model_id.encode())
    for p in [Path(__file__).resolve(), fmpy_include_dir() / "fmi2Functions.h"] + files + extra:
        h.update(p.name.encode() + b"\0")
        h.update(p.read_bytes() if p.is_file() else b"<missing>")
        h.update(b"\0")
    return h.hexdigest()


def _compile(src: Path, model_id: str, out: Path) -> None:
    c_files = [str(p) for p in (sorted((src / "sources").glob("*.c")) + sorted((src / model_id).glob("*.c")))]
    cmd = (["gcc"] + CFLAGS + ["-I", str(src / "sources"), "-I", str(src / model_id),
                               "-I", str(fmpy_include_dir())]
           + c_files + ["-o", str(out), "-lm"])
    try:
        proc = subprocess.run(cmd, capture_output=True, text=True)
    except FileNotFoundError as exc:
        raise RuntimeError(f"building {model_id}: gcc not found ({exc}); install a C compiler") from exc
    if proc.returncode != 0:
        raise RuntimeError(f"compiling {model_id} failed (exit {proc.returncode}):\n{' '.join(cmd)}\n"
                           f"{proc.stderr}{proc.stdout}")


def _zip_add(zf: zipfile.ZipFile, name: str, data: bytes, mode: int = 0o644) -> None:
    zi = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
    zi.compress_type = zipfile.ZIP_DEFLATED
    zi.external_attr = (0o100000 | mode) << 16
    zf.writestr(zi, data)


def build_fmu(model_id: str, out_dir: str | os.PathLike = "build/fmus", force: bool = False,
              update_sources: bool = True, src: Path | None = None) -> Path:
    """Builds one FMU (see build_fmus). Returns the path of ``<out_dir>/<model_id>.fmu``."""
    src = fmu_src_dir() if src is None else Path(src)
    model_dir = src / model_id
    if not (model_dir / "model.c").is_file():
        raise RuntimeError(f"no model {model_id!r}: {model_dir / 'model.c'} does not exist "
                           f"(models: {', '.join(model_ids(src)) or 'none'})")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu_path = out_dir / f"{model_id}.fmu"
    stamp = out_dir / f".{model_id}.stamp"
    files = _source_files(src, model_id)
    fragment_path = model_dir / "documentation.html"
    digest = _digest(model_id, files, [fragment_path])
    if not force and fmu_path.is_file() and stamp.is_file() and stamp.read_text().strip() == digest:
        return fmu_path

    with tempfile.TemporaryDirectory(prefix=f"aspifmu-{model_id}-") as tmp:
        lib = Path(tmp) / f"{model_id}.so"
        _compile(src, model_id, lib)
        info = read_model(lib)
        if info.identifier != model_id:
            raise RuntimeError(f"fmu_src/{model_id}/model.c declares modelIdentifier {info.identifier!r}; "
                               f"it must equal its folder name {model_id!r}")
        names = [p.name for p in files]
        xml = model_description_xml(info, names)
        fragment = fragment_path.read_text(encoding="utf-8") if fragment_path.is_file() else ""
        doc = _doc_html(info, fragment)
        if update_sources:
            committed = model_dir / "modelDescription.xml"
            try:
                if not committed.is_file() or committed.read_text(encoding="utf-8") != xml:
                    committed.write_text(xml, encoding="utf-8")
            except OSError:
                pass  # read-only source tree (installed package): the FMU still gets the XML
        tmp_fmu = Path(tmp) / f"{model_id}.fmu"
        with zipfile.ZipFile(tmp_fmu, "w") as zf:
            _zip_add(zf, "modelDescription.xml", xml.encode("utf-8"))
            _zip_add(zf, f"binaries/{PLATFORM}/{model_id}.so", lib.read_bytes(), 0o755)
            for p in files:
                _zip_add(zf, f"sources/{p.name}", p.read_bytes())
            _zip_add(zf, "documentation/index.html", doc.encode("utf-8"))
        shutil.move(str(tmp_fmu), str(fmu_path))
    stamp.write_text(digest + "\n")
    return fmu_path


def build_fmus(out_dir: str | os.PathLike = "build/fmus", ids: list[str] | None = None, force: bool = False,
               update_sources: bool = True) -> dict[str, Path]:
    """Builds the FMUs ``<out_dir>/<Id>.fmu`` of every model in ``fmu_src`` (or of ``ids``).

    Rebuilds only FMUs whose inputs changed unless ``force``. With ``update_sources`` (the
    default) the generated ``modelDescription.xml`` is also written to ``fmu_src/<Id>/``.
    Raises RuntimeError with the compiler's output when compilation fails."""
    src = fmu_src_dir()
    ids = model_ids(src) if ids is None else list(ids)
    if not ids:
        raise RuntimeError(f"no models found in {src} (expected {src}/<Id>/model.c)")
    return {i: build_fmu(i, out_dir, force=force, update_sources=update_sources, src=src) for i in ids}
