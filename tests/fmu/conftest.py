"""Fixtures of the FMU tests: ``fmu_id`` runs a glue test once for every FMU in fmu_src/."""
import pytest
from aspifmu.fmubuild import model_ids


def pytest_generate_tests(metafunc):
    if "fmu_id" in metafunc.fixturenames:
        metafunc.parametrize("fmu_id", model_ids())


@pytest.fixture
def fmu(fmus, fmu_id):
    """Path of the built FMU ``fmu_id``."""
    return fmus[fmu_id]
