"""A build writes only into its output folder; regenerating the committed
modelDescription.xml is the explicit `python build.py --update-sources`; build.py without its
dependencies or with an unwritable --out says so in one line and exits 2."""
import hashlib
import os
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from aspifmu.fmubuild import build_fmus

ROOT = Path(__file__).resolve().parent.parent
BUILD_PY = ROOT / "build.py"


def _digests(folder):
    return {str(p.relative_to(folder)): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


@pytest.mark.slow
def test_build_leaves_the_sources_alone_and_update_sources_rewrites(tmp_path, monkeypatch):
    src = tmp_path / "fmu_src"
    shutil.copytree(ROOT / "fmu_src", src, ignore=shutil.ignore_patterns("__pycache__"))
    stale = src / "AspiActuator" / "modelDescription.xml"
    stale.write_text(stale.read_text(encoding="utf-8").replace('version="', 'version="0.0.0-'),
                     encoding="utf-8")
    before = _digests(src)
    monkeypatch.setenv("ASPIFMU_FMU_SRC", str(src))
    monkeypatch.chdir(tmp_path)
    fmus = build_fmus("out")
    assert {"AspiActuator", "AspiController"} <= set(fmus)
    assert _digests(src) == before  # byte for byte, the stale XML included

    proc = subprocess.run([sys.executable, str(BUILD_PY), "--update-sources", "--out",
                           str(tmp_path / "out2"), "AspiActuator"], capture_output=True,
                          text=True, timeout=600, env=dict(os.environ, ASPIFMU_FMU_SRC=str(src)))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with zipfile.ZipFile(tmp_path / "out2" / "AspiActuator.fmu") as zf:
        generated = zf.read("modelDescription.xml").decode("utf-8")
    assert stale.read_text(encoding="utf-8") == generated
    after = _digests(src)
    assert {k for k in after if after[k] != before[k]} == {"AspiActuator/modelDescription.xml"}


def test_build_py_without_markdown_says_what_to_install(tmp_path):
    # -S: no site-packages, so markdown cannot be imported (the FMI headers are committed)
    proc = subprocess.run([sys.executable, "-S", str(BUILD_PY), "--out", str(tmp_path)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "markdown" in lines[0] and "pip install" in lines[0], proc.stderr
    assert "Traceback" not in proc.stderr and not any(tmp_path.iterdir())


def test_build_py_unwritable_out_is_one_line(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    for out in ("/proc/aspifmu-cannot-write-here", str(blocker / "fmus")):
        proc = subprocess.run([sys.executable, str(BUILD_PY), "--out", out],
                              capture_output=True, text=True, timeout=120)
        assert proc.returncode == 2, proc.stderr
        lines = proc.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("build.py: cannot write the FMUs to "), \
            proc.stderr
