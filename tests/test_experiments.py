"""The experiments of MODEL.md section 9 as co-simulations of the FMUs: the physics each
one must show (the same claims the report holds them to)."""
import numpy as np
import pytest

from aspifmu import AspiParameters, paper_parameters
from aspifmu.cosim import open_instances
from aspifmu.experiments import Run, closed_loop, compensation, identification, loops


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
    res = compensation.run(fmus, identified=ident.identified)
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
    res = closed_loop.run(fmus, identified=ident.identified)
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
