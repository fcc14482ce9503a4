"""Running a sweep on Dask: batching, retries, results as they arrive.

``run_sweep(spec, out, fmus)`` resolves the spec's runs and their ids, opens the results
folder (``aspifmu.sweep.store``), and sends the runs not stored yet to a Dask cluster:

* the cluster: ``client`` if given; else ``scheduler`` or the environment variable
  ``DASK_SCHEDULER_ADDRESS`` (an existing cluster, used unchanged); else a local cluster
  of ``workers`` worker processes (default: the number of cores), one thread each;
* the FMUs travel once per worker (``aspifmu.sweep.fmus.FmuPlugin``);
* runs are batched per task (``batch_size``; by default about 200 000 co-simulation steps
  per task, and at least four tasks per worker); a task returns small rows (and the result
  arrays only with ``keep_trajectories``);
* a worker that dies has its tasks rerun elsewhere by Dask. A task that killed workers
  more often than Dask's ``distributed.scheduler.allowed-failures`` is split into its runs,
  each sent alone; a run that still kills its worker becomes a row with that error;
* a cluster left without any worker for ``WORKERLESS_TIMEOUT`` s ends the sweep with a
  RuntimeError (what finished is stored);
* rows are written as each task finishes; Ctrl-C (KeyboardInterrupt) cancels the rest,
  and everything finished so far is on disk.
"""

from __future__ import annotations

import logging
import math
import os
import time
from dataclasses import dataclass, field
from typing import Callable, Dict, List, Optional

from .fmus import FmuPlugin, identities
from .spec import Spec, run_id
from .store import FORMAT, Store
from .tasks import failed_row, run_batch

__all__ = ["run_sweep", "SweepOutcome", "plan"]

# co-simulation steps per task by default: with runs of a few ms, a task of 50 000 steps
# spent a third of its time in Dask and the store (python -m aspifmu.sweep.bench)
STEPS_PER_TASK = 200_000
WORKERLESS_TIMEOUT = 300.0  # s without any worker before a sweep gives up
_PREFIX = "aspifmu-sweep"


@dataclass
class SweepOutcome:
    """What a call of ``run_sweep`` did: ids it ran, skipped (already stored), failed."""

    out: str
    total: int
    ran: List[str] = field(default_factory=list)
    skipped: List[str] = field(default_factory=list)
    failed: List[str] = field(default_factory=list)
    interrupted: bool = False
    wall_time: float = 0.0
    startup: float = 0.0    # s of wall_time spent connecting (starting a local cluster)


def plan(spec: Spec, fmus: Dict[str, str]):
    """(runs, ids, manifest) of a spec with these FMUs; refuses duplicate runs and
    variables the FMUs do not have."""
    import hashlib

    from .. import __version__
    from .factors import FACTORS

    ident = identities(fmus)
    runs = spec.runs()
    ids = [run_id(r.config, ident) for r in runs]
    seen = {}
    for r, rid in zip(runs, ids, strict=False):
        if rid in seen:
            raise ValueError(f"runs {seen[rid]} and {r.index} have the same configuration "
                             f"({r.factors}); remove the duplicate factor values")
        seen[rid] = r.index
    _check_variables(runs, fmus)
    kinds = {name: FACTORS[name].kind for name in spec.swept}
    manifest = {
        "format": FORMAT, "aspifmu": __version__, "fmus": ident, "runs": len(runs),
        "factor_kinds": kinds,
        "spec": {"base": spec.base, "factors": spec.factors, "random": spec.random,
                 "sampling": spec.sampling, "plot": spec.plot},
        "fingerprint": hashlib.sha256("\n".join(ids).encode()).hexdigest(),
    }
    return runs, ids, manifest


def _check_variables(runs, fmus):
    from fmpy import read_model_description

    names = {ident: {v.name for v in read_model_description(os.fspath(p)).modelVariables}
             for ident, p in fmus.items()}
    for section, ident in (("controller", "AspiController"), ("plant", "AspiActuator")):
        keys = set().union(*(r.config[section] for r in runs)) - {"model"}
        missing = sorted(keys - names[ident])
        if missing:
            hint = " (factor tau_model needs a controller with tauModel)" \
                if "tauModel" in missing else ""
            raise ValueError(f"{ident} ({fmus[ident]}) has no variable "
                             f"{', '.join(missing)}{hint}")


def _batch_size(runs, workers):
    steps = max(round(r.config["stop_time"] / r.config["step"]) for r in runs)
    by_cost = max(1, STEPS_PER_TASK // max(1, steps))
    by_balance = max(1, math.ceil(len(runs) / (4 * max(1, workers))))
    return max(1, min(by_cost, by_balance, 64))


def _connect(client, scheduler, workers):
    """(client, cluster or None, number of workers) for the arguments of run_sweep."""
    from distributed import Client, LocalCluster

    if client is not None:
        return client, None, max(1, len(client.scheduler_info()["workers"]))
    scheduler = scheduler or os.environ.get("DASK_SCHEDULER_ADDRESS") or None
    if scheduler:
        c = Client(scheduler, timeout="30s")
        return c, None, max(1, len(c.scheduler_info()["workers"]))
    n = int(workers) if workers else (os.cpu_count() or 1)
    if n < 1:
        raise ValueError(f"workers = {workers!r}: need at least one worker")
    # Dask's own warnings (a cancelled task, a lost heartbeat while shutting down) are
    # noise next to the progress bar; errors still show
    cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                           dashboard_address=":0", silence_logs=logging.ERROR)
    return Client(cluster), cluster, n


def run_sweep(spec: Spec, out: "str | os.PathLike", fmus: Dict[str, str],
              workers: Optional[int] = None, scheduler: Optional[str] = None,
              resume: bool = False, keep_trajectories: bool = False,
              batch_size: Optional[int] = None, progress: bool = True,
              client=None, on_result: Optional[Callable[[SweepOutcome], None]] = None
              ) -> SweepOutcome:
    """Run a sweep into the folder ``out`` (see the module docstring).

    fmus: {"AspiActuator": path, "AspiController": path}; on_result: called with the
    outcome so far after each finished task (e.g. for a caller's own progress display).
    Returns a SweepOutcome; ``aspifmu.sweep.read_rows(out)`` gives the rows.
    """
    fmus = {k: os.fspath(v) for k, v in fmus.items()}
    runs, ids, manifest = plan(spec, fmus)
    store = Store.open(out, manifest, resume)
    done = store.done()
    outcome = SweepOutcome(os.fspath(out), len(runs), skipped=[i for i in ids if i in done])
    todo = [(rid, r) for rid, r in zip(ids, runs, strict=False) if rid not in done]
    t0 = time.perf_counter()
    if not todo:
        return outcome
    own_client = client is None
    client, cluster, n_workers = _connect(client, scheduler, workers)
    bar = _bar(len(todo)) if progress else None
    pending = set()
    try:
        client.register_plugin(FmuPlugin(fmus))
        outcome.startup = time.perf_counter() - t0
        size = batch_size or _batch_size([r for _, r in todo], n_workers)
        _collect(client, store, todo, size, keep_trajectories, pending, outcome, bar, on_result)
    except KeyboardInterrupt:
        outcome.interrupted = True
        logging.getLogger("distributed").setLevel(logging.CRITICAL)  # the shutdown's chatter
        client.cancel(list(pending))
    finally:
        outcome.wall_time = time.perf_counter() - t0
        if bar is not None:
            bar.close()
        if own_client:
            client.close()
        if cluster is not None:
            cluster.close()
    return outcome


def _collect(client, store, todo, size, keep_trajectories, pending, outcome, bar, on_result):
    """Submit the runs in batches and store each task's rows as it finishes. A task whose
    workers died too often is split into single runs; a single run that did is an error
    row. Raises RuntimeError when the cluster has had no worker for WORKERLESS_TIMEOUT s."""
    from distributed import wait

    by_id = dict(todo)

    def submit(batch, tag):
        items = [(rid, by_id[rid].config) for rid in batch]
        fut = client.submit(run_batch, items, keep_trajectories, pure=False,
                            key=f"{_PREFIX}-{tag}-{batch[0]}")
        fut.batch = batch
        pending.add(fut)

    for start in range(0, len(todo), size):
        submit([rid for rid, _ in todo[start:start + size]], "batch")
    workerless_since = None
    while pending:
        try:
            finished = wait(list(pending), timeout=2.0, return_when="FIRST_COMPLETED").done
        except TimeoutError:
            finished = ()
        if not finished:
            if client.nthreads():
                workerless_since = None
            elif workerless_since is None:
                workerless_since = time.monotonic()
            elif time.monotonic() - workerless_since > WORKERLESS_TIMEOUT:
                raise RuntimeError(f"the Dask cluster has had no worker for "
                                   f"{WORKERLESS_TIMEOUT:g} s; {len(outcome.ran)} runs are "
                                   "stored, --resume completes the sweep")
            continue
        for fut in finished:
            # forgetting the future lets the scheduler release its result (it would
            # otherwise recompute results lost with a dead worker)
            pending.discard(fut)
            try:
                results = fut.result()
            except Exception as exc:  # the task itself failed: its worker died too often
                if len(fut.batch) > 1:
                    for rid in fut.batch:
                        submit([rid], "single")
                    continue
                results = [(fut.batch[0], _lost(exc), None)]
            finally:
                fut.release()
            rows = []
            for rid, metrics, blob in results:
                r = by_id[rid]
                rows.append({"run_id": rid, "index": r.index, **r.factors, **metrics})
                if blob is not None:
                    store.write_trajectory(rid, blob)
                outcome.ran.append(rid)
                if metrics["error"] is not None:
                    outcome.failed.append(rid)
            store.write(rows)
            if bar is not None:
                bar.set_postfix_str(f"failed {len(outcome.failed)}", refresh=False)
                bar.update(len(rows))
            if on_result is not None:
                on_result(outcome)


def _lost(exc):
    text = f"{type(exc).__name__}: {exc}"
    if type(exc).__name__ == "KilledWorker":
        text = ("the run killed its Dask worker more often than Dask retries "
                f"(distributed.scheduler.allowed-failures); {text}")
    return {**failed_row(text), "wall_time": math.nan, "worker": None}


def _bar(total):
    from tqdm import tqdm
    return tqdm(total=total, unit="run", desc="sweep", mininterval=0.5, smoothing=0.1)
