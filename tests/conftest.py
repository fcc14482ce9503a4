"""Shared fixtures: the FMUs, built once per test session into a temporary folder.

``fmus``: dict model id -> path of the built .fmu (every fmu_src/<Id>/model.c).
``all_fmus``: the same built with ``platforms="all"`` (linux64, win64, darwin64; zig).
``params_file``, ``built_dir``: the non-twin data set identified, and its FMUs built.
The build does not touch fmu_src/ (update_sources=False), so that the test comparing the
committed modelDescription.xml with the generated one can catch drift.

Every test that drives an FMU does so through the one test host, ``tests/fmu/host.py``
(importable as ``host`` from every test module); the instances a test leaves are freed
after it."""
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
sys.path[:0] = [str(HERE), str(HERE / "fmu")]

from host import Host  # noqa: E402

# Fixtures that build a further set of FMUs: each costs a build of every model (about 10 s;
# the zig cross builds of all_fmus take minutes on a fresh machine), so their tests are in
# the slow tier. The fast tier builds only `fmus`.
SLOW_FMU_FIXTURES = {"all_fmus", "fmus3", "built_dir"}


def pytest_collection_modifyitems(items):
    """Markers that follow from the fixtures a test uses: ``fmu`` for every test of built
    FMUs; ``slow`` for those of a further FMU set, and ``platforms`` too for every
    platform's."""
    for item in items:
        used = set(getattr(item, "fixturenames", ()))
        if "all_fmus" in used:
            item.add_marker(pytest.mark.platforms)
        if used & SLOW_FMU_FIXTURES:
            item.add_marker(pytest.mark.slow)
        if used & ({"fmus"} | SLOW_FMU_FIXTURES):
            item.add_marker(pytest.mark.fmu)


@pytest.fixture(scope="session")
def fmus(tmp_path_factory):
    from aspifmu.fmubuild import build_fmus

    out = tmp_path_factory.mktemp("fmus")
    return build_fmus(out, force=True, update_sources=False)


@pytest.fixture(scope="session")
def all_fmus(tmp_path_factory):
    from aspifmu.fmubuild import build_fmus

    out = tmp_path_factory.mktemp("fmus-all")
    return build_fmus(out, platforms="all", update_sources=False)


@pytest.fixture(scope="session")
def params_file(tmp_path_factory):
    """The parameter file ``aspifmu identify`` makes of the shipped non-twin data set."""
    from aspifmu.cli import main

    out = tmp_path_factory.mktemp("identify") / "params.json"
    assert main(["identify", str(HERE.parent / "examples" / "data" / "nontwin.csv"),
                 "--out", str(out)]) == 0
    return out


@pytest.fixture(scope="session")
def built_dir(params_file, tmp_path_factory):
    """The folder ``aspifmu build --params`` makes of `params_file`."""
    from aspifmu.cli import main

    out = tmp_path_factory.mktemp("built")
    assert main(["build", "--params", str(params_file), "--out", str(out)]) == 0
    return out


@pytest.fixture(autouse=True)
def free_hosts():
    """Frees the instances a test left (a failed assertion or a skip before its free())."""
    yield
    for h in list(Host.live):
        h.free()
