"""Where a sweep's results live: a folder with a manifest and a Parquet dataset.

``OUT/sweep.json``
    the manifest: the spec's tables, the FMUs' identities, the number of runs and a
    fingerprint of the run ids (it changes with the spec, the FMUs and the package version).
``OUT/rows/part-NNNNNN-<random>.parquet``
    the rows, one part file per batch of results as they arrive. Each file is written under
    a hidden temporary name (``.part-....tmp``) and renamed when complete, so a killed client
    never leaves an unreadable part; readers ignore the hidden names.
``OUT/trajectories/<run id>.npy``
    with ``keep_trajectories``: each run's result array (``numpy.load``), same write rule.

``Store.open(out, manifest, resume)`` refuses to mix sweeps: without ``resume`` the folder
must not hold one yet; with ``resume`` its manifest must match (otherwise the message says
whether the FMUs or the spec changed).
"""

from __future__ import annotations

import glob
import json
import os
import uuid
from typing import Any, Dict, Iterable, List, Set

import pyarrow as pa
import pyarrow.parquet as pq

__all__ = ["Store", "read_rows", "schema"]

MANIFEST = "sweep.json"
ROWS = "rows"
TRAJECTORIES = "trajectories"
FORMAT = "aspifmu.sweep"


def _arrow(kind: str) -> pa.DataType:
    return {"bool": pa.bool_(), "int64": pa.int64(), "float64": pa.float64(),
            "string": pa.string(), "real": pa.float64(), "integer": pa.int64(),
            "choice": pa.string()}[kind]


def schema(factor_kinds: Dict[str, str]) -> pa.Schema:
    """Row schema: run_id, index, one column per swept factor, then the metrics."""
    from .tasks import METRICS

    fields = [pa.field("run_id", pa.string()), pa.field("index", pa.int64())]
    fields += [pa.field(name, _arrow(kind)) for name, kind in factor_kinds.items()]
    fields += [pa.field(name, _arrow(kind)) for name, kind in METRICS.items()]
    return pa.schema(fields)


def _replace_atomically(path: str, write) -> None:
    folder, name = os.path.split(path)
    tmp = os.path.join(folder, f".{name}.{uuid.uuid4().hex[:8]}.tmp")
    try:
        write(tmp)
        with open(tmp, "rb") as fh:
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)


def _parts(out: str) -> List[str]:
    return sorted(glob.glob(os.path.join(out, ROWS, "part-*.parquet")))


def read_rows(out: "str | os.PathLike") -> pa.Table:
    """Every row written so far (an empty table when none)."""
    out = os.fspath(out)
    parts = _parts(out)
    if not parts:
        with open(os.path.join(out, MANIFEST)) as fh:
            kinds = json.load(fh)["factor_kinds"]
        return schema(kinds).empty_table()
    return pa.concat_tables([pq.read_table(p) for p in parts])


class Store:
    """The results folder of one sweep (use ``Store.open``)."""

    def __init__(self, out: str, manifest: Dict[str, Any]):
        self.out = out
        self.manifest = manifest
        self.schema = schema(manifest["factor_kinds"])
        self._seq = len(_parts(out))
        self._ids: Set[str] = set()
        for p in _parts(out):
            self._ids.update(pq.read_table(p, columns=["run_id"]).column(0).to_pylist())

    @classmethod
    def open(cls, out: "str | os.PathLike", manifest: Dict[str, Any], resume: bool) -> "Store":
        out = os.fspath(out)
        path = os.path.join(out, MANIFEST)
        if os.path.exists(path):
            if not resume:
                raise ValueError(f"{out} already holds a sweep; add --resume to complete it, "
                                 "or choose another --out")
            with open(path) as fh:
                old = json.load(fh)
            _check_same(out, old, manifest)
        elif resume and _parts(out):
            raise ValueError(f"{out}: result files without {MANIFEST}; not a sweep folder")
        os.makedirs(os.path.join(out, ROWS), exist_ok=True)
        for tmp in glob.glob(os.path.join(out, ROWS, ".*.tmp")):
            os.remove(tmp)  # left by a client killed while writing
        if not os.path.exists(path):
            _replace_atomically(path, lambda p: _write_json(p, manifest))
        return cls(out, manifest)

    def done(self) -> Set[str]:
        """Ids of the runs that already have a row."""
        return set(self._ids)

    def write(self, rows: Iterable[Dict[str, Any]]) -> int:
        """Write rows as one new part file; rows of ids already stored are dropped.
        Returns the number written."""
        rows = [r for r in rows if r["run_id"] not in self._ids]
        if not rows:
            return 0
        table = pa.Table.from_pylist(rows, schema=self.schema)
        self._seq += 1
        name = f"part-{self._seq:06d}-{uuid.uuid4().hex[:8]}.parquet"
        _replace_atomically(os.path.join(self.out, ROWS, name),
                            lambda p: pq.write_table(table, p))
        self._ids.update(r["run_id"] for r in rows)
        return len(rows)

    def write_trajectory(self, rid: str, blob: bytes) -> None:
        folder = os.path.join(self.out, TRAJECTORIES)
        os.makedirs(folder, exist_ok=True)

        def write(p):
            with open(p, "wb") as fh:
                fh.write(blob)
        _replace_atomically(os.path.join(folder, f"{rid}.npy"), write)

    def read(self) -> pa.Table:
        return read_rows(self.out)


def _write_json(path, data):
    with open(path, "w") as fh:
        json.dump(data, fh, indent=2, sort_keys=True)
        fh.write("\n")


def _check_same(out, old, new):
    if old.get("format") != FORMAT:
        raise ValueError(f"{out}/{MANIFEST} is not an aspifmu sweep manifest")
    changed = [ident for ident in new["fmus"] if old.get("fmus", {}).get(ident) != new["fmus"][ident]]
    if changed:
        raise ValueError(f"cannot resume {out}: the FMUs changed since the sweep started "
                         f"({', '.join(changed)}: GUID, version or file differ); run the "
                         "sweep into a new --out")
    if old.get("aspifmu") != new["aspifmu"]:
        raise ValueError(f"cannot resume {out}: it was started with aspifmu "
                         f"{old.get('aspifmu')}, this is {new['aspifmu']}; use a new --out")
    if old.get("fingerprint") != new["fingerprint"]:
        diff = [k for k in ("base", "factors", "random", "sampling")
                if old.get("spec", {}).get(k) != new["spec"].get(k)]
        what = f" ([{'], ['.join(diff)}] differ)" if diff else ""
        raise ValueError(f"cannot resume {out}: the spec changed since the sweep started"
                         f"{what}; restore it, or run the changed sweep into a new --out")
