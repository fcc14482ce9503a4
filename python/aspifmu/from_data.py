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

__all__ = ["fit_actuator", "fit_csv"]

_FLAG_WARNINGS = {
    "tau_at_bound": "tau ended at a bound of its search range (widen tau_bounds)",
    "p0_at_bound": "p0 ended at its lower bound: the data do not support a linear term "
                   "(check the units, try other thresholds)",
    "saturation_active": "the saturation bound R1 was reached: the fit is not exact there",
}


def fit_actuator(data: Measurements, r: Optional[Sequence[float]] = None,
                 c: Optional[Sequence[float]] = None, n_play: int = DEFAULT_N_PLAY,
                 quasi_static: bool = False, source: str = "",
                 extra_warnings: Sequence[str] = ()) -> Tuple[ActuatorParameters,
                                                               IdentificationReport]:
    """Identify the actuator behind ``data`` (aspifmu.csvio.Measurements).

    Parameters
    ----------
    r, c : sequence of float, optional
        Play thresholds (A) and shift slopes; each one not given is chosen from the
        data's current range by aspifmu.structure.structure_for_range (n_play plays).
    quasi_static : bool
        Fit without dynamics (no tau); otherwise the sample time comes from the time
        column, which must be uniform, and tau is identified with the weights.
    source : str
        Recorded in the file (e.g. the CSV's name).
    extra_warnings : sequence of str
        Recorded in ``fit["warnings"]`` too (e.g. those raised while reading the CSV).

    Returns
    -------
    (ActuatorParameters, IdentificationReport)
    """
    lo, hi = float(np.min(data.v)), float(np.max(data.v))
    rule = structure_for_range(lo, hi, n_play=n_play)
    if r is None and c is None:
        structure = rule
    else:
        structure = given_structure(rule.r if r is None else r, rule.c if c is None else c,
                                    lo, hi)
    dt = None if quasi_static else uniform_sample_time(data.time, "time")
    aspi, rep = identify(data.v, data.x, np.array(structure.r), np.array(structure.c), dt=dt)
    notes: List[str] = list(extra_warnings)
    notes += [text for flag, text in _FLAG_WARNINGS.items() if getattr(rep, flag)]
    fit = {"model_error_percent": rep.model_error_percent, "rms_error": rep.rms_error,
           "rms_error_percent": rep.rms_error_percent, "residual_norm": rep.residual_norm,
           "n_samples": rep.n_samples, "x0": rep.x0, "warnings": notes}
    params = ActuatorParameters(aspi=aspi, tau=rep.tau, sample_time=dt,
                                current_range=(lo, hi), structure=structure.to_dict(),
                                fit=fit, source=source)
    return params, rep


def fit_csv(path: "str | os.PathLike", *, time_col: Optional[str] = None,
            v_col: Optional[str] = None, x_col: Optional[str] = None,
            **kwargs) -> Tuple[ActuatorParameters, IdentificationReport]:
    """read_measurements(path, time_col=..., v_col=..., x_col=...) then fit_actuator; a
    quasi-static fit needs no time column. Warnings raised while reading are re-issued
    and recorded in the file's fit summary."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        data = read_measurements(path, time_col=time_col, v_col=v_col, x_col=x_col,
                                 require_time=not kwargs.get("quasi_static", False))
    for w in caught:
        warnings.warn(w.message, w.category, stacklevel=2)
    return fit_actuator(data, source=os.path.basename(os.fspath(path)),
                        extra_warnings=[str(w.message) for w in caught], **kwargs)
