"""FMU folders are never overwritten: ``--fmu-dir`` reuses the project's current build (any
platform set), rebuilds only what this package built there, refuses a folder of other FMUs
in one line naming ``--fmus``; ``--fmus DIR`` and ``ssp --params`` carry the FMUs as they
are, byte for byte."""
import hashlib
import shutil
import zipfile
from pathlib import Path

import pytest
from aspifmu.cli import main
from aspifmu.fmubuild import cache
from aspifmu.fmubuild.archive import read_stamp, stamp_path
from fmpy import read_model_description

IDS = ("AspiActuator", "AspiController", "AspiReference")


def _files(folder):
    """Every file of the folder (stamps included) by name -> sha256."""
    return {p.name: hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(Path(folder).iterdir()) if p.is_file()}


def _ssp_fmus(path):
    with zipfile.ZipFile(path) as zf:
        return {Path(n).stem: zf.read(n) for n in zf.namelist() if n.endswith(".fmu")}


@pytest.fixture
def own(built_dir):
    """The folder of ``aspifmu build --params P --out own`` (session-wide: read only)."""
    return built_dir


@pytest.fixture
def project_dir(fmus, tmp_path):
    """A copy of the session's project build with its stamps."""
    folder = tmp_path / "project"
    shutil.copytree(Path(fmus["AspiActuator"]).parent, folder)
    return folder


@pytest.mark.parametrize("command", [
    ["ssp", "--out", "{tmp}/x.ssp"], ["simulate", "--stop-time", "0.1", "--out", "{tmp}/x.csv"],
    ["reproduce", "--out", "{tmp}/results"], ["sweep", "{tmp}/none.toml", "--out", "{tmp}/s"]])
def test_fmu_dir_of_a_params_build_is_refused_and_left_byte_identical(own, tmp_path, capsys,
                                                                      command):
    before = _files(own)
    argv = [a.format(tmp=tmp_path) for a in command] + ["--fmu-dir", str(own)]
    if command[0] == "sweep":
        (tmp_path / "none.toml").write_text('[base]\npreset = "paper"\nstop_time = 0.1\n'
                                            '[factors]\nnoise_seed = [1]\n')
    assert main(argv) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"--fmu-dir {own}" in err, err
    assert "aspifmu build --params" in err and "left as it is" in err
    if command[0] in ("ssp", "simulate"):
        assert f"give --fmus {own}" in err
    assert _files(own) == before  # nothing replaced, nothing added


@pytest.mark.slow
def test_ssp_fmus_carries_them_byte_identical_with_their_experiment(own, tmp_path, capsys):
    before = _files(own)
    out = tmp_path / "own.ssp"
    assert main(["ssp", "--fmus", str(own), "--out", str(out)]) == 0
    carried = _ssp_fmus(out)
    for m in ("AspiActuator", "AspiController"):
        assert carried[m] == (own / f"{m}.fmu").read_bytes(), m
    assert "AspiReference" in carried  # the project's, built aside: own has none
    assert _files(own) == before
    from aspifmu.cosim.ssp import ssp_experiment
    exp = read_model_description(str(own / "AspiController.fmu")).defaultExperiment
    assert ssp_experiment(out) == (0.0, float(exp.stopTime), float(exp.stepSize))
    # start values: the FMUs' own, only the experiment's x(0) set (no paper tau)
    with zipfile.ZipFile(out) as zf:
        plant = zf.read("resources/plant.ssv").decode()
    assert 'name="x0"' in plant and 'name="tau"' not in plant


@pytest.mark.slow
def test_ssp_params_carries_the_fmus_build_params_makes(own, params_file, tmp_path):
    out = tmp_path / "p.ssp"
    assert main(["ssp", "--params", str(params_file), "--out", str(out)]) == 0
    carried = _ssp_fmus(out)
    for m in ("AspiActuator", "AspiController"):  # the build is deterministic
        assert carried[m] == (own / f"{m}.fmu").read_bytes(), m


def test_simulate_params_and_fmus_built_from_them_are_the_same_run(own, params_file, fmus,
                                                                     tmp_path):
    """docs/presets.md: --params P on the project's FMUs and --fmus DIR (built from P)
    take the same step, start values and stop time: the CSVs are equal byte for byte."""
    a, b = tmp_path / "params.csv", tmp_path / "fmus.csv"
    fmu_dir = str(Path(fmus["AspiActuator"]).parent)
    assert main(["simulate", "--params", str(params_file), "--fmu-dir", fmu_dir,
                 "--stop-time", "0.5", "--out", str(a)]) == 0
    assert main(["simulate", "--fmus", str(own), "--stop-time", "0.5", "--out", str(b)]) == 0
    assert a.read_bytes() == b.read_bytes()
    step = float(read_model_description(str(own / "AspiController.fmu")).defaultExperiment.stepSize)
    assert len(a.read_text().splitlines()) == round(0.5 / step) + 2  # header + rows


def test_the_project_build_is_reused_as_it_is(project_dir):
    before = _files(project_dir)
    fmus = cache.project_fmus(project_dir)
    assert set(IDS) <= set(fmus) and _files(project_dir) == before


@pytest.mark.parametrize("damage, why", [
    (lambda d: stamp_path(d, "AspiActuator").unlink(), "has no build stamp"),
    (lambda d: (d / "AspiActuator.fmu").write_bytes(
        (d / "AspiActuator.fmu").read_bytes() + b"\0"), "has changed since"),
    (lambda d: stamp_path(d, "AspiActuator").write_text("0" * 64 + "\n"), "older aspifmu"),
])
def test_an_fmu_the_folder_did_not_build_is_refused_not_replaced(project_dir, damage, why):
    damage(project_dir)
    before = _files(project_dir)
    with pytest.raises(cache.NotProjectFmus, match=why):
        cache.project_fmus(project_dir)
    with pytest.raises(cache.NotProjectFmus, match=why):
        cache.project_fmus(project_dir, rebuild=True)
    assert _files(project_dir) == before


def test_an_old_stamp_of_the_current_build_is_reused(project_dir):
    """A stamp of aspifmu 0.2 (the digest alone) of what fmu_src builds now natively."""
    stamp = stamp_path(project_dir, "AspiActuator")
    stamp.write_text(stamp.read_text().splitlines()[0] + "\n")
    before = _files(project_dir)
    cache.project_fmus(project_dir, ids=["AspiActuator"])
    assert _files(project_dir) == before


def test_a_stale_build_of_its_own_is_rebuilt_for_its_platforms(project_dir, monkeypatch):
    stamp = stamp_path(project_dir, "AspiController")
    lines = stamp.read_text().splitlines()
    stamp.write_text("\n".join(["f" * 64, lines[1].replace('["native"]',
                                                          '["linux64", "win64", "darwin64"]')]))
    calls = []
    monkeypatch.setattr(cache, "build_fmu", lambda m, folder, **kw: calls.append((m, kw))
                        or folder / f"{m}.fmu")
    cache.project_fmus(project_dir, ids=["AspiController", "AspiActuator"])
    assert [(m, kw["platforms"]) for m, kw in calls] == [
        ("AspiController", ["linux64", "win64", "darwin64"])]


@pytest.mark.slow
def test_a_stale_build_of_its_own_is_rebuilt(project_dir):
    stamp = stamp_path(project_dir, "AspiReference")
    lines = stamp.read_text().splitlines()
    stamp.write_text("\n".join(["f" * 64, lines[1]]) + "\n")
    fmus = cache.project_fmus(project_dir, ids=["AspiReference"])
    assert read_stamp(project_dir, "AspiReference").digest != "f" * 64
    assert Path(fmus["AspiReference"]).is_file()


def test_a_missing_fmu_is_not_built_among_other_fmus(own):
    before = _files(own)
    with pytest.raises(cache.NotProjectFmus):
        cache.project_fmus(own, ids=["AspiReference", "AspiActuator"])
    assert _files(own) == before and not (own / "AspiReference.fmu").exists()


def test_build_never_replaces_an_fmu_it_did_not_build(fmus, tmp_path, capsys):
    folder = tmp_path / "mine"
    folder.mkdir()
    shutil.copy(fmus["AspiActuator"], folder)  # the FMU alone, as a user copies it
    before = _files(folder)
    assert main(["build", "--out", str(folder)]) == 2
    err = capsys.readouterr().err
    assert "not built there by aspifmu" in err and "not replaced" in err
    assert _files(folder) == before


@pytest.mark.platforms
@pytest.mark.slow
def test_ssp_of_all_platform_fmus_keeps_them_and_their_binaries(all_fmus, tmp_path, capsys):
    """``python build.py --platforms all --out dist`` then ``aspifmu ssp --fmu-dir dist``:
    dist is left byte for byte, and the SSP carries linux64, win64 and darwin64."""
    dist = Path(all_fmus["AspiActuator"]).parent
    before = _files(dist)
    out = tmp_path / "all.ssp"
    assert main(["ssp", "--fmu-dir", str(dist), "--out", str(out)]) == 0
    assert _files(dist) == before
    for m, data in _ssp_fmus(out).items():
        assert data == (dist / f"{m}.fmu").read_bytes(), m
        with zipfile.ZipFile(dist / f"{m}.fmu") as zf:
            platforms = {n.split("/")[1] for n in zf.namelist() if n.startswith("binaries/")}
        assert platforms == {"linux64", "win64", "darwin64"}, m
