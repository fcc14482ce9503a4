"""Sweep specifications, run ids, metrics and the results folder (no cluster needed)."""

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from aspifmu.sweep import FACTORS, Spec, load_spec, metrics, plan, run_id
from aspifmu.sweep.store import Store
from aspifmu.sweep.tasks import run_one

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"


def test_the_issue_example_is_200_runs_in_grid_order():
    spec = load_spec(EXAMPLES / "mismatch_map.toml")
    runs = spec.runs()
    assert len(spec) == len(runs) == 200
    assert runs[0].factors == {"weight_scale": 0.7, "noise_std": 0.0, "noise_seed": 1}
    assert runs[1].factors["noise_seed"] == 2          # the last factor varies fastest
    assert runs[10].factors["noise_std"] == 0.01
    assert runs[-1].factors == {"weight_scale": 1.3, "noise_std": 0.05, "noise_seed": 10}
    c = runs[-1].config
    assert c["stop_time"] == 10.0 and c["step"] == 1e-3
    assert c["plant"]["noiseStd"] == 0.05 and c["plant"]["seed"] == 10
    # weight_scale scales the actuator's weights against the controller's model
    assert c["plant"]["model"]["p0"] == pytest.approx(1.3 * c["controller"]["model"]["p0"])
    assert c["plant"]["model"]["p"] == pytest.approx(
        [1.3 * w for w in c["controller"]["model"]["p"]])
    assert c["reference"] == {"amplitude": 5.0, "frequency": 1 / (2 * math.pi)}


def test_every_factor_is_documented_with_its_variable():
    doc = (ROOT / "docs" / "sweeps.md").read_text()
    for f in FACTORS.values():
        assert f"`{f.name}`" in doc, f.name
        assert f.variables.split()[-1] in doc, f.name


def test_random_draws_follow_the_sampling_seed():
    def spec(seed):
        return Spec(base={"stop_time": 1.0}, factors={"weight_scale": [0.9, 1.1]},
                    random={"noise_std": {"uniform": [0.0, 0.05]},
                            "noise_seed": {"integers": [1, 1000]},
                            "tau": {"loguniform": [1e-3, 0.1]},
                            "model_structure": {"choice": ["aspi", "pi"]}},
                    sampling={"seed": seed, "draws": 6})
    a, b, c = spec(1).runs(), spec(1).runs(), spec(2).runs()
    assert len(a) == 12
    assert [r.factors for r in a] == [r.factors for r in b]
    assert [r.factors for r in a] != [r.factors for r in c]
    # each grid point sees the same draws
    assert [r.factors["noise_std"] for r in a[:6]] == [r.factors["noise_std"] for r in a[6:]]
    for r in a:
        assert 0.0 <= r.factors["noise_std"] <= 0.05
        assert 1e-3 <= r.factors["tau"] <= 0.1 and r.config["plant"]["tau"] == r.factors["tau"]
        assert isinstance(r.factors["noise_seed"], int)
        if r.factors["model_structure"] == "pi":
            assert r.config["controller"]["model"]["q"] == []
            assert r.config["plant"]["model"]["q"] != []
    with pytest.raises(ValueError, match=r"\[sampling\] seed"):
        Spec(random={"tau": {"uniform": [0.01, 0.1]}}, sampling={"draws": 3})


def test_tau_model_can_follow_tau():
    spec = Spec(base={"tau_model": "tau"}, factors={"tau": [0.1, 0.01]})
    assert [r.config["controller"]["tauModel"] for r in spec.runs()] == [0.1, 0.01]


@pytest.mark.parametrize("kwargs, message", [
    (dict(factors={"weight_scal": [1.0]}), "unknown factor 'weight_scal'.*weight_scale"),
    (dict(factors={"noise_seed": [1.5]}), "noise_seed = 1.5: expected an integer"),
    (dict(factors={"tau": []}), r"\[factors\] tau: expected a non-empty list"),
    (dict(factors={"tau": [0.1]}, plot={"x": "noise_std"}), r"\[plot\] x = 'noise_std'"),
    (dict(base={"preset": "slow"}), "no such preset"),
])
def test_bad_specs_name_what_to_fix(kwargs, message):
    with pytest.raises(ValueError, match=message):
        Spec(**kwargs).runs()


def test_bad_toml_names_the_file(tmp_path):
    path = tmp_path / "s.toml"
    path.write_text("[base]\npreset = \n")
    with pytest.raises(ValueError, match="s.toml: not valid TOML"):
        load_spec(path)
    path.write_text("[bsae]\npreset = 'paper'\n")
    with pytest.raises(ValueError, match=r"unknown table \[bsae\]"):
        load_spec(path)


def test_run_ids_hash_the_configuration_and_the_fmus(fmus):
    spec = Spec(base={"stop_time": 1.0}, factors={"noise_seed": [1, 2]})
    runs, ids, manifest = plan(spec, fmus)
    assert len(set(ids)) == 2
    assert plan(spec, fmus)[1] == ids                       # deterministic
    other = copy.deepcopy(manifest["fmus"])
    other["AspiController"]["guid"] = "{another}"
    assert run_id(runs[0].config, other) != ids[0]
    with pytest.raises(ValueError, match="runs 0 and 1 have the same configuration"):
        plan(Spec(factors={"noise_seed": [3, 3]}), fmus)


def test_a_missing_fmu_variable_refuses_the_spec(fmus):
    from fmpy import read_model_description
    names = {v.name for v in read_model_description(str(fmus["AspiController"])).modelVariables}
    if "tauModel" in names:
        pytest.skip("this controller has tauModel")
    with pytest.raises(ValueError, match="no variable tauModel"):
        plan(Spec(factors={"tau_model": [0.1]}), fmus)


def test_resume_refuses_a_changed_spec_or_fmus(fmus, tmp_path):
    spec = Spec(base={"stop_time": 1.0}, factors={"noise_seed": [1, 2]})
    _, _, manifest = plan(spec, fmus)
    out = tmp_path / "out"
    store = Store.open(out, manifest, resume=False)
    store.write([{"run_id": "a", "index": 0, "noise_seed": 1, "error": "x"}])
    with pytest.raises(ValueError, match="already holds a sweep; add --resume"):
        Store.open(out, manifest, resume=False)
    assert Store.open(out, manifest, resume=True).done() == {"a"}
    _, _, changed = plan(Spec(base={"stop_time": 1.0}, factors={"noise_seed": [1, 3]}), fmus)
    with pytest.raises(ValueError, match=r"the spec changed.*\[factors\] differ"):
        Store.open(out, changed, resume=True)
    moved = copy.deepcopy(manifest)
    moved["fmus"]["AspiActuator"]["sha256"] = "0" * 64
    with pytest.raises(ValueError, match="the FMUs changed.*AspiActuator"):
        Store.open(out, moved, resume=True)
    # a part file being written when the client died is never read
    (out / "rows" / ".part-000009-dead.parquet.1234.tmp").write_bytes(b"half a file")
    assert Store.open(out, manifest, resume=True).done() == {"a"}
    assert not list((out / "rows").glob(".*.tmp"))


def _track(v, e, low=-1.0, up=1.0, h=1e-3):
    n = len(v)
    return {"time": h * np.arange(n), "e": np.asarray(e, float), "v": np.asarray(v, float),
            "funnelLow": np.full(n, low), "funnelUp": np.full(n, up),
            "inFunnel": np.ones(n, bool)}


def test_metrics_of_known_tracks():
    config = {"step": 1e-3, "stop_time": 10.0, "controller": {"vMin": -6.0, "vMax": 6.0}}
    n = 10_000
    t = 1e-3 * np.arange(n)
    e = np.where(t >= 5.0, 0.5 * np.sin(2 * np.pi * t), 3.0 * (t < 1))
    alternating = np.where(np.arange(n) % 2 == 0, 1.0, 6.0)
    m = metrics(_track(alternating, e, low=-4, up=4), config)
    assert m["dv_sign_changes"] == 1.0                 # a period-2 limit cycle
    assert m["chatter"] >= 0.99 and m["dv_rms"] == pytest.approx(5.0)  # the C monitor over v
    assert m["e_late_max"] == pytest.approx(0.5, rel=1e-6)
    assert m["e_late_rms"] == pytest.approx(0.5 / math.sqrt(2), rel=1e-3)
    assert m["max_abs_v"] == 6.0 and m["saturated_fraction"] == 0.5
    assert m["funnel_held"] and m["funnel_resets"] == 0
    smooth = metrics(_track(np.sin(t), e, low=-4, up=4), config)
    assert smooth["dv_sign_changes"] < 0.001 and smooth["saturated_fraction"] == 0.0
    # dv = 1e-3 cos t: its rms over the last 512 steps is below 1e-3, near it at the peaks
    assert smooth["chatter"] < 0.001 and 0.8e-3 < smooth["dv_rms"] <= 1e-3
    noise = metrics(_track(np.random.default_rng(1).normal(0, 0.1, n), e, low=-4, up=4), config)
    assert noise["dv_sign_changes"] > 0.6 and noise["chatter"] < 0.3  # noise is not chatter
    # without a funnelResets output: each entry into the edge or outside counts once
    left = metrics(_track(np.sin(t), e), config)        # e = 3 > funnelUp for t < 1 s
    assert left["funnel_resets"] == 0  # it starts outside and enters: no exit
    track = _track(np.sin(t), np.where((t > 2) & (t < 3) | (t > 4) & (t < 4.5), 2.0, 0.0))
    track["inFunnel"][2001:] = False
    m = metrics(track, config)
    assert m["funnel_resets"] == 2 and not m["funnel_held"]
    track["funnelResets"] = np.full(n, 3, np.int32)
    assert metrics(track, config)["funnel_resets"] == 3  # the FMU's count when it has one


def test_a_refused_parameter_is_a_row_with_its_error(fmus):
    run = Spec(base={"stop_time": 0.1}, factors={"v_max": [-7.0]}).runs()[0]
    row, blob = run_one(run.config, {k: str(v) for k, v in fmus.items()})
    assert blob is None and row["funnel_held"] is None and math.isnan(row["e_late_max"])
    assert "vMax" in row["error"] and "fmi2Error" in row["error"]


def test_factor_and_metric_columns_never_clash():
    from aspifmu.sweep import METRICS
    assert not set(FACTORS) & (set(METRICS) | {"run_id", "index"})


def test_the_cli_reports_a_bad_spec_in_one_line(tmp_path, capsys):
    from aspifmu.cli import main
    path = tmp_path / "s.toml"
    path.write_text("[factors]\nnoise_seed = [1.5]\n")
    assert main(["sweep", str(path), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("aspifmu sweep: error:")
    assert "noise_seed = 1.5: expected an integer" in err


def test_a_parameter_file_sets_the_actuator_of_both_fmus(tmp_path):
    from aspifmu import paper_parameters
    from aspifmu.paramfile import ActuatorParameters

    model = paper_parameters().replace(p0=0.05)
    actuator = ActuatorParameters(aspi=model, tau=0.005, sample_time=1e-3,
                                  current_range=(-3.0, 4.0))
    actuator.save(tmp_path / "params.json")
    (tmp_path / "s.toml").write_text('[base]\nparams = "params.json"\nstop_time = 1.0\n'
                                     '[factors]\nnoise_seed = [1]\n')
    config = load_spec(tmp_path / "s.toml").runs()[0].config
    assert config["plant"]["tau"] == config["controller"]["tauModel"] == 0.005
    assert config["plant"]["model"]["p0"] == config["controller"]["model"]["p0"] == 0.05
    assert (config["controller"]["vMin"], config["controller"]["vMax"]) == \
        actuator.current_limits()
    assert config["step"] == actuator.default_step() and config["stop_time"] == 1.0


def test_the_time_scale_claim_fails_when_a_run_inside_the_step_rule_chatters():
    from aspifmu.experiments import timescale_sweep

    data = np.zeros(3, dtype=[("tau", float), ("step", float), ("h_over_tau", float),
                              ("funnel_held", bool), ("funnel_resets", float),
                              ("e_late_max", float), ("dv_sign_changes", float), ("failed", bool)])
    data["h_over_tau"] = [0.01, 0.05, 0.5]
    data["funnel_held"] = [True, True, False]       # outside the rule a failure is allowed
    data["dv_sign_changes"] = [0.0, 0.01, 0.9]
    spec = timescale_sweep.spec()
    assert [c.holds for c in timescale_sweep.assess(data, spec)] == [True, True]
    data["dv_sign_changes"][1] = 0.2
    assert timescale_sweep.assess(data, spec)[1].holds is False
    data["failed"][2] = True
    assert timescale_sweep.assess(data, spec)[0].holds is False


def test_the_summary_counts_and_names_the_worst_cases(tmp_path):
    import pyarrow as pa
    from aspifmu.sweep import pass_fail_map, summary
    from aspifmu.sweep.store import schema
    from aspifmu.sweep.tasks import failed_row

    spec = Spec(factors={"weight_scale": [0.9, 1.1], "noise_std": [0.0, 0.05]},
                plot={"x": "weight_scale", "y": "noise_std"})
    ok = {"funnel_resets": 0, "e_late_rms": 0.05, "max_abs_v": 3.0,
          "saturated_fraction": 0.0, "chatter": 0.0, "dv_rms": 0.0, "dv_sign_changes": 0.0,
          "error": None}
    rows = [{"run_id": "a", "index": 0, "weight_scale": 0.9, "noise_std": 0.0, **ok,
             "funnel_held": True, "e_late_max": 0.1},
            {"run_id": "b", "index": 1, "weight_scale": 0.9, "noise_std": 0.05, **ok,
             "funnel_held": False, "e_late_max": 2.5},
            {"run_id": "c", "index": 2, "weight_scale": 1.1, "noise_std": 0.0, **ok,
             "funnel_held": True, "e_late_max": 0.2},
            {"run_id": "d", "index": 3, "weight_scale": 1.1, "noise_std": 0.05,
             **failed_row("FMUError: refused\nFMU log:\n  vMax = -7: must be > vMin")}]
    table = pa.Table.from_pylist(rows, schema=schema({"weight_scale": "real",
                                                      "noise_std": "real"}))
    text = summary(table, spec).splitlines()
    assert text[0] == "4 runs: 2 held the funnel, 1 did not, 1 failed"
    assert "run 3 [d]" in text[3] and "vMax = -7: must be > vMin" in text[3]
    assert "run 1 [b]" in text[4] and "NOT held" in text[4] and "2.5 um" in text[4]
    path = pass_fail_map(table, spec, tmp_path / "map.png")
    assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
