"""The CMake build (CMakeLists.txt): the same flags as the Python build, and from a copy of the
repository without python/ every FMU binary and archive, which run the README's closed loop
to the same bits as the FMUs of ``python build.py``."""
import math
import re
import shutil
import subprocess
import zipfile
from pathlib import Path

import pytest
from aspifmu.cosim import System, simulate
from aspifmu.fmubuild import cflags, model_ids

REPO = Path(__file__).resolve().parent.parent
CMAKE_FLAGS = REPO / "fmu_src" / "cmake" / "cflags.cmake"


def readme_closed_loop(fmus, stop_time=45.0, step_size=1e-3, **options):
    """The closed loop of the README's "Using the pieces" (controller mode 1 on the plant,
    x_d = 5 sin t) with the FMUs ``fmus`` (model id -> .fmu)."""
    system = System()
    system.add("controller", fmus["AspiController"], start_values={"mode": 1, "x": 1.8})
    system.add("plant", fmus["AspiActuator"], start_values={"x0": 1.8})
    system.connect("plant.x", "controller.x")
    system.connect("controller.v", "plant.v")
    system.set_input("controller.xd", lambda t: 5 * math.sin(t))
    system.set_input("controller.dxd", lambda t: 5 * math.cos(t))
    with system:
        return simulate(system, stop_time=stop_time, step_size=step_size, **options)


def cmake_lists(path):
    """``set(NAME a b ...)`` of a CMake file as {NAME: [a, b, ...]}."""
    return {m.group(1): m.group(2).split()
            for m in re.finditer(r"^set\((\w+)\s+([^)]*)\)", path.read_text(), re.MULTILINE)}


def test_cmake_flags_are_those_of_cflags_py():
    lists = cmake_lists(CMAKE_FLAGS)
    expected = {}
    for name in ("C_FLAGS", "SHARED_FLAGS", "FMU_LINK_FLAGS"):
        for key, flags in getattr(cflags, name).items():
            expected[f"ASPI_{name}_{key.upper()}"] = flags
    assert lists == expected
    assert "-ffp-contract=off" in lists["ASPI_C_FLAGS_GNU"]


@pytest.fixture(scope="module")
def cmake_build(tmp_path_factory):
    """A copy of the repository without python/ (and without tests/, build/, .git) built
    with CMake alone: configure, every binary, the fmus target. Returns the build folder."""
    if shutil.which("cmake") is None:
        pytest.skip("cmake is not installed")
    root = tmp_path_factory.mktemp("cmake")
    src = root / "repo"
    shutil.copytree(REPO, src, ignore=shutil.ignore_patterns(".git", "python", "tests", "build", "*.so",
                                                             "*.fmu", "__pycache__"))
    build = root / "build"
    for cmd in (["cmake", "-S", str(src), "-B", str(build)],
                ["cmake", "--build", str(build)],
                ["cmake", "--build", str(build), "--target", "fmus"]):
        proc = subprocess.run(cmd, capture_output=True, text=True)
        assert proc.returncode == 0, f"{' '.join(cmd)}:\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return build


@pytest.mark.slow
def test_cmake_builds_every_binary_and_archive(cmake_build):
    for version in (2, 3):
        for model in model_ids():
            fmu = cmake_build / "fmus" / f"fmi{version}" / f"{model}.fmu"
            with zipfile.ZipFile(fmu) as zf:
                names = zf.namelist()
                description = zf.read("modelDescription.xml").decode()
            assert f'fmiVersion="{version}.0"' in description
            binaries = [n for n in names if n.startswith("binaries/") and not n.endswith("/")]
            assert len(binaries) == 1 and Path(binaries[0]).stem == model, names
            assert (cmake_build / f"fmi{version}" / model / binaries[0]).is_file()
            assert {"sources/model.c", "documentation/index.html", "documentation/LICENSE.txt"} <= set(names)
            assert any(n.startswith(f"sources/fmi{version}_glue") for n in names)


@pytest.mark.slow
def test_cmake_built_fmi2_closed_loop_equals_the_python_built_one(cmake_build, fmus):
    built = {m: cmake_build / "fmus" / "fmi2" / f"{m}.fmu" for m in model_ids()}
    ours, theirs = readme_closed_loop(built), readme_closed_loop(fmus)
    assert ours.dtype == theirs.dtype and ours.tobytes() == theirs.tobytes()
    assert theirs["plant.x"].std() > 1.0  # the loop tracked the 5 um sine
