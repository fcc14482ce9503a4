"""The layout keeps its shape.

* No Python function in python/aspifmu over MAX_FUNCTION_LINES lines (from its ``def``
  line to its last line, docstring included).
* No import circle: no set of files that import each other in a loop.
  Python (python/aspifmu, tests excluded): every ``import`` and ``from ... import``,
  also inside functions; ``from pkg import sub`` imports the file of ``sub``, ``from pkg
  import name`` (a name that is not a submodule) the package's ``__init__.py``.
  C (fmu_src/): each .c file of each model's FMI 2.0 and 3.0 build (fmubuild's source
  lists), preprocessed (so that macros and included .c files count); a file that calls a
  function defined (not static) in exactly one other file of the build, and not in
  itself, imports that file.
"""
from __future__ import annotations

import ast
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from aspifmu.cosim.ordering import strongly_connected_components
from aspifmu.fmubuild.sources import FMI_VERSIONS, c_sources, fmu_src_dir, include_dirs, model_ids

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "python" / "aspifmu"
MAX_FUNCTION_LINES = 100


def long_functions(path: Path, limit: int = MAX_FUNCTION_LINES):
    """'file:line name (n lines)' of every function or method of ``path`` over ``limit``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    where = path.relative_to(ROOT) if ROOT in path.parents else path.name
    return [f"{where}:{n.lineno} {n.name} ({n.end_lineno - n.lineno + 1} lines)"
            for n in ast.walk(tree) if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
            and n.end_lineno - n.lineno + 1 > limit]


def test_no_function_over_100_lines():
    found = [hit for f in sorted(PACKAGE.rglob("*.py")) for hit in long_functions(f)]
    assert not found, "split these into named parts:\n" + "\n".join(found)


def test_the_length_check_counts_lines(tmp_path):
    body = "\n".join(f"    x{i} = {i}" for i in range(99))
    short, long_ = tmp_path / "short.py", tmp_path / "long.py"
    short.write_text(f"def f():\n{body}\n")               # 100 lines
    long_.write_text(f"class A:\n    def g(self):\n    {body.replace(chr(10), chr(10) + '    ')}\n"
                     "        return 1\n")                  # 101 lines
    assert long_functions(short) == []
    assert long_functions(long_) == ["long.py:2 g (101 lines)"]


# ------------------------------------------------------------------ import circles ----

def circles(edges):
    """Sets of nodes (sorted lists) that reach each other: the strongly connected
    components of more than one node."""
    succ = {}
    for a, b in sorted(edges):
        succ.setdefault(a, []).append(b)
    return sorted(sorted(c) for c in strongly_connected_components(sorted(succ), succ)
                  if len(c) > 1)


def _module_name(path: Path, package: Path) -> str:
    parts = list(path.relative_to(package.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def python_imports(package: Path = PACKAGE):
    """(importing module, imported module) of every import between modules of ``package``
    (compiled .pyx modules are nodes too)."""
    files = {_module_name(f, package): f for f in sorted(package.rglob("*.py"))
             + sorted(package.rglob("*.pyx"))}
    edges = set()
    for mod, f in files.items():
        if f.suffix != ".py":
            continue
        base = mod.split(".") if f.name == "__init__.py" else mod.split(".")[:-1]
        for node in ast.walk(ast.parse(f.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                here = base[:len(base) - node.level + 1] if node.level else []
                target = ".".join(here + ([node.module] if node.module else []))
                targets = [f"{target}.{a.name}" if f"{target}.{a.name}" in files else target
                           for a in node.names]
            else:
                continue
            for t in targets:
                while t and t not in files:  # an attribute of a module: that module
                    t = t.rpartition(".")[0]
                if t and t != mod:
                    edges.add((mod, t))
    return edges


_TOKEN = re.compile(r'"(?:\\.|[^"\\])*"|\'(?:\\.|[^\'\\])*\'|[A-Za-z_]\w*|\S')
_NOT_CALLS = {"if", "while", "for", "switch", "return", "sizeof", "do", "else", "case",
              "defined", "_Alignof", "typeof", "__typeof__", "__attribute__"}


def c_functions(text: str):
    """(defined, defined static, called) function names of preprocessed C ``text``."""
    toks = _TOKEN.findall(text)
    public, private, called = set(), set(), set()
    depth, start = 0, 0
    for i, t in enumerate(toks):
        if t == "{":
            if depth == 0 and i and toks[i - 1] == ")":  # a function body opens
                j, level = i - 1, 0
                while j >= start:
                    level += (toks[j] == ")") - (toks[j] == "(")
                    if level == 0:
                        break
                    j -= 1
                (private if "static" in toks[start:j] else public).add(toks[j - 1])
            depth += 1
        elif t == "}":
            depth -= 1
            start = i + 1 if depth == 0 else start
        elif t == ";" and depth == 0:
            start = i + 1
        elif depth > 0 and t == "(" and re.match(r"[A-Za-z_]\w*$", toks[i - 1]) \
                and toks[i - 1] not in _NOT_CALLS:
            called.add(toks[i - 1])
    return public, private, called


def c_calls(src: Path, cc: str):
    """(calling file, called file) over every model's FMI 2.0 and 3.0 build."""
    edges = set()
    for model_id in model_ids(src):
        for version in FMI_VERSIONS:
            flags = [a for d in include_dirs(src, model_id, version) for a in ("-I", str(d))]
            info = {}
            for f in c_sources(src, model_id, version):
                text = subprocess.run([cc, "-E", "-P", *flags, str(f)], capture_output=True,
                                      text=True, check=True).stdout
                info[f.relative_to(src).as_posix()] = c_functions(text)
            for f, (public, private, called) in info.items():
                for name in sorted(called - public - private):
                    owners = [g for g, (p, _s, _c) in info.items() if name in p and g != f]
                    if len(owners) == 1:
                        edges.add((f, owners[0]))
    return edges


def test_no_python_import_circle():
    found = circles(python_imports())
    assert not found, "Python modules that import each other in a loop: " + "; ".join(
        " <-> ".join(c) for c in found)


@pytest.mark.slow
def test_no_c_call_circle():
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler to preprocess fmu_src/ with")
    found = circles(c_calls(fmu_src_dir(), cc))
    assert not found, "C files that call each other in a loop: " + "; ".join(
        " <-> ".join(c) for c in found)


def test_the_circle_checks_find_circles(tmp_path):
    assert circles({("a", "b"), ("b", "c"), ("c", "a"), ("c", "d")}) == [["a", "b", "c"]]
    assert circles({("a", "b"), ("b", "c")}) == []
    pkg = tmp_path / "pkg"
    (pkg / "sub").mkdir(parents=True)
    (pkg / "__init__.py").write_text("from .a import f\n")
    (pkg / "a.py").write_text("def f():\n    from .sub import b\n")
    (pkg / "sub" / "__init__.py").write_text("")
    (pkg / "sub" / "b.py").write_text("from .. import a\n")
    assert circles(python_imports(pkg)) == [["pkg.a", "pkg.sub.b"]]
    public, private, called = c_functions(
        'static int g(int x) { return x; }\nint f(void) { if (g(1)) h("(x"); return k(2); }')
    assert (public, private, called) == ({"f"}, {"g"}, {"g", "h", "k"})
