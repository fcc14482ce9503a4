"""The measurement filter (issue 18, docs/timescale.md §4 and §8): the committed table is
the one the experiment computes, the noise cases hold with the default parameters, the
raw error stays the output, and the filter's state travels in the FMU state."""
from pathlib import Path

import numpy as np
import pytest
from controller_loop import run_loop, sine
from host import Host, reseal

DOC = Path(__file__).resolve().parents[1] / "docs" / "timescale.md"
CTRL = "AspiController"


@pytest.fixture(scope="module")
def rows(fmus):
    from aspifmu.experiments import noise_filter
    return noise_filter.sweep({k: str(v) for k, v in fmus.items()})


@pytest.mark.slow
def test_the_committed_table_is_the_computed_one(rows):
    from aspifmu.experiments import noise_filter as nf
    body = DOC.read_text(encoding="utf-8")
    committed = body[body.index(nf.BEGIN) + len(nf.BEGIN):body.index(nf.END)].strip()
    assert committed == nf.table(rows)


@pytest.mark.slow
@pytest.mark.parametrize("noise,dv_max,e_max", [(0.01, 0.10, 0.15), (0.05, 0.30, 0.35)])
def test_noise_with_the_default_filter(rows, noise, dv_max, e_max):
    """Default parameters, the experiment's sensor plus noise, 45 s at 1 kHz: rms dv per
    step, late max |e| (raw) and no funnel re-initialisation; the unfiltered loop is the
    comparison (its dv is several times larger)."""
    from aspifmu.experiments.noise_filter import NOISE_LEVELS
    i = NOISE_LEVELS.index(noise)
    on, off = rows["default filter"][i], rows["no filter"][i]
    assert on["dv_rms"] <= dv_max and on["late_max_e"] <= e_max and on["funnel_resets"] == 0
    assert off["dv_rms"] > 2 * on["dv_rms"]


@pytest.mark.slow
def test_the_ideal_run_is_the_unfiltered_one(rows):
    """Without noise the prediction is exact up to quantisation: the filter changes the
    late error of the paper's run by less than 10 %."""
    on, off = rows["default filter"][0], rows["no filter"][0]
    assert on["late_max_e"] == pytest.approx(off["late_max_e"], rel=0.1)


@pytest.mark.slow
def test_quiet_where_all_is_well(fmus):
    """The paper's run, ideal and with 0.01 um noise: no step-limit warning."""
    for act in ({}, {"sensorResolution": 0.03553, "noiseStd": 0.01, "seed": 1}):
        r = run_loop(fmus, 1e-3, 45.0, *sine(5.0, 1.0), act=dict({"tau": 0.1, "x0": 1.8}, **act))
        assert not [w for w in r["warnings"] if "step limit" in w] and r["funnelResets"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("ctrl", [{}, {"filterTau": 0.0}], ids=["filter", "no filter"])
def test_model_mismatch_costs_little(fmus, ctrl):
    """Actuator tau = 0.04 s against tauModel = 0.1 s, h = 4 ms, 20 s: the prediction uses
    the wrong tau, the late raw error stays within 0.1 um, the command does not alternate."""
    r = run_loop(fmus, 4e-3, 20.0, *sine(5.0, 1.0), ctrl=dict(ctrl, tauMin=0.04),
                 act={"tau": 0.04, "x0": 1.8})
    t, e = r["t"], r["x"] - r["xd"]
    assert np.max(np.abs(e[t >= 15.0])) <= 0.1 and r["funnelResets"] == 0


def test_e_is_the_raw_error_and_the_filter_state_round_trips(fmus):
    """With the filter on, the output e is x - xd as measured; a state saved after some
    noisy steps and loaded into a fresh instance continues bit for bit."""
    xd, dxd = sine(5.0, 1.0)
    act = {"tau": 0.1, "x0": 1.8, "sensorResolution": 0.03553, "noiseStd": 0.02, "seed": 3}
    a = run_loop(fmus, 1e-3, 0.4, xd, dxd, act=act, save_at=200)
    np.testing.assert_array_equal(a["e"], a["x"] - a["xd"])
    b = run_loop(fmus, 1e-3, 0.4, xd, dxd, act=act, resume=a["saved"])
    for name in ("v", "ud", "zetaHat"):
        np.testing.assert_array_equal(a[name][200:], b[name], err_msg=name)


def test_filter_state_is_checked(fmus):
    """A blob whose filter state is not one the law reaches is refused by name."""
    from layout import data_of, with_data
    s = Host(fmus[CTRL]).init(x=1.0, xd=0.5)
    s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
    blob = s.blob()
    d = data_of(CTRL, blob)
    d.st.filtered = 2
    assert s.load(reseal(with_data(blob, d))) != 0
    assert "measurement filter" in s.last_error()
    s.free()
