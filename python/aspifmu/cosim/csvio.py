"""CSV input and output of co-simulation results (structured arrays)."""

from __future__ import annotations

import warnings as _warnings

import numpy as np

__all__ = ["write_csv", "read_csv"]


def write_csv(result, path):
    """Write a structured result array as CSV: a header row of quoted names, then one row
    per sample; floats in a shortest form that reads back to the same double (Arrow's
    formatting: ``1`` for 1.0, ``2.5e-9``), integers and booleans (0/1) as integers.

    Written by Arrow's CSV writer (pyarrow), in C++: a reproduction writes about a
    million rows, which took Python's per-value formatting tens of seconds."""
    import pyarrow as pa
    import pyarrow.csv as pacsv

    names = result.dtype.names
    cols = {}
    for nm in names:
        col = result[nm]
        if col.dtype == np.bool_ or np.issubdtype(col.dtype, np.integer):
            cols[nm] = col.astype(np.int64)
        else:
            cols[nm] = np.ascontiguousarray(col, dtype=np.float64)
    with open(path, "wb") as f:
        f.write((",".join(f'"{nm}"' for nm in names) + "\n").encode("utf-8"))
        pacsv.write_csv(pa.table(cols), f, pacsv.WriteOptions(include_header=False,
                                                              quoting_style="none"))
    return path


def read_csv(path):
    """Read a CSV with a header row into a structured float array (names unquoted)."""
    with open(path) as f:
        header = f.readline().strip()
    names = [h.strip().strip('"') for h in header.split(",")]
    with _warnings.catch_warnings():
        _warnings.simplefilter("ignore", UserWarning)  # "input contained no data": below
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.size == 0:
        raise ValueError(f"{path}: no data rows after the header")
    if data.shape[1] != len(names):
        raise ValueError(f"{path}: {len(names)} header names but {data.shape[1]} columns")
    out = np.empty(len(data), dtype=[(nm, np.float64) for nm in names])
    for j, nm in enumerate(names):
        out[nm] = data[:, j]
    return out
