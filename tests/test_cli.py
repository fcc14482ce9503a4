"""The command line: `aspifmu reproduce` (the main job, run as a user runs it), `identify`
on a CSV and `simulate`."""
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from aspifmu.cli import main
from aspifmu.cosim import read_csv, write_csv
from aspifmu.experiments import identification
from aspifmu.paramfile import ActuatorParameters


@pytest.fixture(scope="module")
def fmu_dir(fmus):
    d = {Path(p).parent for p in fmus.values()}
    assert len(d) == 1
    return str(d.pop())


@pytest.mark.slow
def test_reproduce_writes_the_report(fmu_dir, tmp_path):
    out = tmp_path / "results"
    proc = subprocess.run([sys.executable, "-m", "aspifmu", "reproduce", "--out", str(out),
                           "--fmu-dir", fmu_dir], capture_output=True, text=True, timeout=600,
                          env=dict(os.environ, MPLBACKEND="Agg"))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Every claim holds" in proc.stdout
    report = (out / "report.md").read_text()
    assert ("| experiment | paper | quantity | paper (same conditions) | paper (hardware) "
            "| this run |") in report
    assert "every claim holds" in report
    for claim in ("model error", "peak hysteresis gap, B0 = 8 A", "exact model, B1 = 10 um",
                  "error stays in the funnel", "max \\|e\\| over 40-45 s",
                  "sweep of 12 runs on a local Dask cluster"):
        assert claim in report, claim
    rows = [line for line in report.splitlines() if line.startswith("| ") and "---" not in line]
    assert len(rows) >= 1 + 4 and not any(line.rstrip().endswith("| NO |") for line in rows)
    pngs = sorted(out.glob("*.png"))
    assert len(pngs) >= 8
    for png in pngs:
        assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n", png
        assert f"({png.name})" in report, png.name
    _check_issue10_report(report, out)
    track = read_csv(out / "closed_loop_exact_tracking.csv")
    assert abs(track["time"][-1] - 44.999) < 1e-9 and np.all(track["inFunnel"] == 1)


def _claims_table(report):
    lines = [ln for ln in report.splitlines() if ln.startswith("| experiment |")]
    start = report.splitlines().index(lines[0])
    rows = []
    for ln in report.splitlines()[start:]:
        if not ln.startswith("|"):
            break
        rows.append([c.strip() for c in ln.strip().strip("|").split(" | ")])
    header = rows[0]
    return [dict(zip(header, r, strict=False)) for r in rows[2:]]


def _number_after(word, text):
    """The number following the whole word ``word`` in text ("PI" not inside "ASPI")."""
    import re
    return float(re.search(rf"(?<![A-Za-z]){word} ([0-9.eE+-]+)", text).group(1))


def _check_issue10_report(report, out):
    """The report makes the PI-versus-ASPI case honestly (issue 10's Must show)."""
    claims = _claims_table(report)
    # no row whose paper value comes from hardware is marked as holding
    hardware = [c for c in claims if c["paper (hardware)"]]
    assert hardware and all(c["holds"] == "-" for c in hardware), hardware
    # the paper's 2.5 % is a hardware figure: in that column only
    for c in claims:
        for col, cell in c.items():
            if "2.5 %" in cell:
                assert col == "paper (hardware)", (col, c)
    # the assumptions paragraph at the top names tau and its source
    top = report.split("| experiment |")[0]
    assert "## Assumptions" in top and "tau = 0.1 s" in top
    assert "paper gives no time constant" in top and "controller gains fit it" in top
    # identification: PI and ASPI model errors on the same data, for each data set
    sets = ["the paper's actuator", "the non-twin actuator"]
    for label in sets:
        row = next(c for c in claims if c["quantity"] ==
                   f"model error (eq. 87), PI vs ASPI fit on the same data ({label})")
        pi, aspi = (_number_after(name, row["this run"]) for name in ("PI", "ASPI"))
        if label == "the paper's actuator":
            assert pi >= 3 * aspi and aspi < 1.0 and row["holds"] == "yes", row
        assert f"| {label} |" in report   # its row in the model-error table
    # the compensator comparison tables: every compensator, open loop on u and x, closed loop
    for text in ("| none (linear gain) | sine5 |", "| PI inverse | sine5 |",
                 "| ASPI inverse | sine5 |", "| exact inverse | sine5 |",
                 "max \\|x - G_τ[x_d]\\|", "| ASPI inverse, adaptation off |",
                 "funnelResets", "first funnel exit", "masks most of the compensator's quality"):
        assert text in report, text
    u_row = next(c for c in claims if c["quantity"].startswith("open loop on u")
                 and "paper" in c["quantity"])
    assert u_row["holds"] == "yes"
    aspi, pi, linear = (_number_after(name, u_row["this run"])
                        for name in ("ASPI", "PI", "linear"))
    assert pi >= 5 * aspi and linear >= 5 * aspi, u_row
    # Fig. 2 from Table 1: a row and a figure
    fig2 = [c for c in claims if c["paper"] == "Fig. 2"]
    assert fig2 and fig2[0]["holds"] == "yes" and (out / "pi_versus_aspi.png").exists()


def test_identify_command_on_a_csv(fmus, tmp_path, capsys):
    v = identification.excitation(1e-3 * np.arange(10001))
    meas = identification.measure(fmus, v, 1e-3)
    data = np.empty(len(v), dtype=[("time", float), ("v", float), ("x", float)])
    data["time"], data["v"], data["x"] = meas["time"], v, meas["plant.x"]
    csv = write_csv(data, tmp_path / "data.csv")
    out = tmp_path / "params.json"
    assert main(["identify", str(csv), "--out", str(out), "--report",
                 str(tmp_path / "rep.json")]) == 0
    text = capsys.readouterr().out
    assert "tau = 0.1" in text
    err = float(text.split("model error (eq. 87) ")[1].split(" %")[0])
    assert err < 2.5
    params = ActuatorParameters.load(out)
    assert params.aspi.n_play == 8 and params.aspi.n_shift == 3
    assert params.tau == pytest.approx(0.1, rel=0.05) and params.sample_time == pytest.approx(1e-3)
    assert params.structure["rule"] == "range"  # thresholds from the data's current range
    assert params.current_range == (v.min(), v.max())
    # a file without the needed columns: exit status 2 and a message naming the column
    bad = tmp_path / "bad.csv"
    bad.write_text('"time","current","x"\n0,0,0\n0.1,1,1\n')
    assert main(["identify", str(bad)]) == 2
    assert "no column 'v'" in capsys.readouterr().err


@pytest.mark.parametrize("mode", [0, 1])
def test_simulate_command(fmu_dir, tmp_path, capsys, mode):
    out = tmp_path / f"sim{mode}.csv"
    assert main(["simulate", "--mode", str(mode), "--stop-time", "3", "--step", "1e-3",
                 "--fmu-dir", fmu_dir, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    r = read_csv(out)
    assert len(r) == 3001 and "plant.x" in r.dtype.names and "controller.v" in r.dtype.names
    if mode == 0:  # the compensator alone with the exact model: u = ud
        assert np.max(np.abs(r["plant.u"] - r["controller.ud"])) < 1e-9
    else:
        assert "in funnel: yes" in text
        assert "chatter max 0.0" in text and "but the current chatters" not in text


def test_simulate_summary_does_not_call_a_chattering_loop_in_the_funnel_plainly(fmu_dir, tmp_path, capsys):
    """tau = 0.04 s under tauModel = 0.1 s at h = 4 ms (issue 18): the funnel holds; either
    the command does not alternate or the summary says the current chatters, with the maxima
    of chatter and dvRms after 1 s that the CSV holds."""
    out = tmp_path / "fast.csv"
    assert main(["simulate", "--tau", "0.04", "--step", "0.004", "--stop-time", "20",
                 "--fmu-dir", fmu_dir, "--out", str(out)]) == 0
    text = capsys.readouterr().out
    r = read_csv(out)
    after = r["time"] >= 1.0
    peak, rms = np.max(r["controller.chatter"][after]), np.max(r["controller.dvRms"][after])
    assert f"chatter max {peak:.2f}, dvRms max {rms:.3g} A (after 1 s)" in text
    dv = np.diff(r["controller.v"][after])
    if np.mean(dv[1:] * dv[:-1] < 0) > 0.05:
        assert peak >= 0.3 and f"in funnel: yes, but the current chatters (chatter {peak:.2f} >= 0.3)" in text


def test_usage_errors_exit_2(fmu_dir, tmp_path, capsys):
    assert main([]) == 2
    assert main(["simulate", "--step", "0.3", "--stop-time", "1", "--fmu-dir", fmu_dir,
                 "--out", str(tmp_path / "x.csv")]) == 2
    assert "not a multiple of step_size" in capsys.readouterr().err


def test_reproduce_exit_status_1_when_a_claim_fails(fmu_dir, tmp_path, monkeypatch, capsys):
    from aspifmu import experiments
    from aspifmu.experiments import Claim, ExperimentResult, Kind, Run

    data = np.zeros(3, dtype=[("time", float), ("y", float)])
    fake = [ExperimentResult(name="fake", title="A claim that fails", claims=[
        Claim("y", "0", "1", Kind.PAPER, False), Claim("z", "0", "0", Kind.PAPER, True)],
        runs=[Run("run", "run", {}, data)])]
    monkeypatch.setattr(experiments, "run_all", lambda fmus, progress=None: fake)
    assert main(["reproduce", "--out", str(tmp_path), "--fmu-dir", fmu_dir,
                 "--format", "svg"]) == 1
    assert "SOME CLAIMS DO NOT HOLD" in capsys.readouterr().out
    report = (tmp_path / "report.md").read_text()
    assert "| fake |  | y | 0 |  | 1 |  | NO |" in report
    assert read_csv(tmp_path / "fake_run.csv").shape == (3,)


def test_simulate_summary_pairs_u_with_its_ud_under_jacobi(fmu_dir, tmp_path, capsys):
    """Under Jacobi the plant holds the command of the previous sample: the summary's
    compensation residual must pair each u = Pi[v] with the u_d that v was computed from
    (with the exact model it is rounding, as under Gauss-Seidel)."""
    for algorithm in ("gauss-seidel", "jacobi"):
        assert main(["simulate", "--mode", "0", "--stop-time", "2", "--algorithm", algorithm,
                     "--fmu-dir", fmu_dir, "--out", str(tmp_path / f"{algorithm}.csv")]) == 0
        text = capsys.readouterr().out
        residual = float(text.split("max |u - ud| ")[1].split(" um")[0])
        assert residual < 1e-9, (algorithm, text)
        assert "(last 2 s:" in text  # the window is the run when it is shorter than 5 s


def test_fmu_warnings_are_one_line_messages_not_python_warning_dumps(fmu_dir, tmp_path, capsys):
    assert main(["simulate", "--x0", "30", "--stop-time", "0.5", "--fmu-dir", fmu_dir,
                 "--out", str(tmp_path / "w.csv")]) == 0
    captured = capsys.readouterr()
    assert "in funnel: no" in captured.out
    lines = [line for line in captured.err.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("aspifmu simulate: warning: "), captured.err
    assert "funnel" in lines[0] and "RuntimeWarning" not in lines[0]


def test_simulate_progress_flag_shows_the_bar(fmu_dir, tmp_path, capsys):
    assert main(["simulate", "--stop-time", "1", "--progress", "--fmu-dir", fmu_dir,
                 "--out", str(tmp_path / "p.csv")]) == 0
    assert "co-simulation" in capsys.readouterr().err  # tqdm's bar, on stderr


def test_simulate_realtime_flag_paces_the_run_and_reports_it(fmu_dir, tmp_path, capsys):
    import time
    t0 = time.perf_counter()
    assert main(["simulate", "--stop-time", "0.2", "--realtime", "--fmu-dir", fmu_dir,
                 "--out", str(tmp_path / "rt.csv")]) == 0
    assert time.perf_counter() - t0 >= 0.2          # paced: not faster than wall-clock time
    out = capsys.readouterr().out
    assert "real time: loop 0.2" in out and "of 200 steps started more than h/2 late" in out


def test_simulate_refuses_a_negative_spin_in_one_line(fmu_dir, tmp_path, capsys):
    assert main(["simulate", "--stop-time", "0.01", "--realtime", "--spin", "-1",
                 "--fmu-dir", fmu_dir, "--out", str(tmp_path / "rt.csv")]) == 2
    err = capsys.readouterr().err.strip()
    assert "spin = -1.0" in err and len(err.splitlines()) == 1


@pytest.mark.slow
def test_version_flag_prints_the_package_version(capsys):
    import aspifmu
    with pytest.raises(SystemExit) as exc:
        main(["--version"])
    assert exc.value.code == 0
    assert capsys.readouterr().out.strip() == f"aspifmu {aspifmu.__version__}"
    proc = subprocess.run([sys.executable, "-m", "aspifmu", "--version"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == f"aspifmu {aspifmu.__version__}"


def test_every_subcommand_module_is_listed_and_registered():
    """A subcommand is a module of aspifmu.cli plus one line in SUBCOMMANDS: every such
    module is listed, and every listed name parses as a subcommand."""
    import pkgutil

    from aspifmu import cli
    modules = {m.name for m in pkgutil.iter_modules(cli.__path__) if not m.name.startswith("_")}
    assert modules == set(cli.SUBCOMMANDS)
    choices = next(a for a in cli.parser()._actions if a.dest == "command").choices
    assert list(choices) == cli.SUBCOMMANDS


def test_simulate_refuses_a_huge_result_naming_output_interval(fmu_dir, tmp_path, capsys):
    """h = 1e-6 s over 45 s: 45 million rows (the run the system killed for memory) are
    refused in one line that gives the rows and the size and names the option; nothing is
    written."""
    out = tmp_path / "huge.csv"
    assert main(["simulate", "--step", "1e-6", "--stop-time", "45", "--fmu-dir", fmu_dir,
                 "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("aspifmu simulate: error: ")
    assert "45000001 rows" in err and " GB" in err and "--allow-large-output" in err
    interval = float(err.split("--output-interval ")[1].split()[0])
    assert not out.exists()
    # the interval it proposes thins the run to one row every k steps (here over 0.09 s);
    # k follows from the row size, which grows with the FMUs' outputs
    k = round(interval / 1e-6)
    assert k >= 5
    short = ["simulate", "--step", "1e-6", "--stop-time", "0.09", "--fmu-dir", fmu_dir,
             "--out", str(out), "--output-interval", repr(interval)]
    assert main(short) == 0
    assert f"a row every {k} steps" in capsys.readouterr().out
    assert len(read_csv(out)) == 90000 // k + 1


def test_simulate_output_interval_thins_the_csv_to_the_full_runs_rows(fmu_dir, tmp_path):
    full, thin = tmp_path / "full.csv", tmp_path / "thin.csv"
    base = ["simulate", "--stop-time", "2", "--fmu-dir", fmu_dir]
    assert main(base + ["--out", str(full)]) == 0
    assert main(base + ["--out", str(thin), "--output-interval", "0.01"]) == 0
    a, b = read_csv(full), read_csv(thin)
    assert len(b) == 201 and b.tobytes() == a[::10].tobytes()


def test_simulate_fmus_with_a_tiny_default_step_is_refused(fmus, tmp_path, capsys):
    """--fmus DIR takes the step of the controller's DefaultExperiment: one of 1e-7 s
    (45 s: 450 million rows) is refused like --step."""
    import re
    import shutil
    import zipfile

    folder = tmp_path / "tiny"
    folder.mkdir()
    shutil.copy(fmus["AspiActuator"], folder)
    with zipfile.ZipFile(fmus["AspiController"]) as zi, \
            zipfile.ZipFile(folder / "AspiController.fmu", "w") as zo:
        for item in zi.infolist():
            data = zi.read(item)
            if item.filename == "modelDescription.xml":
                data = re.sub(rb'stepSize="[^"]+"', b'stepSize="1e-7"', data)
            zo.writestr(item, data)
    assert main(["simulate", "--fmus", str(folder), "--out", str(tmp_path / "t.csv")]) == 2
    err = capsys.readouterr().err
    assert "450000001 rows" in err and "--output-interval" in err
