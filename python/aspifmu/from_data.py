"""From measurements to a parameter file: ``fit_actuator(measurements)`` runs the
identification (``aspifmu.identify``) on the structure the data call for and returns the
``ActuatorParameters`` that ``aspifmu identify DATA.csv --out PARAMS.json`` writes.
"""
from __future__ import annotations

import os
import warnings
from typing import List, Optional, Sequence, Tuple

import numpy as np

from .csvio import Measurements, read_measurements, uniform_sample_time
from .fitting import IdentificationReport, identify
from .paramfile import ActuatorParameters
from .structure import DEFAULT_N_PLAY, given_structure, structure_for_range

__all__ = ["fit_actuator", "fit_csv", "read_records"]

_FLAG_WARNINGS = {
    "tau_at_bound": "tau ended at a bound of its search range (widen tau_bounds)",
    "p0_at_bound": "p0 ended at its lower bound: the data do not support a linear term "
                   "(check the units, try other thresholds)",
    "saturation_active": "the saturation bound R1 was reached: the fit is not exact there",
}


def _records(data) -> List[Measurements]:
    records = [data] if isinstance(data, Measurements) else list(data)
    if not records or not all(isinstance(d, Measurements) for d in records):
        raise ValueError("data: give Measurements (aspifmu.csvio) or a list of them")
    return records


def _sample_time(records: Sequence[Measurements], names: Sequence[str]) -> float:
    """The one sample time of every record (ValueError naming the record that differs)."""
    dts = []
    for d, name in zip(records, names, strict=True):
        if d.time is None:
            raise ValueError(f"{name}: no time column; give one (--time-col) or fit "
                             "quasi-statically (--quasi-static)")
        dts.append(uniform_sample_time(d.time, name or "time"))
    for dt, name in zip(dts, names, strict=True):
        if abs(dt - dts[0]) > 1e-6 * dts[0]:
            raise ValueError(f"{name}: sample time {dt:.6g} s differs from the first "
                             f"record's {dts[0]:.6g} s; one tau is fitted to records of one "
                             "sample time: resample them or fit quasi-statically")
    return dts[0]


def fit_actuator(data, r: Optional[Sequence[float]] = None,
                 c: Optional[Sequence[float]] = None, n_play: int = DEFAULT_N_PLAY,
                 quasi_static: bool = False, source: str = "",
                 extra_warnings: Sequence[str] = ()) -> Tuple[ActuatorParameters,
                                                               IdentificationReport]:
    """Identify the actuator behind ``data``: aspifmu.csvio.Measurements, or a list of
    them, several records fitted with one set of weights and one tau, each from its own
    initial state (aspifmu.records).

    Parameters
    ----------
    r, c : sequence of float, optional
        Play thresholds (A) and shift slopes; each one not given is chosen from the
        data's current range by aspifmu.structure.structure_for_range (n_play plays).
    quasi_static : bool
        Fit without dynamics (no tau); otherwise the sample time comes from the time
        column, which must be uniform (and the same in every record), and tau is
        identified with the weights.
    source : str
        Recorded in the file (e.g. the CSV's name).
    extra_warnings : sequence of str
        Recorded in ``fit["warnings"]`` too (e.g. those raised while reading the CSV).

    Returns
    -------
    (ActuatorParameters, IdentificationReport)
    """
    records = _records(data)
    names = source.split(", ") if len(source.split(", ")) == len(records) else \
        [f"record {i + 1}" for i in range(len(records))]
    lo = min(float(np.min(d.v)) for d in records)
    hi = max(float(np.max(d.v)) for d in records)
    rule = structure_for_range(lo, hi, n_play=n_play)
    if r is None and c is None:
        structure = rule
    else:
        structure = given_structure(rule.r if r is None else r, rule.c if c is None else c,
                                    lo, hi)
    dt = None if quasi_static else _sample_time(records, names)
    many = len(records) > 1
    v = [d.v for d in records] if many else records[0].v
    x = [d.x for d in records] if many else records[0].x
    aspi, rep = identify(v, x, np.array(structure.r), np.array(structure.c), dt=dt)
    notes: List[str] = list(extra_warnings)
    notes += [text for flag, text in _FLAG_WARNINGS.items() if getattr(rep, flag)]
    fit = {"model_error_percent": rep.model_error_percent, "rms_error": rep.rms_error,
           "rms_error_percent": rep.rms_error_percent, "residual_norm": rep.residual_norm,
           "n_samples": rep.n_samples, "n_records": len(records), "x0": rep.x0,
           "warnings": notes}
    if rep.x0_records is not None:
        fit["x0_records"] = rep.x0_records
    params = ActuatorParameters(aspi=aspi, tau=rep.tau, sample_time=dt,
                                current_range=(lo, hi), structure=structure.to_dict(),
                                fit=fit, source=source)
    return params, rep


def read_records(paths: Sequence["str | os.PathLike"], *, quasi_static: bool = False,
                 **columns) -> Tuple[List[Measurements], List[str]]:
    """read_measurements of each path (columns: time_col, v_col, x_col; a quasi-static
    fit needs no time column); the warnings raised while reading are re-issued and
    returned as text."""
    records, notes = [], []
    for path in paths:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            records.append(read_measurements(path, require_time=not quasi_static, **columns))
        for w in caught:
            warnings.warn(w.message, w.category, stacklevel=3)
            notes.append(str(w.message))
    return records, notes


def fit_csv(path, *, time_col: Optional[str] = None, v_col: Optional[str] = None,
            x_col: Optional[str] = None, **kwargs) -> Tuple[ActuatorParameters,
                                                           IdentificationReport]:
    """read the CSV at ``path`` (or each of a list of paths, one record each) with
    read_measurements(time_col=..., v_col=..., x_col=...), then fit_actuator; a
    quasi-static fit needs no time column. Warnings raised while reading are re-issued
    and recorded in the file's fit summary."""
    paths = [path] if isinstance(path, (str, os.PathLike)) else list(path)
    records, notes = read_records(paths, quasi_static=kwargs.get("quasi_static", False),
                                  time_col=time_col, v_col=v_col, x_col=x_col)
    source = ", ".join(os.path.basename(os.fspath(p)) for p in paths)
    return fit_actuator(records, source=source, extra_warnings=notes, **kwargs)
