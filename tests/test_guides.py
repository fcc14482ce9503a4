"""docs/guides/fmpy.md runs as written: each ```python block is executed in order, in one
namespace, in an empty folder, and prints exactly the ```text block that follows it."""
import contextlib
import io
import re
from pathlib import Path

import pytest

GUIDE = Path(__file__).resolve().parent.parent / "docs" / "guides" / "fmpy.md"


def blocks(text):
    """(code, expected output or None) for each python block, in order."""
    found = re.findall(r"```(python|text)\n(.*?)```", text, flags=re.S)
    out = []
    for i, (kind, body) in enumerate(found):
        if kind == "python":
            nxt = found[i + 1] if i + 1 < len(found) else None
            out.append((body, nxt[1] if nxt and nxt[0] == "text" else None))
    return out


@pytest.mark.slow
def test_fmpy_guide_runs_and_prints_what_it_says(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    namespace = {"__name__": "__guide__"}
    pairs = blocks(GUIDE.read_text(encoding="utf-8"))
    assert len(pairs) >= 4
    for code, expected in pairs:
        buffer = io.StringIO()
        with contextlib.redirect_stdout(buffer):
            exec(compile(code, str(GUIDE), "exec"), namespace)
        if expected is not None:
            assert buffer.getvalue() == expected, code
