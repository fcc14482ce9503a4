"""The layout keeps its shape: no Python function in python/aspifmu over MAX_FUNCTION_LINES
lines (from its ``def`` line to its last line, docstring included)."""
from __future__ import annotations

import ast
from pathlib import Path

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
