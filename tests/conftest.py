"""Shared fixtures: the FMUs, built once per test session into a temporary folder.

``fmus``: dict model id -> path of the built .fmu (every fmu_src/<Id>/model.c).
``all_fmus``: the same built with ``platforms="all"`` (linux64, win64, darwin64; zig).
``run_child``: tests.fmu_harness.run_child, runs crash-prone FMU calls in a child process.
The build does not touch fmu_src/ (update_sources=False), so that the test comparing the
committed modelDescription.xml with the generated one can catch drift."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

import fmu_harness  # noqa: E402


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
def run_child():
    return fmu_harness.run_child
