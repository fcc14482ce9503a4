"""From measurements to a parameter file: ``fit_actuator(measurements)`` runs the
identification (``aspifmu.identify``) on the structure the data call for, validates it on
data the fit did not see (aspifmu.verdict) and returns the ``ActuatorParameters`` that
``aspifmu identify DATA.csv --out PARAMS.json`` writes.
"""
from __future__ import annotations

import math
import os
import warnings
from typing import List, Optional, Sequence, Tuple

import numpy as np

from . import _core
from .csvio import Measurements, read_measurements, uniform_sample_time
from .fitting import DEFAULT_P0_MIN, IdentificationReport, identify
from .operators import hysteresis
from .paramfile import LIMIT_MARGIN, ActuatorParameters
from .saturation import fit_R1
from .structure import DEFAULT_N_PLAY, given_structure, structure_for_range
from .verdict import HOLDOUT_FRACTION, THRESHOLD_PERCENT, eq87_error, family_mismatch, judge

__all__ = ["fit_actuator", "fit_csv", "read_records", "tau_note"]

_FLAG_WARNINGS = {
    "tau_at_bound": "tau ended at a bound of its search range (widen it: --tau-min/--tau-max, "
                    "tau_bounds)",
    "p0_at_bound": "p0 ended at its lower bound: the data do not support a linear term "
                   "(check the units, try other thresholds)",
    "saturation_active": "the saturation bound R1 was reached: the fit is not exact there",
    "monotone_bound": "g1 was held at the bound that keeps the model increasing over the "
                      "data's currents (the fit alone folded back inside them; "
                      "aspifmu.monotone)",
}


def tau_note(rep: IdentificationReport) -> str:
    """What a tau that is not identifiable means (report.tau_identifiable False)."""
    from .tau_profile import IDENTIFIABLE_RATIO

    lo, hi = rep.tau_interval
    why = (f"spans a factor {hi / lo:.3g} > {IDENTIFIABLE_RATIO:g}" if hi / lo > IDENTIFIABLE_RATIO
           else "reaches a bound of the search (--tau-min/--tau-max)")
    return (f"tau is not identifiable from these data: its interval [{lo:.4g}, {hi:.4g}] s "
            f"{why}; the lag and the hysteresis are not told apart (record a signal of "
            "'aspifmu excite', docs/excitation.md)")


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


def _split(records: List[Measurements], validate: List[Measurements], names: List[str]):
    """(records to fit, records to validate on, what was held out, where the validation
    part of a single record begins or None): aspifmu.verdict's split."""
    if validate:
        return records, validate, "the --validate files", None
    if len(records) > 1:
        return records[:-1], records[-1:], f"the last record ({names[-1]})", None
    d = records[0]
    k = len(d) - max(1, int(round(HOLDOUT_FRACTION * len(d))))
    head = Measurements(time=None if d.time is None else d.time[:k], v=d.v[:k], x=d.x[:k],
                        units=d.units)
    return [head], records, (f"the last {HOLDOUT_FRACTION:.0%} of the record (samples {k} "
                             f"to {len(d) - 1})"), k


def _predict(aspi, tau, dt, v, x0) -> np.ndarray:
    u = hysteresis(aspi, v)
    return u if dt is None else _core.filter_first_order(dt, tau, x0, u)


def _validation_error(aspi, rep, dt, held: List[Measurements], tail: Optional[int],
                      scale: float) -> float:
    """eq. 87 on the held-out data: a single record's tail after the model ran through
    the whole record, or each held-out record from its own initial state (operators from
    memory 0, the lag from the record's first measured displacement), warm-ups left out."""
    if tail is not None:
        d = held[0]
        pred = _predict(aspi, rep.tau, dt, d.v, rep.x0 or 0.0)
        return float(100.0 * np.max(np.abs(d.x[tail:] - pred[tail:])) / scale)
    preds = [_predict(aspi, rep.tau, dt, d.v, float(d.x[0])) for d in held]
    starts = np.cumsum([0] + [len(d) for d in held[:-1]]).tolist()
    return eq87_error(np.concatenate([d.x for d in held]), np.concatenate(preds), scale,
                      starts, dt, rep.tau)


def fit_actuator(data, r: Optional[Sequence[float]] = None,
                 c: Optional[Sequence[float]] = None, n_play: int = DEFAULT_N_PLAY,
                 quasi_static: bool = False, source: str = "",
                 extra_warnings: Sequence[str] = (), validate=None,
                 threshold: float = THRESHOLD_PERCENT,
                 tau_bounds: Optional[Tuple[float, float]] = None
                 ) -> Tuple[ActuatorParameters, IdentificationReport]:
    """Identify the actuator behind ``data``: aspifmu.csvio.Measurements, or a list of
    them, several records fitted with one set of weights and one tau, each from its own
    initial state (aspifmu.records); validate the fit on data it did not see and record
    the verdict (aspifmu.verdict).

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
        Recorded in the file (e.g. the CSV's name; several records: their names joined
        by ", ").
    extra_warnings : sequence of str
        Recorded in ``fit["warnings"]`` too (e.g. those raised while reading the CSV).
    validate : Measurements or list of them, optional
        Data held out for validation; by default the last record, or the last fifth of
        a single record (aspifmu.verdict), which the fit then does not see.
    threshold : float
        The validation error (eq. 87, %) up to which the model explains the data.
    tau_bounds : (float, float), optional
        The search range of tau in s (default: identify's, 1e-4 .. 10 s).

    Returns
    -------
    (ActuatorParameters, IdentificationReport of the fit)
    """
    records = _records(data)
    held_given = [] if validate is None else _records(validate)
    threshold = float(threshold)
    if not (math.isfinite(threshold) and threshold > 0.0):
        raise ValueError(f"threshold = {threshold:g}: the verdict's threshold must be a "
                         "percentage > 0")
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
    dt = None if quasi_static else _sample_time(records + held_given,
                                                names + ["--validate"] * len(held_given))
    fitted, held, held_out, tail = _split(records, held_given, names)
    many = len(fitted) > 1
    v = [d.v for d in fitted] if many else fitted[0].v
    x = [d.x for d in fitted] if many else fitted[0].x
    # the controller's vMax = min(v_max, LIMIT_MARGIN v+) must reach the data's v_max
    aspi, rep = identify(v, x, np.array(structure.r), np.array(structure.c), dt=dt,
                         monotone_to=hi / LIMIT_MARGIN if hi > 0.0 else None,
                         **({} if tau_bounds is None else {"tau_bounds": tau_bounds}))
    aspi, rep, r1_fitted = fit_R1(aspi, rep, [d.v for d in fitted], [d.x for d in fitted], dt,
                                  DEFAULT_P0_MIN, hi / LIMIT_MARGIN if hi > 0.0 else None)
    scale = max(float(np.max(np.abs(d.x))) for d in records + held_given)
    validation_error = _validation_error(aspi, rep, dt, held, tail, scale)
    verdict, reasons = judge(validation_error, rep.model_error_percent, threshold,
                             getattr(rep, "tau_identifiable", None), scale,
                             family_mismatch(np.concatenate([d.v for d in records]),
                                             np.concatenate([d.x for d in records])),
                             quasi_static=dt is None)
    notes: List[str] = list(extra_warnings)
    notes += [text for flag, text in _FLAG_WARNINGS.items() if getattr(rep, flag)
              and not (r1_fitted and flag == "saturation_active")]
    if r1_fitted:
        notes.append(f"the data saturate: R1 = {aspi.R1:.4g} um fitted, tau kept from the fit "
                     "without saturation (aspifmu.saturation)")
    if rep.tau_identifiable is False:
        notes.append(tau_note(rep))
    fit = {"model_error_percent": rep.model_error_percent, "rms_error": rep.rms_error,
           "rms_error_percent": rep.rms_error_percent, "residual_norm": rep.residual_norm,
           "n_samples": rep.n_samples, "n_records": len(fitted), "x0": rep.x0,
           "validation_error_percent": validation_error, "validation": held_out,
           "n_validation_samples": (len(held[0]) - tail if tail is not None
                                    else sum(len(d) for d in held)),
           "verdict_threshold_percent": threshold, "verdict": verdict,
           "verdict_reasons": reasons, "R1_fitted": r1_fitted, "warnings": notes}
    if rep.tau is not None:
        fit["tau_identifiable"] = bool(rep.tau_identifiable)
    if rep.x0_records is not None:
        fit["x0_records"] = rep.x0_records
    params = ActuatorParameters(aspi=aspi, tau=rep.tau, sample_time=dt,
                                current_range=(lo, hi), structure=structure.to_dict(),
                                fit=fit, source=source, tau_interval=rep.tau_interval)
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
            x_col: Optional[str] = None, validate: Sequence = (),
            **kwargs) -> Tuple[ActuatorParameters, IdentificationReport]:
    """read the CSV at ``path`` (or each of a list of paths, one record each) with
    read_measurements(time_col=..., v_col=..., x_col=...), and the ``validate`` CSVs
    (held out for validation), then fit_actuator; a quasi-static fit needs no time
    column. Warnings raised while reading are re-issued
    and recorded in the file's fit summary."""
    paths = [path] if isinstance(path, (str, os.PathLike)) else list(path)
    columns = {"quasi_static": kwargs.get("quasi_static", False), "time_col": time_col,
               "v_col": v_col, "x_col": x_col}
    records, notes = read_records(paths, **columns)
    held = None
    if validate:
        held, more = read_records(validate, **columns)
        notes += more
    source = ", ".join(os.path.basename(os.fspath(p)) for p in paths)
    return fit_actuator(records, source=source, extra_warnings=notes, validate=held, **kwargs)
