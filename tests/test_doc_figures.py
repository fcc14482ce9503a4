"""The numbers the docs quote are tools/doc_figures.py's: each generated block of README.md and
docs/ is what a fresh run writes (exactly, for the co-simulation results; for a timing block,
the script's rendering of its own figures -- no timing is asserted here). The guides' commands
are checked too: those of aspifmu run, those of OMSimulator (not installable here) carry the
flags and the API they need."""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))
doc_figures = pytest.importorskip("doc_figures", reason="tools/ is part of a checkout, not of the installed package")


def documents():
    return {f: (ROOT / f).read_text(encoding="utf-8") for f in doc_figures.FILES}


def test_every_block_is_known_and_every_generator_is_used():
    used = {name: f for f, text in documents().items() for name, _ in doc_figures.blocks_in(text)}
    assert set(used) == set(doc_figures.BLOCKS), used
    for text in documents().values():  # no unclosed or nested marker
        assert text.count("<!-- doc_figures:") == text.count("<!-- /doc_figures -->")


@pytest.mark.slow
def test_deterministic_blocks_are_a_fresh_run(fmus):
    names = [n for n in doc_figures.BLOCKS if n not in doc_figures.TIMINGS]
    fresh = doc_figures.render(names, fmus)
    for f, text in documents().items():
        for name, old in doc_figures.blocks_in(text):
            if name in fresh:
                assert old == fresh[name], f"{f}: {name} is stale; run python tools/doc_figures.py"


def test_measured_blocks_are_the_scripts_rendering_of_their_figures():
    seen = set()
    for f, text in documents().items():
        for name, old in doc_figures.blocks_in(text):
            if name not in doc_figures.TIMINGS:
                continue
            parse, render, _compared = doc_figures.TIMINGS[name]
            figures = parse(old)
            assert figures, f"{f}: {name} is not the script's text: {old}"
            assert render(*figures) == old, f"{f}: {name}"
            seen.add(name)
    assert seen == set(doc_figures.TIMINGS)


def test_the_simulink_table_is_the_issue_20_measurement(fmus):
    """The numbers issue 20 measured where the hand-written table was wrong, as issue 18
    moved them: the zetaHat loop kept slow against the sample rate holds the delayed loop at
    h/tau = 0.1 (it left the funnel 16 times there before)."""
    text = (ROOT / "docs" / "guides" / "simulink.md").read_text(encoding="utf-8")
    assert "| 5e-3 s | 0.05 | max \\|e\\| over 40–45 s = 0.039 µm, \\|v\\| ≤ 4.18 A" in text
    assert "| 1e-2 s | 0.1 | max \\|e\\| over 40–45 s = 0.0045 µm, \\|v\\| ≤ 4.18 A, inside the funnel" in text
    assert "| 0.011 µm, \\|v\\| ≤ 4.18 A, inside |" in text


def omsimulator_lines(text):
    return [line for line in text.splitlines() if re.match(r"\s*OMSimulator\s+\S+\.ssp", line)]


def test_the_omsimulator_commands_have_the_flags_and_api_they_need():
    from aspifmu import presets
    text = (ROOT / "docs" / "guides" / "openmodelica.md").read_text(encoding="utf-8")
    lines = omsimulator_lines(text)
    assert lines, "no OMSimulator command line in the guide"
    stop = presets.load("paper").stop_time
    for line in lines:  # the CLI's own --stopTime default (1 s) overrides the archive's
        assert f"--stopTime={stop:g}" in line, line
    assert "from OMSimulator import OMSimulator" not in text  # gone in OMSimulator 3.0
    code = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert any("from OMSimulator import SSP" in c and "model.instantiate()" in c for c in code), code
    assert "Jacobi" in text and "Gauss-Seidel timing" not in text


@pytest.mark.slow
def test_the_guides_aspifmu_commands_run(tmp_path, fmus):
    """The command the Simulink guide gives for its table, shortened to 2 s."""
    text = (ROOT / "docs" / "guides" / "simulink.md").read_text(encoding="utf-8")
    assert "`aspifmu simulate --algorithm jacobi --step H --tau T`" in text
    fmu_dir = Path(next(iter(fmus.values()))).parent
    # the child imports what this process imports (a relative PYTHONPATH of a checkout too)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(os.path.abspath(p) for p in sys.path if p))
    proc = subprocess.run([sys.executable, "-m", "aspifmu", "simulate", "--algorithm", "jacobi", "--step", "5e-3",
                           "--tau", "0.1", "--stop-time", "2", "--fmus", str(fmu_dir), "--out",
                           str(tmp_path / "run.csv")], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert (tmp_path / "run.csv").stat().st_size > 1000


@pytest.mark.slow
def test_the_openmodelica_guides_ssp_command_runs_and_omsimulator_gets_its_stop_time(tmp_path, fmus):
    """`aspifmu ssp --preset paper --out closed_loop.ssp` as the guide gives it (with the test's
    FMUs); the archive's stop time is the one the guide passes to OMSimulator's --stopTime."""
    from aspifmu.cosim.ssp import ssp_experiment
    text = (ROOT / "docs" / "guides" / "openmodelica.md").read_text(encoding="utf-8")
    assert "aspifmu ssp --preset paper --out closed_loop.ssp" in text
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(os.path.abspath(p) for p in sys.path if p))
    own = tmp_path / "fmus"  # a copy: the command may rebuild into its --fmu-dir
    shutil.copytree(Path(next(iter(fmus.values()))).parent, own)
    proc = subprocess.run([sys.executable, "-m", "aspifmu", "ssp", "--preset", "paper", "--out", "closed_loop.ssp",
                           "--fmu-dir", str(own)], capture_output=True, text=True, cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    _start, stop, step = ssp_experiment(tmp_path / "closed_loop.ssp")
    assert step == 1e-3
    for line in omsimulator_lines(text):
        assert f"--stopTime={stop:g}" in line
