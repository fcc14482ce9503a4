"""One version, one license, everywhere they are shown: LICENSE in the repository, the wheel
and both FMUs; `aspifmu --version` equal to the package metadata and both FMUs' `version`;
the FMUs' copyright/license attributes and the model sections of their documentation."""
import importlib.metadata
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import aspifmu
import pytest
from aspifmu.cli import main
from aspifmu.experiments.datasets import NONTWIN_FILES
from aspifmu.fmubuild import metadata
from fmpy.validation import validate_fmu

ROOT = Path(__file__).resolve().parent.parent
PYPROJECT = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))


def _xml_root_attrs(fmu):
    with zipfile.ZipFile(fmu) as zf:
        xml = zf.read("modelDescription.xml").decode("utf-8")
    head = xml[xml.index("<fmiModelDescription"):xml.index(">", xml.index("<fmiModelDescription"))]
    return dict(re.findall(r'(\w+)="([^"]*)"', head))


def test_license_file_and_metadata_agree():
    text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    assert text.startswith("BSD 2-Clause License")
    assert "Copyright (c) 2026 the aspifmu developers" in text
    assert PYPROJECT["project"]["license"] == metadata.LICENSE_ID == "BSD-2-Clause"
    assert "LICENSE" in PYPROJECT["project"]["license-files"]
    assert metadata.copyright_notice() == "Copyright (c) 2026 the aspifmu developers"


@pytest.mark.slow
def test_version_is_written_once_and_shown_everywhere(fmus, capsys):
    assert PYPROJECT["project"]["dynamic"].count("version") == 1
    assert "version" not in PYPROJECT["project"]
    assert metadata.package_version() == aspifmu.__version__
    with pytest.raises(SystemExit):
        main(["--version"])
    assert capsys.readouterr().out.strip() == f"aspifmu {aspifmu.__version__}"
    for model_id, path in fmus.items():
        assert _xml_root_attrs(path)["version"] == aspifmu.__version__, model_id
        with zipfile.ZipFile(path) as zf:
            doc = zf.read("documentation/index.html").decode("utf-8")
        assert f"Version {aspifmu.__version__} " in doc
    try:  # installed (as CI does with pip install .): pip show reads this metadata
        installed = importlib.metadata.version("aspifmu")
    except importlib.metadata.PackageNotFoundError:
        installed = None
    if installed is not None:
        assert installed == aspifmu.__version__
        shown = subprocess.run([sys.executable, "-m", "pip", "show", "aspifmu"],
                               capture_output=True, text=True).stdout
        assert f"Version: {aspifmu.__version__}" in shown.splitlines()


def test_both_fmus_carry_license_copyright_and_validate(fmus):
    license_text = (ROOT / "LICENSE").read_text(encoding="utf-8")
    for model_id, path in fmus.items():
        attrs = _xml_root_attrs(path)
        assert attrs["copyright"] == "Copyright (c) 2026 the aspifmu developers"
        assert attrs["license"].startswith("BSD-2-Clause")
        with zipfile.ZipFile(path) as zf:
            assert zf.read("documentation/LICENSE.txt").decode("utf-8") == license_text
            doc = zf.read("documentation/index.html").decode("utf-8")
        assert 'href="LICENSE.txt"' in doc
        assert validate_fmu(str(path)) == [], model_id


@pytest.mark.parametrize("model_id, sections", [("AspiActuator", ["1", "2", "7"]),
                                                ("AspiController", ["2", "3", "4", "5", "8", "10"])])
def test_fmu_documentation_carries_its_model_sections_from_docs(fmus, model_id, sections):
    """The sections are docs/model.md's own text, converted at build time: they cannot drift."""
    with zipfile.ZipFile(fmus[model_id]) as zf:
        doc = zf.read("documentation/index.html").decode("utf-8")
    assert "<!-- docs/model.md" not in doc  # the fragment's marker was replaced
    assert metadata.model_sections_html(sections) in doc
    for n in sections:
        assert f'id="model-{n}"' in doc
    others = {"1", "2", "3", "4", "5", "6", "7", "8", "9", "10"} - set(sections)
    assert not any(f'id="model-{n}"' in doc for n in others)


def _build_wheel(tmp_path):
    """A wheel built from a copy of the repository (the checkout stays untouched)."""
    src = tmp_path / "src"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(
        ".git", "build", "dist", "results", ".venv", "*.so", "*.o", "*.fmu", "__pycache__",
        "*.egg-info", "_core.c", "_loop.c", ".pytest_cache"))
    cmd = [sys.executable, "-m", "pip", "wheel", "--no-deps", "-q", "-w", str(tmp_path / "dist")]
    try:  # offline when this environment can build it, else pip fetches the build requirements
        import setuptools
        ok = (int(setuptools.__version__.split(".")[0]) >= 77
              and importlib.util.find_spec("Cython") is not None)
    except ImportError:
        ok = False
    if ok:
        cmd.append("--no-build-isolation")
    proc = subprocess.run(cmd + [str(src)], capture_output=True, text=True, timeout=1200)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    (wheel,) = (tmp_path / "dist").glob("aspifmu-*.whl")
    return wheel


@pytest.mark.slow
def test_wheel_carries_license_version_and_what_the_fmu_build_needs(tmp_path):
    wheel = _build_wheel(tmp_path)
    assert wheel.name.startswith(f"aspifmu-{aspifmu.__version__}-")
    license_text = (ROOT / "LICENSE").read_bytes()
    with zipfile.ZipFile(wheel) as zf:
        names = zf.namelist()
        dist_info = next(n.split("/")[0] for n in names if n.endswith(".dist-info/METADATA"))
        meta = zf.read(f"{dist_info}/METADATA").decode("utf-8")
        assert f"Version: {aspifmu.__version__}" in meta.splitlines()
        assert "License-Expression: BSD-2-Clause" in meta.splitlines()
        assert zf.read(f"{dist_info}/licenses/LICENSE") == license_text
        assert zf.read("aspifmu/_data/LICENSE") == license_text
        assert zf.read("aspifmu/_data/docs/model.md") == (ROOT / "docs" / "model.md").read_bytes()
        for name in NONTWIN_FILES:  # the main job's data set (aspifmu reproduce fits it)
            assert zf.read(f"aspifmu/_data/{name}") == (ROOT / name).read_bytes(), name
        assert "aspifmu/_fmu_src/AspiActuator/model.c" in names


@pytest.mark.slow
def test_reproduce_from_the_installed_wheel_covers_the_shipped_data_set(tmp_path):
    """``pip install`` (not editable) then ``aspifmu reproduce``: the package runs from its
    installed copy only and fits the non-twin data set its report names."""
    wheel = _build_wheel(tmp_path)
    site = tmp_path / "site"
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps",
                           "--no-index", "--target", str(site), str(wheel)],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "ASPIFMU_FMU_SRC")}
    env.update(PYTHONPATH=str(site), MPLBACKEND="Agg")
    where = subprocess.run([sys.executable, "-c", "import aspifmu; print(aspifmu.__file__)"],
                           capture_output=True, text=True, env=env, cwd=tmp_path, timeout=120)
    assert Path(where.stdout.strip()).is_relative_to(site), where.stdout + where.stderr
    out = tmp_path / "results"
    proc = subprocess.run([sys.executable, "-m", "aspifmu", "reproduce", "--out", str(out)],
                          capture_output=True, text=True, env=env, cwd=tmp_path, timeout=1200)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    png = out / "identification_datasets.png"
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    report = (out / "report.md").read_text()
    assert "(identification_datasets.png)" in report and "the non-twin actuator" in report
