"""Robustness sweeps: many closed-loop co-simulations of the two FMUs on Dask.

A sweep is a specification (TOML, ``load_spec``; or ``Spec(base=..., factors=...)``) of a
base configuration and the factors it varies (``FACTORS``, documented with the FMU
variable behind each in docs/sweeps.md). ``run_sweep(spec, out, fmus)`` runs it on a
local Dask cluster or an existing one and writes one Parquet row per run into ``out``
(resumable: a run's id is a hash of its resolved configuration and the FMUs);
``read_rows(out)`` reads them back, ``summary`` and ``pass_fail_map`` show them::

    from aspifmu.sweep import load_spec, run_sweep, read_rows, summary
    spec = load_spec("examples/mismatch_map.toml")
    run_sweep(spec, "sweep-out", fmus, workers=2)
    print(summary(read_rows("sweep-out"), spec))

Modules: ``factors`` (the factor table), ``base`` (presets), ``spec`` (TOML -> runs),
``tasks`` (one run -> one row), ``fmus`` (delivery to workers), ``store`` (Parquet,
resume), ``engine`` (Dask), ``summary`` (text and map), ``bench`` (1 vs 2 workers).
The command line is ``aspifmu.cli.sweep``.
"""

from .engine import SweepOutcome, plan, run_sweep
from .factors import FACTORS, Factor
from .spec import Run, Spec, load_spec, run_id
from .store import read_rows
from .summary import pass_fail_map, summary
from .tasks import METRICS, metrics, run_one

__all__ = [
    "FACTORS", "Factor", "Spec", "Run", "load_spec", "run_id", "plan", "run_sweep",
    "SweepOutcome", "read_rows", "summary", "pass_fail_map", "METRICS", "metrics",
    "run_one",
]
