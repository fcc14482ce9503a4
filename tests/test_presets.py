"""Presets (aspifmu.presets) and reference signals (aspifmu.reference)."""
import inspect
import json

import numpy as np
import pytest
from aspifmu import presets
from aspifmu.experiments import closed_loop
from aspifmu.reference import Sine, Steps, reference_from_dict


def test_shipped_presets_are_listed_and_load_by_name():
    assert presets.names() == ("fast", "paper")
    paper, fast = presets.load("paper"), presets.load("fast")
    assert (paper.plant["tau"], paper.controller["tauModel"], paper.step) == (0.1, 0.1, 1e-3)
    assert (fast.plant["tau"], fast.controller["tauModel"], fast.step) == (1e-3, 1e-3, 1e-4)
    for p in (paper, fast):
        assert p.reference == Sine(amplitude=5.0, omega=1.0)
        assert p.algorithm == "gauss-seidel" and p.controller["mode"] == 1
        assert p.plant["x0"] == 1.8
        with pytest.raises(TypeError):
            p.plant["tau"] = 1.0  # read-only


def test_paper_preset_is_the_closed_loop_experiment():
    """'paper' names the same run as experiments.closed_loop's defaults."""
    p = presets.load("paper")
    defaults = {k: v.default for k, v in inspect.signature(closed_loop.closed_loop).parameters.items()}
    assert p.plant["tau"] == defaults["tau"] and p.plant["x0"] == defaults["x0"]
    assert p.step == defaults["step"] and p.stop_time == defaults["stop_time"]
    assert p.algorithm == defaults["algorithm"] and p.controller["mode"] == defaults["mode"]
    assert p.reference == Sine(defaults["amplitude"], 1.0)


def test_preset_round_trips_and_loads_from_a_path(tmp_path):
    fast = presets.load("fast")
    path = tmp_path / "mine.json"
    path.write_text(json.dumps(fast.to_dict()))
    assert presets.load(path) == fast
    assert presets.load(str(path)) == fast


@pytest.mark.parametrize("change, field", [
    ({"stepsize": 1e-3}, "stepsize"),
    ({"step": -1.0}, "step"),
    ({"step": 100.0}, "step"),
    ({"stop_time": "long"}, "stop_time"),
    ({"algorithm": "newton"}, "algorithm"),
    ({"version": 7}, "version"),
    ({"plant": {"tau": "fast"}}, "plant.tau"),
    ({"controller": {"k1": float("nan")}}, "controller.k1"),
    ({"reference": {"kind": "square"}}, "reference.kind"),
    ({"reference": {"kind": "sine", "amplitud": 5}}, "reference.amplitud"),
])
def test_bad_preset_fields_are_named(change, field):
    data = presets.load("paper").to_dict()
    data.update(change)
    with pytest.raises(ValueError, match=field.replace(".", r"\.")):
        presets.from_dict(data)


def test_unknown_preset_name_lists_the_shipped_ones():
    with pytest.raises(ValueError, match="shipped: fast, paper"):
        presets.load("slow")


def test_steps_reference():
    ref = Steps(times=(5, 10, 15, 20), levels=(3, -3, 3, -3))
    t = np.array([0.0, 4.999, 5.0, 9.999, 10.0, 15.0, 20.0, 24.9])
    np.testing.assert_array_equal(ref.xd(t), [0, 0, 3, 3, -3, 3, -3, -3])
    np.testing.assert_array_equal(ref.dxd(t), np.zeros(t.size))
    assert reference_from_dict(ref.to_dict()) == ref
    with pytest.raises(ValueError, match="reference.levels"):
        Steps(times=(1, 2), levels=(1,))
    with pytest.raises(ValueError, match="reference.times"):
        Steps(times=(2, 1), levels=(1, 2))


def test_sine_reference_matches_the_paper_formula():
    t = np.linspace(0, 10, 101)
    ref = Sine(5.0, 1.0)
    np.testing.assert_array_equal(ref.xd(t), 5.0 * np.sin(t))
    np.testing.assert_array_equal(ref.dxd(t), 5.0 * np.cos(t))
