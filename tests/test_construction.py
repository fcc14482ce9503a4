"""The construction experiment (paper Figs 3, 4 and 12): shift operators, the identified
model taken apart, the inverse compensator; and the README's row, which is this run's."""
from pathlib import Path

import numpy as np
import pytest
from aspifmu.experiments import construction

README = (Path(__file__).resolve().parents[1] / "README.md").read_text(encoding="utf-8")


@pytest.fixture(scope="module")
def result(fmus):
    return construction.run(fmus)


def test_every_claim_holds(result):
    assert result.holds and len(result.claims) == 6
    assert {f.name for f in result.figures} == {"construction_shift", "construction_parts",
                                               "construction_inverse"}


def test_a_shift_operator_is_max_of_cv_and_the_held_input():
    """Psi_c on a rise from 0 follows max(c v, min(v, w)) with w the last output: c v for
    c > 1 and v > 0, the input itself for c < 1 (the operator's definition)."""
    for c in construction.SLOPES:
        _t, v, y = construction.shift_loop(c)
        w, expect = 0.0, []
        for x in v:
            w = max(c * x, min(x, w))
            expect.append(w)
        np.testing.assert_allclose(y, expect, rtol=0, atol=1e-12)


def test_parts_add_up_to_the_model():
    _t, _v, p, h, u = construction.parts()
    np.testing.assert_allclose(p + h, u, rtol=0, atol=1e-12)


def test_readme_row_is_this_run(result):
    left, right = result.peaks["shift c=2"], result.peaks["shift c=0.5"]
    assert f"peaks at v = {left[1]:.0f} and +{right[1]:.0f} A".replace("-", "−") in README
    assert f"the ASPI gap's peak at v = {result.peaks['ASPI model'][1]:.2f} A".replace("-", "−") in README
    # the rounding-level rows: their claims hold (test_every_claim_holds) at the README's bound
    assert construction.EVEN == construction.EXACT == 1e-9
    assert "gap even to rounding (< 1e-9 µm)" in README and "u = u_d to rounding (< 1e-9 µm)" in README
