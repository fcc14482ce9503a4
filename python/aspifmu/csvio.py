"""Measured (time, v, x) data as CSV: units in the header, any of three delimiters.

``read_measurements(path)`` reads a CSV whose header names the columns ``time``, ``v`` and
``x`` (case-insensitive; other columns are ignored), each optionally with a unit in
brackets or parentheses: ``x [um]``, ``x [m]``, ``x [nm]``, ``v [A]``, ``v [mA]``,
``time [s]``, ``time [ms]`` ... (table ``UNITS``). Columns named otherwise (a lab's
``Time [ms];Current [A];Displacement [um]``) are given by ``time_col``, ``v_col``,
``x_col``: a header's name with or without its bracketed unit, in any case; the unit in
the header still applies. Values are converted to the model's units: s, A, um. The
delimiter (comma, semicolon or tab) is sniffed from the header; in a semicolon- or
tab-separated file a decimal comma is read as a decimal point. With
``require_time=False`` (a quasi-static fit) a file without a time column is read too:
``Measurements.time`` is then None.

A column without a unit is taken to be in the model's unit. Data whose scale is
implausible for that unit -- the usual sign of a unit left out of the header, such as x
in metres read as um -- are refused with a ValueError that names the likely unit and the
header to write (``PLAUSIBLE`` holds the ranges).

``write_measurements(path, time, v, x)`` writes the form read back here, with the header
``time [s],v [A],x [um]``.
"""
from __future__ import annotations

import csv
import os
import re
import warnings
from dataclasses import dataclass
from typing import Dict, Optional

import numpy as np

__all__ = ["Measurements", "read_measurements", "write_measurements", "uniform_sample_time",
           "UNITS", "PLAUSIBLE"]

#: column -> {unit as written in a header: factor to the model's unit}
UNITS: Dict[str, Dict[str, float]] = {
    "time": {"s": 1.0, "ms": 1e-3, "us": 1e-6, "µs": 1e-6, "μs": 1e-6},
    "v": {"a": 1.0, "ma": 1e-3, "ua": 1e-6, "µa": 1e-6, "μa": 1e-6},
    "x": {"m": 1e6, "mm": 1e3, "um": 1.0, "µm": 1.0, "μm": 1.0, "micron": 1.0, "nm": 1e-3},
}
_MODEL_UNIT = {"time": "s", "v": "A", "x": "um"}

#: column -> ((smallest, largest) plausible max |value| in the model's unit, the unit a
#: value below / above suggests). A magnetostrictive actuator moves 0.05 um to 10 mm and
#: is driven with up to 100 A; a sample time of 0.5 s or more is far slower than its
#: dynamics (only a warning: a quasi-static test may be sampled that slowly).
PLAUSIBLE = {
    "x": ((0.05, 1e4), ("m", "nm")),
    "v": ((0.0, 100.0), (None, "mA")),
    "time": ((0.0, 0.5), (None, "ms")),
}
_HEADER = re.compile(r"^\s*([^\[\(]*?)\s*(?:[\[\(]\s*([^\]\)]*?)\s*[\]\)])?\s*$")


@dataclass(frozen=True)
class Measurements:
    """Samples in the model's units: time (s), v (A), x (um); v[k] is the current applied
    from time[k] on, x[k] the displacement measured at time[k].

    units: the unit each column had in the file (the model's unit when none was given).
    time is None for a file read without a time column (quasi-static data)."""

    time: Optional[np.ndarray]
    v: np.ndarray
    x: np.ndarray
    units: Dict[str, str]

    def __len__(self) -> int:
        return int(self.v.size)


def _sniff(header: str) -> str:
    try:
        return csv.Sniffer().sniff(header, delimiters=",;\t").delimiter
    except csv.Error:
        return ","  # one column, or nothing to tell: the default


def _column(name: str, path) -> "tuple[str, Optional[str]]":
    m = _HEADER.match(name.strip().strip('"').strip("'"))
    if not m:
        return name.strip().lower(), None
    return m.group(1).lower(), (m.group(2) or None)


def _factor(column: str, unit: Optional[str], path) -> float:
    if unit is None:
        return 1.0
    key = unit.strip().lower()
    if key not in UNITS[column]:
        known = ", ".join(sorted({u for u in UNITS[column] if u.isascii()}))
        raise ValueError(f"{path}: column {column!r}: unit [{unit}] is not known "
                         f"(known: {known})")
    return UNITS[column][key]


def _check_scale(column: str, values: np.ndarray, unit_given: bool, path) -> None:
    (low, high), (small_unit, large_unit) = PLAUSIBLE[column]
    if column == "time":
        steps = np.diff(values)
        peak, what = (float(np.median(steps)) if steps.size else 0.0), "the sample step"
    else:
        peak, what = float(np.max(np.abs(values))), f"max |{column}|"
    if peak == 0.0 or low <= peak <= high:
        return
    unit = _MODEL_UNIT[column]
    likely = small_unit if peak < low else large_unit
    message = (f"{path}: column {column!r}: {what} = {peak:.3g} {unit} is implausible for "
               f"an actuator (expected {low:g} to {high:g} {unit})")
    if unit_given:
        warnings.warn(f"{message}; check the unit in the header", stacklevel=3)
        return
    message += (f"; the column has no unit and is read in {unit}: if it is in {likely}, "
                f"write the unit in the header, e.g. '{column} [{likely}]'")
    if column == "time":
        warnings.warn(message, stacklevel=3)
        return
    raise ValueError(message)


def _trimmed(fields):
    """The fields without empty ones at the end (a delimiter ending each line, as some
    lab software writes)."""
    while fields and not fields[-1].strip():
        fields = fields[:-1]
    return fields


def _matches(wanted: str, raw: str) -> bool:
    """Whether the header column ``raw`` is the one named ``wanted``: the same name in any
    case, and the same unit when ``wanted`` gives one."""
    name, unit = _column(wanted, None)
    have, have_unit = _column(raw, None)
    return name == have and (unit is None or unit.lower() == (have_unit or "").lower())


def _locate(header, wanted: Dict[str, str], path) -> Dict[str, "tuple[int, Optional[str]]"]:
    """role -> (column index, unit in the header) for each role whose column is found;
    ValueError for a column named twice."""
    columns: Dict[str, "tuple[int, Optional[str]]"] = {}
    for role, name in wanted.items():
        hits = [j for j, raw in enumerate(header) if _matches(name, raw)]
        if len(hits) > 1:
            raise ValueError(f"{path}: column {name!r} appears twice in the header")
        if hits:
            columns[role] = (hits[0], _column(header[hits[0]], path)[1])
    return columns


def read_measurements(path: "str | os.PathLike", *, time_col: Optional[str] = None,
                      v_col: Optional[str] = None, x_col: Optional[str] = None,
                      require_time: bool = True) -> Measurements:
    """Read (time, v, x) from the CSV at ``path`` (module docstring); ValueError naming
    the column or row to fix.

    Parameters
    ----------
    time_col, v_col, x_col : str, optional
        The header's name of each column when it is not time, v, x (with or without its
        bracketed unit, any case), e.g. ``"Current"`` for ``Current [A]``.
    require_time : bool
        False: a file without a time column is read (time None), for a quasi-static fit.
    """
    with open(path, encoding="utf-8-sig", newline="") as fh:
        text = fh.read()
    lines = text.splitlines()
    if not lines or not lines[0].strip():
        raise ValueError(f"{path}: empty file; expected a header row naming time, v, x")
    delim = _sniff(lines[0])
    header = _trimmed(next(csv.reader([lines[0]], delimiter=delim)))
    wanted = {"time": time_col or "time", "v": v_col or "v", "x": x_col or "x"}
    columns = _locate(header, wanted, path)
    optional = () if require_time or time_col is not None else ("time",)
    missing = [n for n in UNITS if n not in columns and n not in optional]
    if missing:
        role = missing[0]
        what = repr(wanted[role]) + ("" if wanted[role] == role else f" (for {role})")
        raise ValueError(f"{path}: no column {what} in the header ({delim!r}-separated: "
                         f"{', '.join(h.strip() for h in header)}); name the columns time, "
                         "v, x (any case, optional unit as in 'x [um]') or say which is which "
                         "with --time-col, --v-col, --x-col (read_measurements(time_col=..., "
                         "v_col=..., x_col=...)); quasi-static data need no time column "
                         "(--quasi-static)")
    columns = {role: columns[role] for role in UNITS if role in columns}
    decimal_comma = delim != ","
    rows = []
    for k, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        fields = _trimmed(next(csv.reader([line], delimiter=delim)))
        if len(fields) != len(header):
            raise ValueError(f"{path}: line {k}: {len(fields)} fields, the header has "
                             f"{len(header)}")
        try:
            rows.append([float(fields[j].strip().replace(",", ".") if decimal_comma
                               else fields[j]) for j, _ in columns.values()])
        except ValueError:
            raise ValueError(f"{path}: line {k}: not a number in columns "
                             f"{', '.join(columns)}: {line.strip()!r}") from None
    if not rows:
        raise ValueError(f"{path}: no data rows after the header")
    data = np.array(rows, dtype=np.float64)
    bad = np.argwhere(~np.isfinite(data))
    if bad.size:
        k, j = bad[0]
        raise ValueError(f"{path}: data row {k + 1}: column {list(columns)[j]!r} is not finite")
    out, units = {"time": None}, {}
    for j, (name, (_col, unit)) in enumerate(columns.items()):
        out[name] = data[:, j] * _factor(name, unit, path)
        units[name] = unit if unit is not None else _MODEL_UNIT[name]
        _check_scale(name, out[name], unit is not None, path)
    return Measurements(time=out["time"], v=out["v"], x=out["x"], units=units)


def uniform_sample_time(time: np.ndarray, where="time") -> float:
    """The sample time of a uniformly sampled, increasing time column (s); ValueError
    naming ``where`` otherwise."""
    steps = np.diff(np.asarray(time, dtype=float))
    if len(steps) == 0 or not np.all(steps > 0):
        raise ValueError(f"{where}: the time column must increase")
    dt = float(np.mean(steps))
    if np.max(np.abs(steps - dt)) > 1e-6 * dt:
        raise ValueError(f"{where}: the time column is not uniformly sampled "
                         f"(steps {steps.min():.6g} .. {steps.max():.6g} s); resample it "
                         "or fit quasi-statically")
    return dt


def write_measurements(path: "str | os.PathLike", time, v, x, fmt: str = "%.10g") -> None:
    """Write (time in s, v in A, x in um) with the header ``time [s],v [A],x [um]``."""
    data = np.column_stack([np.asarray(a, dtype=float) for a in (time, v, x)])
    np.savetxt(path, data, delimiter=",", header="time [s],v [A],x [um]", comments="", fmt=fmt)
