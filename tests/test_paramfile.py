"""The parameter file (aspifmu.paramfile.ActuatorParameters), the structure rule
(aspifmu.structure) and the fit from measurements (aspifmu.from_data)."""
import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from aspifmu import paper_parameters, start_values
from aspifmu.csvio import read_measurements
from aspifmu.from_data import fit_actuator, fit_csv
from aspifmu.paramfile import ActuatorParameters, monotone_limit, nice_step
from aspifmu.structure import LEFT_SLOPES, RIGHT_SLOPES, structure_for_range

DATA = Path(__file__).resolve().parent.parent / "examples" / "data"


@pytest.fixture(scope="module")
def fitted():
    return fit_csv(DATA / "nontwin.csv")


def test_structure_rule_spaces_thresholds_in_half_the_span():
    s = structure_for_range(-1.0, 3.0, n_play=3)
    np.testing.assert_allclose(s.r, [0.5, 1.0, 1.5])  # half span 2 A, i/4 of it
    assert s.c == LEFT_SLOPES and s.rule == "range"
    assert structure_for_range(0.0, 10.0).c == RIGHT_SLOPES  # never below 0: right shifts
    with pytest.raises(ValueError, match="current that moves"):
        structure_for_range(1.0, 1.0)


def test_monotone_limit_of_the_paper_model():
    """docs/model.md §2: slope p0 + sum q c - 2 g1 v vanishes at about 6.41 A."""
    p = paper_parameters()
    v = monotone_limit(p)
    assert v == pytest.approx((0.0284 + 0.0567 * 1.1 + 0.0391 * 1.2 + 0.2777 * 1.8) / (2 * 0.0497))
    assert 6.40 < v < 6.42
    assert monotone_limit(p.replace(g1=0.0)) == np.inf


def test_nice_step():
    assert [nice_step(x) for x in (2.5e-4, 5e-3, 1e-3, 9.99e-5, 0.3)] == [2e-4, 5e-3, 1e-3, 5e-5, 0.2]


def test_fit_records_everything_both_fmus_need(fitted):
    params, rep = fitted
    assert params.tau == rep.tau and 4e-3 < params.tau < 7e-3  # the truth: 5 ms
    assert params.sample_time == pytest.approx(5e-4)
    data = read_measurements(DATA / "nontwin.csv")
    assert params.current_range == (data.v.min(), data.v.max())
    assert params.structure["rule"] == "range" and params.structure["n_play"] == 8
    np.testing.assert_allclose(params.aspi.r, structure_for_range(*params.current_range).r)
    assert params.fit["model_error_percent"] == rep.model_error_percent < 2.5
    assert params.fit["warnings"] == [] and params.source == "nontwin.csv"
    plant = params.plant_start_values()
    assert plant == {**start_values(params.aspi), "tau": params.tau}
    ctrl = params.controller_start_values()
    assert ctrl["tauModel"] == params.tau
    assert (ctrl["vMin"], ctrl["vMax"]) == params.current_limits()
    lo, hi = params.current_limits()
    assert params.current_range[0] <= lo < hi <= params.current_range[1]
    assert hi <= 0.95 * monotone_limit(params.aspi)
    assert params.default_step() <= params.tau / 20


def test_parameter_file_round_trips(fitted, tmp_path):
    params, _ = fitted
    path = tmp_path / "params.json"
    params.save(path)
    assert ActuatorParameters.load(path) == params
    assert json.loads(path.read_text())["format"] == "aspifmu.ActuatorParameters"


@pytest.mark.parametrize("change, field", [
    ({"taux": 1.0}, "taux"),
    ({"tau": -1.0}, "tau"),
    ({"tau": "fast"}, "tau"),
    ({"sample_time": 0.0}, "sample_time"),
    ({"current_range": [2.0, 1.0]}, "current_range"),
    ({"current_range": [1.0]}, "current_range"),
    ({"structure": {"n_play": 3}}, "structure.n_play"),
    ({"structure": {"plays": 8}}, "structure.plays"),
    ({"fit": {"model_error_percent": "small"}}, "fit.model_error_percent"),
    ({"fit": {"remark": 1}}, "fit.remark"),
    ({"version": 2}, "version"),
    ({"format": "aspifmu.AspiParameters"}, "format"),
    ({"source": 3}, "source"),
])
def test_loading_validates_every_field_by_name(fitted, change, field):
    data = fitted[0].to_dict()
    data.update(change)
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        ActuatorParameters.from_dict(data)


def test_bad_aspi_field_is_named_with_its_path(fitted):
    data = fitted[0].to_dict()
    data["aspi"]["p0"] = -1.0
    with pytest.raises(ValueError, match=r"^aspi\..*p0"):
        ActuatorParameters.from_dict(data)
    del data["aspi"]["p0"]
    with pytest.raises(ValueError, match=r"^aspi\.p0: missing"):
        ActuatorParameters.from_dict(data)


def test_thresholds_follow_the_data_when_currents_are_scaled(fitted):
    """The ASPI model commutes with scaling the current by s when r -> s r, p -> p / s,
    q -> q / s, g1 -> g1 / s^2: the rule's thresholds scale with the data, so the fit on
    3 v is the same actuator in other current units."""
    data = read_measurements(DATA / "nontwin.csv")
    params, rep = fitted
    scaled, rep3 = fit_actuator(dataclasses.replace(data, v=3.0 * data.v))
    np.testing.assert_allclose(scaled.aspi.r, 3.0 * params.aspi.r, rtol=1e-12)
    np.testing.assert_allclose(scaled.aspi.p, params.aspi.p / 3.0, rtol=1e-5, atol=1e-9)
    np.testing.assert_allclose(scaled.aspi.q, params.aspi.q / 3.0, rtol=1e-5, atol=1e-9)
    assert scaled.aspi.g1 == pytest.approx(params.aspi.g1 / 9.0, rel=1e-5)
    assert scaled.tau == pytest.approx(params.tau, rel=1e-6)
    assert rep3.model_error_percent == pytest.approx(rep.model_error_percent, rel=1e-6)
    assert scaled.current_limits() == pytest.approx(tuple(3 * v for v in params.current_limits()))


def test_given_thresholds_are_used_and_recorded(fitted):
    data = read_measurements(DATA / "nontwin.csv")
    paper = paper_parameters()
    params, _ = fit_actuator(data, r=paper.r, c=paper.c, quasi_static=True)
    np.testing.assert_array_equal(params.aspi.r, paper.r)
    assert params.structure["rule"] == "given" and params.tau is None
    assert params.sample_time is None
    assert "tauModel" not in params.controller_start_values()
