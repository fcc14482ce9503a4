"""The baseline experiment (experiments/baseline.py): mode 1 against mode 2, its chatter
measure, the Preisach actuator it uses, and the README's section, which must be what the
experiment measures."""
from pathlib import Path

import numpy as np
import pytest
from aspifmu.experiments import baseline, preisach

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.fixture(scope="module")
def result(fmus):
    return baseline.run(fmus)


def test_chatter_reads_oscillation_not_noise_or_tracking():
    """A period-2 oscillation reads ~1; differenced white noise, smooth tracking and a
    decaying start-up ~0 (a sign-change count would read ~2/3 for the noise)."""
    t = 1e-3 * np.arange(20000)
    rng = np.random.default_rng(3)
    smooth = 3 * np.sin(t)
    assert baseline.chatter(smooth + 0.05 * (-1.0) ** np.arange(len(t)), t) > 0.95
    noisy = smooth + 0.05 * rng.standard_normal(len(t))
    assert baseline.chatter(noisy, t) < 0.05
    dv = np.diff(noisy)
    assert np.mean(dv[1:] * dv[:-1] < 0) > 0.6  # what a sign count would call chatter
    assert baseline.chatter(smooth, t) < 1e-6
    assert baseline.chatter(np.zeros_like(t), t) == 0.0


def test_winner_rule():
    assert baseline.winner(1.0, 0.5) == 2 and baseline.winner(0.5, 1.0) == 1
    assert baseline.winner(1.0, 0.9) == 0 and baseline.winner(1e-6, 1e-9, floor=1e-4) == 0


def test_preisach_plant_is_left_asymmetric_with_wiping_out_memory():
    """The Preisach plant: its outer loop's gap peaks at a negative current (left-asymmetric,
    as the paper's actuator), and returning to an earlier extremum wipes out the minor loop
    inside it (the Preisach model's memory; the output repeats)."""
    p = preisach.PreisachActuator()
    v = np.concatenate([np.linspace(0, 6, 601), np.linspace(6, -6, 1201), np.linspace(-6, 6, 1201)])
    u = p.series(v)
    down, up = u[601:1802][::-1], u[1802:]
    grid = np.linspace(-6, 6, 1201)
    gap = down - up
    assert grid[np.argmax(gap)] < -0.3 and gap.max() > 1.0
    q = preisach.PreisachActuator()
    a = q.series(np.linspace(0, 4, 401))[-1]
    q.series(np.concatenate([np.linspace(4, 1, 301), np.linspace(1, 3, 201)]))
    b = q.output(4.0)
    assert a == pytest.approx(b, abs=1e-12)


def test_identified_model_of_the_preisach_plant_is_not_exact():
    """The ASPI fit cannot reproduce the other family: a model error of several percent
    (the paper's actuator, fitted with its own structure, is fitted to ~0.5 %)."""
    _model, report = preisach.identified_model()
    assert report.model_error_percent > 3.0


@pytest.mark.slow
def test_claims_hold_and_the_rows_are_complete(result):
    assert result.holds
    assert {r.parameters["case"] for r in result.runs} == {c.name for c in baseline.CASES}
    assert len(result.tables[0].rows) == 2 * len(baseline.CASES)
    for case in baseline.CASES:
        for mode in (1, 2):
            v = result.values[case.name][mode]
            assert 0.0 <= v["chatter"] <= 1.0 and v["dv_rms"] > 0 and v["resets"] >= 0
            assert 0.0 <= v["chatter_fmu"] <= 1.0
            if case.name in ("ideal", "steps") or case.name.startswith("tau"):
                assert v["late_e"] == pytest.approx(v["late_true"], abs=1e-12)  # ideal sensor


@pytest.mark.slow
def test_readme_section_is_what_the_experiment_measures(result):
    """The README's table and verdicts are this run's, and the prose after them follows
    from it: the baseline's late error is smaller or even in every case, the adaptive loop
    (with its measurement filter, issue 18) moves the current less under noise, the baseline
    in saturation."""
    text = README.read_text(encoding="utf-8")
    assert baseline.readme_table(result) in text
    for note in result.notes:
        assert note in text
    wins = result.wins("late_true", baseline.EVEN_BELOW)
    assert wins[1] == ()
    quiet = result.wins("dv_rms")
    assert {"noise0.01", "noise0.05"} <= set(quiet[1]) and "saturation" in quiet[2]
