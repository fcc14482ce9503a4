"""aspifmu.fmubuild.build_fmus: an unchanged FMU is not rebuilt unless forced; a compiler
error and an unknown model are reported by name."""
import os
import shutil
from pathlib import Path

import pytest
from aspifmu import fmubuild

ACT = "AspiActuator"
REPO = Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_build_skips_unchanged_and_rebuilds_on_force(tmp_path):
    out = tmp_path / "fmus"
    first = fmubuild.build_fmus(out, ids=[ACT], update_sources=False)[ACT]
    mtime = first.stat().st_mtime_ns
    again = fmubuild.build_fmus(out, ids=[ACT], update_sources=False)[ACT]
    assert again == first and again.stat().st_mtime_ns == mtime
    os.utime(first, ns=(0, 0))
    forced = fmubuild.build_fmus(out, ids=[ACT], force=True, update_sources=False)[ACT]
    assert forced.stat().st_mtime_ns != 0
    assert ACT in fmubuild.model_ids()


def test_build_reports_compiler_errors_and_unknown_models(tmp_path, monkeypatch):
    src = tmp_path / "fmu_src"
    for part in ("sources", "include"):
        shutil.copytree(REPO / "fmu_src" / part, src / part)
    (src / "Broken").mkdir()
    (src / "Broken" / "model.c").write_text("int broken(void) { return undefined_name; }\n")
    monkeypatch.setenv("ASPIFMU_FMU_SRC", str(src))
    with pytest.raises(RuntimeError, match="(?s)compiling Broken failed.*undefined_name"):
        fmubuild.build_fmus(tmp_path / "out", ids=["Broken"])
    with pytest.raises(RuntimeError, match="no model 'Nope'"):
        fmubuild.build_fmus(tmp_path / "out", ids=["Nope"])
