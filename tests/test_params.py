"""AspiParameters: validation naming the field, JSON round trip, FMU start values."""
import dataclasses
import json

import aspifmu
import numpy as np
import pytest
from aspifmu import AspiParameters, paper_parameters, start_values
from aspifmu.params import MAX_PLAY, MAX_SHIFT

PAPER_R = [0.1000, 1.2726, 1.5657, 1.8589, 2.1520, 2.7383, 3.0314, 3.6177]
PAPER_P = [0.8593, 0.1166, 0.1348, 0.2873, 0.1529, 0.1704, 0.0348, 0.3617]


def test_paper_parameters_are_model_md_section_2():
    prm = paper_parameters()
    assert prm.p0 == 0.0284
    np.testing.assert_array_equal(prm.r, PAPER_R)
    np.testing.assert_array_equal(prm.p, PAPER_P)
    np.testing.assert_array_equal(prm.c, [1.1, 1.2, 1.8])
    np.testing.assert_array_equal(prm.q, [0.0567, 0.0391, 0.2777])
    assert (prm.g1, prm.g2, prm.R1) == (0.0497, 0.6205, 100.0)
    assert prm.n_play == 8 and prm.n_shift == 3
    for name in ("p", "r", "q", "c"):
        assert getattr(prm, name).dtype == np.float64


def test_arrays_are_read_only_copies():
    r = np.array(PAPER_R)
    prm = AspiParameters(p0=0.0284, p=PAPER_P, r=r, q=[0.1], c=[1.2])
    r[0] = -5.0  # the caller's array is not shared
    assert prm.r[0] == 0.1
    with pytest.raises(ValueError):
        prm.r[0] = -1.0  # read-only: a validated model stays valid


def _paper_with(**changes):
    return dataclasses.replace(paper_parameters(), **changes)


@pytest.mark.parametrize("changes, field", [
    (dict(r=[0.1, 1.2726, 1.0, 1.8589, 2.1520, 2.7383, 3.0314, 3.6177]), "r[3]"),  # unsorted
    (dict(r=[-0.1, 1.2726, 1.5657, 1.8589, 2.1520, 2.7383, 3.0314, 3.6177]), "r[1]"),  # negative
    (dict(p=[0.8593, 0.1166, -0.1348, 0.2873, 0.1529, 0.1704, 0.0348, 0.3617]), "p[3]"),
    (dict(q=[0.0567, -0.0391, 0.2777]), "q[2]"),
    (dict(p0=0.0), "p0"),
    (dict(p0=-1.0), "p0"),
    (dict(c=[1.1, 0.0, 1.8]), "c[2]"),
    (dict(c=[1.1, 1.2, -1.8]), "c[3]"),
    (dict(g1=-0.1), "g1"),
    (dict(g2=-0.1), "g2"),
    (dict(R1=0.0), "R1"),
    (dict(p0=float("nan")), "p0"),
    (dict(g2=float("inf")), "g2"),
    (dict(p=[0.8593, 0.1166, 0.1348, np.nan, 0.1529, 0.1704, 0.0348, 0.3617]), "p[4]"),
    (dict(r=[0.1, 1.2726, 1.5657, 1.8589, 2.1520, 2.7383, 3.0314, np.inf]), "r[8]"),
    (dict(c=[1.1, np.nan, 1.8]), "c[2]"),
    (dict(r=PAPER_R[:7]), "r"),            # lengths differ
    (dict(c=[1.1, 1.2]), "c"),
    (dict(p=np.ones(MAX_PLAY + 1), r=np.arange(MAX_PLAY + 1.0)), "p"),  # too many plays
    (dict(q=np.ones(MAX_SHIFT + 1), c=np.ones(MAX_SHIFT + 1)), "q"),    # too many shifts
    (dict(p=[[1.0, 2.0]], r=[[0.0, 1.0]]), "p"),
    (dict(g1="a lot"), "g1"),
    (dict(p=np.array(PAPER_P) + 1e-3j), "p"),   # complex: not silently truncated to its real part
    (dict(c=[1.1, 1.2, 1.8j]), "c"),
    (dict(r=None), "r"),                        # not a sequence
    (dict(q={"a": 1.0}), "q"),
])
def test_bad_parameters_raise_value_error_naming_the_field(changes, field):
    with pytest.raises(ValueError) as info:
        _paper_with(**changes)
    message = str(info.value)
    # the field is named as a word of its own (r[3], not r[13]; "p0" is not "p")
    assert (f" {field} " in f" {message} ".replace(":", " ")), message


def test_capacity_is_usable():
    prm = AspiParameters(p0=1.0, p=np.full(MAX_PLAY, 0.1), r=np.linspace(0, 3, MAX_PLAY),
                         q=np.full(MAX_SHIFT, 0.01), c=np.linspace(0.5, 2.0, MAX_SHIFT))
    assert prm.n_play == MAX_PLAY == 16 and prm.n_shift == MAX_SHIFT == 8


def test_no_shifts_and_no_plays_are_valid():
    prm = AspiParameters(p0=2.0, p=[], r=[])
    assert prm.n_play == 0 and prm.n_shift == 0
    np.testing.assert_allclose(aspifmu.hysteresis(prm, [1.0, -2.0]), [2.0, -4.0])


def test_json_round_trip(tmp_path):
    prm = paper_parameters()
    again = AspiParameters.from_json(prm.to_json())
    assert again == prm
    path = tmp_path / "params.json"
    prm.save(path)
    assert AspiParameters.load(path) == prm
    data = json.loads(path.read_text())
    assert data["format"] == "aspifmu.AspiParameters" and data["p0"] == 0.0284
    assert data["r"] == PAPER_R


def test_json_errors_name_the_problem():
    prm = paper_parameters()
    data = json.loads(prm.to_json())
    data["r"][2] = -1.0
    with pytest.raises(ValueError, match=r"r\[3\]"):
        AspiParameters.from_json(json.dumps(data))
    del data["p0"]
    with pytest.raises(ValueError, match="p0"):
        AspiParameters.from_json(json.dumps(data))
    with pytest.raises(ValueError, match="not valid JSON"):
        AspiParameters.from_json("{nope")
    with pytest.raises(ValueError, match="unknown parameter field"):
        AspiParameters.from_json(json.dumps({"p0": 1, "p": [], "r": [], "tau": 0.1}))


def test_equality_and_replace():
    a, b = paper_parameters(), paper_parameters()
    assert a == b
    c = a.replace(g2=0.5)
    assert c != a and c.g2 == 0.5 and a.g2 == 0.6205
    with pytest.raises(ValueError, match="g2"):
        a.replace(g2=-0.5)


def test_start_values_cover_both_fmus_variables():
    prm = paper_parameters()
    sv = start_values(prm)
    assert sv["p0"] == 0.0284 and sv["nPlay"] == 8 and sv["nShift"] == 3
    assert [sv[f"r[{i}]"] for i in range(1, 9)] == PAPER_R
    assert [sv[f"p[{i}]"] for i in range(1, 9)] == PAPER_P
    assert [sv[f"c[{j}]"] for j in range(1, 4)] == [1.1, 1.2, 1.8]
    assert [sv[f"q[{j}]"] for j in range(1, 4)] == [0.0567, 0.0391, 0.2777]
    assert (sv["g1"], sv["g2"], sv["R1"]) == (0.0497, 0.6205, 100.0)
    assert "p[9]" not in sv and "q[4]" not in sv and "tau" not in sv
    assert isinstance(sv["nPlay"], int) and isinstance(sv["p[1]"], float)
    assert all(type(x) in (int, float) for x in sv.values())
    # round trip through the names
    back = AspiParameters(p0=sv["p0"], p=[sv[f"p[{i}]"] for i in range(1, sv["nPlay"] + 1)],
                          r=[sv[f"r[{i}]"] for i in range(1, sv["nPlay"] + 1)],
                          q=[sv[f"q[{j}]"] for j in range(1, sv["nShift"] + 1)],
                          c=[sv[f"c[{j}]"] for j in range(1, sv["nShift"] + 1)],
                          g1=sv["g1"], g2=sv["g2"], R1=sv["R1"])
    assert back == prm


def test_start_values_rejects_non_parameters():
    with pytest.raises(ValueError, match="AspiParameters"):
        start_values({"p0": 1.0})
