"""Sweeps on real dask.distributed clusters (no mock): killed workers, interruption and
resume, an external scheduler, runs that kill their worker.

The sweeps are small (runs of 0.5-1 s of simulated time) so that each test takes seconds;
a worker is killed with SIGKILL, the client interrupted with SIGINT, as a user or an
out-of-memory killer would.
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest

pytest.importorskip("distributed")

import aspifmu  # noqa: E402
import dask  # noqa: E402
from aspifmu.sweep import Spec, plan, read_rows, run_sweep  # noqa: E402
from distributed import Client, LocalCluster, WorkerPlugin  # noqa: E402

pytestmark = [pytest.mark.slow, pytest.mark.dask]

# the folder this aspifmu is imported from (the source tree or site-packages): the
# processes the tests start import the same package
PYTHON_DIR = str(Path(aspifmu.__file__).resolve().parents[1])
IGNORED = ("wall_time", "worker")  # the only columns allowed to differ between clusters


def _spec(n_seeds, stop_time=0.5, **factors):
    return Spec(base={"stop_time": stop_time, "step": 1e-3},
                factors={"noise_std": [0.0, 0.02], "noise_seed": list(range(1, n_seeds + 1)),
                         **factors})


def _rows(out):
    """The raw rows of every part file (no de-duplication), as dicts by run id."""
    table = pq.read_table(os.path.join(out, "rows"))
    rows = table.to_pylist()
    return rows, {r["run_id"]: r for r in rows}


def _fmus(fmus):
    return {k: str(v) for k, v in fmus.items()}


def _comparable(rows):
    """Rows without the columns that may differ, NaN made comparable (NaN != NaN)."""
    def same(v):
        return "NaN" if isinstance(v, float) and v != v else v
    return {rid: {k: same(v) for k, v in r.items() if k not in IGNORED}
            for rid, r in rows.items()}


def test_a_killed_worker_loses_no_run_and_duplicates_none(fmus, tmp_path):
    spec = _spec(8, stop_time=45.0)  # runs long enough to find a worker busy with one
    _, ids, _ = plan(spec, _fmus(fmus))
    killed = []
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=":0") as cluster, Client(cluster) as client:
        pids = client.run(os.getpid)

        def kill_one(outcome):
            if killed or len(outcome.ran) < 3:
                return
            busy = [addr for addr, keys in client.processing().items() if keys and addr in pids]
            if busy:  # a worker that is running a batch right now
                os.kill(pids[busy[0]], signal.SIGKILL)
                killed.append(pids[busy[0]])

        outcome = run_sweep(spec, tmp_path / "out", _fmus(fmus), client=client,
                            batch_size=1, progress=False, on_result=kill_one)
        assert killed, "no worker was busy to be killed"
        assert killed[0] not in client.run(os.getpid).values()  # it really died
    rows, by_id = _rows(tmp_path / "out")
    assert len(rows) == len(by_id) == len(ids)         # one row per run id ...
    assert set(by_id) == set(ids)                      # ... and none lost
    assert all(r["error"] is None for r in rows), [r["error"] for r in rows if r["error"]]
    assert not outcome.interrupted and sorted(outcome.ran) == sorted(ids)


def test_resume_after_ctrl_c_runs_only_the_missing_ids(fmus, tmp_path):
    spec_file = tmp_path / "spec.toml"
    spec_file.write_text('[base]\npreset = "paper"\nstop_time = 1.0\n'
                         '[factors]\nnoise_std = [0.0, 0.02]\n'
                         f'noise_seed = {list(range(1, 31))}\n')
    out = tmp_path / "out"
    fmu_dir = Path(fmus["AspiController"]).parent
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    proc = subprocess.Popen(
        [sys.executable, "-m", "aspifmu", "sweep", str(spec_file), "--out", str(out),
         "--workers", "2", "--batch-size", "1", "--fmu-dir", str(fmu_dir), "--no-progress"],
        env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while len(list((out / "rows").glob("part-*.parquet"))) < 3:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the sweep wrote no rows"
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=60)
    assert proc.returncode == 130, (stdout, stderr)
    assert "interrupted" in stderr and "--resume" in stderr
    assert "Traceback" not in stderr

    from aspifmu.sweep import load_spec
    spec = load_spec(spec_file)
    _, ids, _ = plan(spec, _fmus(fmus))
    stored, before = _rows(out)
    assert len(stored) == len(before) and 3 <= len(before) < len(ids)
    outcome = run_sweep(spec, out, _fmus(fmus), workers=2, resume=True, progress=False)
    assert sorted(outcome.skipped) == sorted(before)
    assert sorted(outcome.ran) == sorted(set(ids) - set(before))   # only the missing ids
    rows, after = _rows(out)
    assert len(rows) == len(after) == len(ids) and set(after) == set(ids)
    assert all(after[rid] == before[rid] for rid in before)      # stored rows untouched
    # a second resume has nothing left to do
    assert run_sweep(spec, out, _fmus(fmus), resume=True, progress=False).ran == []


@pytest.fixture
def external_cluster(tmp_path):
    """A `dask scheduler` and a `dask worker` process (2 worker processes), started as a
    user would, with the package on PYTHONPATH."""
    sched_file = tmp_path / "scheduler.json"
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR)
    dask_cli = [os.path.join(os.path.dirname(sys.executable), "dask")]
    procs = [subprocess.Popen(dask_cli + ["scheduler", "--scheduler-file", str(sched_file),
                                          "--port", "0", "--no-dashboard"],
                              env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)]
    try:
        deadline = time.monotonic() + 60
        while not sched_file.exists():
            assert time.monotonic() < deadline, "dask scheduler did not start"
            time.sleep(0.1)
        procs.append(subprocess.Popen(
            dask_cli + ["worker", "--scheduler-file", str(sched_file), "--nworkers", "2",
                        "--nthreads", "1", "--no-dashboard"],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        address = json.loads(sched_file.read_text())["address"]
        with Client(address, timeout="60s") as client:
            client.wait_for_workers(2, timeout=120)
        yield address
    finally:
        for p in reversed(procs):
            p.terminate()
        for p in reversed(procs):
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                p.kill()


def test_an_external_scheduler_gives_the_same_rows_as_the_local_cluster(
        fmus, tmp_path, external_cluster):
    # includes a run the controller refuses (vMax below vMin): its error row must match too
    spec = _spec(3, v_max=[6.0, -7.0])
    remote = run_sweep(spec, tmp_path / "remote", _fmus(fmus), scheduler=external_cluster,
                       progress=False)
    local = run_sweep(spec, tmp_path / "local", _fmus(fmus), workers=2, progress=False)
    assert len(remote.ran) == len(local.ran) == len(spec) == 12
    assert len(remote.failed) == len(local.failed) == 6
    _, r_rows = _rows(tmp_path / "remote")
    _, l_rows = _rows(tmp_path / "local")
    assert _comparable(r_rows) == _comparable(l_rows)
    assert {r["worker"] for r in r_rows.values()} <= _worker_names(external_cluster)


def _worker_names(address):
    with Client(address) as client:
        return {str(w["name"]) for w in client.scheduler_info()["workers"].values()}


def test_the_scheduler_address_can_come_from_the_environment(
        fmus, tmp_path, external_cluster, monkeypatch):
    monkeypatch.setenv("DASK_SCHEDULER_ADDRESS", external_cluster)
    outcome = run_sweep(_spec(1), tmp_path / "out", _fmus(fmus), progress=False,
                        keep_trajectories=True)
    assert len(outcome.ran) == 2
    for rid in outcome.ran:  # --keep-trajectories: each run's result array alongside
        import numpy as np
        result = np.load(tmp_path / "out" / "trajectories" / f"{rid}.npy")
        assert len(result) == 501 and result["time"][-1] == pytest.approx(0.5)
        assert {"controller.v", "plant.x"} <= set(result.dtype.names)
    workers = {r["worker"] for r in read_rows(tmp_path / "out").to_pylist()}
    assert workers <= _worker_names(external_cluster)


class _Poison(WorkerPlugin):
    """Kills its worker process whenever the task of one run starts executing (a run that
    crashes the process, e.g. a segfault inside an FMU)."""

    name = "test-poison"

    def __init__(self, run_id):
        self.run_id = run_id

    def transition(self, key, start, finish, **kwargs):
        if finish == "executing" and self.run_id in str(key):
            os._exit(1)


def test_a_run_that_kills_its_worker_every_time_becomes_an_error_row(fmus, tmp_path):
    spec = _spec(3)
    _, ids, _ = plan(spec, _fmus(fmus))
    poisoned = ids[2]
    # no retry: the batch that kills a worker fails at once, is split, and its poisoned run
    # fails again alone (two worker deaths in all, few restarts on a loaded machine)
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                          dashboard_address=":0") as cluster, Client(cluster) as client:
            client.register_plugin(_Poison(poisoned))
            outcome = run_sweep(spec, tmp_path / "out", _fmus(fmus), client=client,
                                batch_size=2, progress=False)
    rows, by_id = _rows(tmp_path / "out")
    assert len(rows) == len(by_id) == len(ids) and set(by_id) == set(ids)
    assert "killed its Dask worker" in by_id[poisoned]["error"]
    assert poisoned in outcome.failed
    # the runs batched with it were split off and ran alone
    fine = [rid for rid in ids if by_id[rid]["error"] is None]
    assert len(fine) >= len(ids) - 2


def test_the_benchmark_prints_a_ratio_and_finds_the_same_rows(fmus):
    import io

    from aspifmu.sweep import bench

    out = io.StringIO()
    fig = bench.run(runs=4, stop_time=0.2, step=1e-3, workers=(1, 2),
                    fmu_dir=Path(fmus["AspiController"]).parent, out=out)
    text = out.getvalue()
    assert "4 runs of 0.2 s" in text and "speed-up 2 vs 1 worker(s):" in text
    assert fig["same_rows"] and fig["ratio"] > 0 and set(fig["times"]) == {1, 2}
    # the sweep on 1 worker against its 4 runs' stepping loops, both figures and the ratio
    wall, startup = fig["times"][1]
    assert 0 < fig["loop_time"] < wall
    assert math.isclose(fig["loop_ratio"], (wall - startup) / fig["loop_time"])
    assert (f"their 4 stepping loops {fig['loop_time']:.2f} s" in text
            and f"ratio {fig['loop_ratio']:.2f} (target <= 3)" in text)
