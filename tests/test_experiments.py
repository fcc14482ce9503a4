"""The experiments of docs/model.md §9 as co-simulations of the FMUs: the physics each
one must show (the same claims the report holds them to)."""
import numpy as np
import pytest
from aspifmu import AspiParameters, paper_parameters
from aspifmu.cosim import open_instances
from aspifmu.experiments import (
    Kind,
    Run,
    closed_loop,
    comparison,
    compensation,
    identification,
    loops,
    pi_versus_aspi,
)


@pytest.fixture(scope="module")
def ident(fmus):
    return identification.run(fmus)


def test_identification_from_sensed_cosimulation_data(ident):
    rep = ident.fit
    assert rep.model_error_percent < 2.5            # the paper's bound (eq. 87)
    assert abs(rep.tau / 0.1 - 1) < 0.01            # the actuator's tau is recovered
    d = ident.run("data").result
    # the measurement really went through the sensor: quantised plus noise, not the model
    assert 0.005 < np.std(d["x"] - d["x_model"]) < 0.02
    # the identified model, replayed in the actuator FMU, explains the data as well
    assert np.max(np.abs(d["e_replay"])) < 2.5
    params = ident.identified
    assert isinstance(params, AspiParameters)
    truth = paper_parameters()
    assert np.allclose(params.p, truth.p, rtol=0.25, atol=0.01)
    slope = lambda p: p.p0 + np.dot(p.q, p.c)     # noqa: E731
    assert abs(slope(params) - slope(truth)) < 0.02
    assert ident.holds
    assert open_instances() == 0


def test_loops_are_left_asymmetric_with_the_papers_gaps(fmus):
    res = loops.run(fmus)
    for b0, paper in loops.PAPER_GAP.items():
        peak, where = res.peaks[b0]
        assert where < 0, (b0, where)
        assert abs(peak - paper) <= 0.1 * paper, (b0, peak)
    # bigger excitation, bigger loop
    peaks = [res.peaks[b][0] for b in loops.AMPLITUDES]
    assert peaks == sorted(peaks)
    assert res.holds


def test_open_loop_compensation_exact_and_identified(fmus, ident):
    res = compensation.run(fmus, identification=ident)
    for b1 in compensation.AMPLITUDES:
        assert res.residuals[("exact", b1)] <= 1e-9, b1
        ident_res = res.residuals[("identified", b1)]
        assert 1e-6 < ident_res < 0.03 * b1, (b1, ident_res)   # a small residual loop
    for r in res.runs:
        d = r.result
        assert np.max(np.abs(d["controller.inverseResidual"])) < 1e-9, r.name  # all reachable
        assert np.max(np.abs(d["controller.v"])) <= 6.0
    assert res.holds


def test_closed_loop_keeps_the_funnel_and_the_papers_error(fmus, ident):
    res = closed_loop.run(fmus, identification=ident)
    for key in ("exact", "identified"):
        tr = res.tracking(key)
        assert np.all(tr["inFunnel"]), key
        assert np.all((tr["funnelLow"] < tr["e"]) & (tr["e"] < tr["funnelUp"])), key
        late = tr["time"] >= 40.0
        assert np.max(np.abs(tr["e"][late])) <= 0.45, key
        assert np.max(np.abs(tr["v"])) <= 6.0, key
        # the controller saw exactly the plant's x(t_k) and the reference at t_k
        assert res.timing_mismatch[key] < 1e-12, key
        assert abs(tr["time"][-1] - (45.0 - 1e-3)) < 1e-9
    assert res.holds


def test_closed_loop_under_model_mismatch_and_jacobi(fmus):
    # the actuator's weights 15 % off the controller's model; and the Jacobi master, which
    # delays the command by one step, still keeps the funnel
    for kw in (dict(weight_scale=1.15), dict(weight_scale=0.85), dict(algorithm="jacobi")):
        _, tr = closed_loop.closed_loop(fmus, stop_time=10.0, **kw)
        assert np.all(tr["inFunnel"]), kw
        assert np.max(np.abs(tr["e"][tr["time"] >= 8.0])) <= 0.45, kw


def test_closed_loop_figures_draw_the_smooth_exact_trace_above_the_noisy_one():
    """The identified-model-with-sensor trace is noisy and, drawn last, hid the exact one in
    the current and x-vs-xd figures: the exact model's line must be on top."""
    t = 1e-3 * np.arange(6001)

    def track(noise):
        d = np.zeros(len(t), dtype=[(n, float) for n in ("time", "x", "xd", "e", "funnelLow",
                                                        "funnelUp", "v")])
        d["time"], d["xd"] = t, 5 * np.sin(t)
        d["x"] = d["xd"] + noise * np.sin(977 * t)
        d["e"] = d["x"] - d["xd"]
        d["funnelLow"], d["funnelUp"], d["v"] = -1, 1, 3 * np.sin(t) + noise * np.sin(977 * t)
        return d
    runs = [Run(f"{k}_tracking", k, {"variant": k}, track(n))
            for k, n in (("exact", 0.0), ("identified", 0.3))]
    res = closed_loop.ClosedLoopResult(name="closed_loop", title="", runs=runs,
                                       timing_mismatch={})
    for draw in (closed_loop._draw_current, closed_loop._draw_tracking):
        fig = draw(res, ["exact", "identified"])
        for ax in fig.axes:
            z = {line.get_label().split(",")[-1].split(" (")[0].strip(): line.get_zorder()
                 for line in ax.get_lines() if not line.get_label().startswith("max")}
            exact = [v for k, v in z.items() if k.startswith("exact")]
            ident = [v for k, v in z.items() if k.startswith("identified")]
            assert exact and ident and min(exact) > max(ident), (draw, z)


def test_identification_weight_row_does_not_round_the_worst_error_down(ident):
    """"others within X %" must be an upper bound of the non-traded weights' errors."""
    row = next(c for c in ident.claims if c.what.startswith("14 weights"))
    stated = float(row.this_run.split("within ")[1].split(" %")[0])
    worst = max(e for nm, e in ident.weight_errors.items() if nm not in ("p0", "q1", "q2"))
    assert stated >= 100 * worst, (stated, 100 * worst)


# ------------------------------------------------------------ PI versus ASPI (issue 10)

@pytest.fixture(scope="module")
def comparison_result(fmus, ident):
    return comparison.run(fmus, identification=ident)


def test_identification_fits_pi_and_aspi_to_the_same_data(ident):
    """On the paper's actuator the symmetric PI fit's model error is at least 3 times the
    ASPI fit's, which is below 1 % (a self-consistency check: same structure); the
    hardware 2.5 % is a hardware column value, never held."""
    paper = ident.fits["paper"]
    assert paper.models["pi"].n_shift == 0 and paper.models["linear"].n_play == 0
    assert paper.error("aspi") < 1.0
    assert paper.error("pi") >= 3 * paper.error("aspi")
    assert paper.error("linear") > paper.error("pi")
    row = next(c for c in ident.claims if "PI vs ASPI" in c.what and "paper" in c.what)
    assert row.kind is Kind.PAPER and row.holds and "2.5" not in row.paper
    hardware = [c for c in ident.claims if "2.5" in c.paper]
    assert hardware and all(c.kind is Kind.HARDWARE and c.holds is None for c in hardware)
    # every weight's error, the traded p0, q1, q2 included, with the collinearity note
    assert set(ident.weight_errors) >= {"p0", "q1", "q2", "g1", "g2"}
    table = next(t for t in ident.tables if t.columns[0] == "weight")
    assert {row[0] for row in table.rows} >= {"p0", "q1", "q2"}
    assert any("collinear" in n for n in ident.notes)


def test_identification_covers_the_non_twin_data_set(ident):
    """The data set ships with the package (repo_file finds it in a checkout and in an
    installed package alike): the fit is always there, never skipped."""
    f = ident.fits["nontwin"]
    assert f.dataset.r != tuple(paper_parameters().r)   # the structure follows the data
    assert 0 < f.error("aspi") < f.error("pi") < f.error("linear")
    assert any("non-twin" in c.what and "PI vs ASPI" in c.what for c in ident.claims)


def test_comparison_open_loop_aspi_inverse_beats_pi_and_linear_by_5(comparison_result):
    om = comparison_result.open_loop["paper"]
    refs = {r for (_c, r) in om}
    assert refs == {"sine5", "sine10", "multisine"}
    for ref in refs:
        aspi = om[("aspi", ref)]["u_max"]
        assert om[("pi", ref)]["u_max"] >= 5 * aspi, ref
        assert om[("linear", ref)]["u_max"] >= 5 * aspi, ref
        # the exact inverse: u = u_d, and x is exactly the reference through the plant's
        # own dynamics (which checks the pairing of x with G_tau[x_d] sample by sample)
        assert om[("exact", ref)]["u_max"] < 1e-9 and om[("exact", ref)]["x_max"] < 1e-9
        assert om[("pi", ref)]["x_max"] >= 5 * om[("aspi", ref)]["x_max"], ref
    claim = next(c for c in comparison_result.claims if c.what.startswith("open loop on u")
                 and "paper" in c.what)
    assert claim.kind is Kind.PAPER and claim.holds


def test_comparison_closed_loop_rows_report_resets_and_funnel_exits(comparison_result):
    for name, cm in comparison_result.closed_loop.items():
        assert set(cm) == {"linear", "pi", "aspi", "exact", "aspi_fixed"}, name
        for key, m in cm.items():
            assert m["max"] >= m["rms"] > 0 and isinstance(m["resets"], int), (name, key)
            assert (m["first_exit"] is None) == (m["resets"] == 0), (name, key)
    cm = comparison_result.closed_loop["paper"]
    for key in ("linear", "pi", "aspi", "exact"):
        assert cm[key]["first_exit"] is None and cm[key]["max"] < 0.45, key
    # adaptation off: the inverse alone does not hold the funnel
    assert cm["aspi_fixed"]["first_exit"] is not None and cm["aspi_fixed"]["max"] > 1.0
    # the adaptive loop masks the compensator: open-loop ratio >> closed-loop ratio
    om = comparison_result.open_loop["paper"]
    assert (cm["linear"]["max"] / cm["aspi"]["max"]
            < 0.1 * om[("linear", "sine5")]["u_max"] / om[("aspi", "sine5")]["u_max"])
    assert any("masks most of the compensator's quality" in n for n in comparison_result.notes)
    labels = {row[0] for t in comparison_result.tables for row in t.rows}
    assert labels >= {"none (linear gain)", "PI inverse", "ASPI inverse", "exact inverse",
                      "ASPI inverse, adaptation off"}
    assert {f.name for f in comparison_result.figures} == {
        "comparison_open_loop_u", "comparison_open_loop_x", "comparison_closed_loop"}


def test_fig2_from_table1_pi_symmetric_aspi_left_asymmetric():
    res = pi_versus_aspi.run()
    (_g_pi, v_pi), (_g_aspi, v_aspi) = res.peaks["pi"], res.peaks["aspi"]
    assert abs(v_pi) <= 0.05 and v_aspi < -0.05
    assert res.holds and res.claims[0].paper_figure == "Fig. 2"
    assert [f.name for f in res.figures] == ["pi_versus_aspi"]
    # PI model: central symmetry of the outer loop, gap(v) = gap(-v)
    g = res.run("gaps").result
    assert np.allclose(g["gap_pi"], g["gap_pi"][::-1], atol=1e-9)
