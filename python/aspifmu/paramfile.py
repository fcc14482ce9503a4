"""The parameter file: everything that parameterises both FMUs for one actuator
(docs/parameter-file.md).

``ActuatorParameters`` holds the ASPI hysteresis model (an ``AspiParameters``), the time
constant tau when it was identified, the data's sample time, the model structure and how
it was chosen, the current range of the data and a summary of the fit. It is what
``aspifmu identify`` writes and ``aspifmu build --params`` / ``aspifmu simulate --params``
read. Loading validates every field by name (ValueError naming it).

From it follow the FMUs' defaults: ``plant_start_values()`` (the actuator as a digital
twin), ``controller_start_values()`` (the estimated model, ``tauModel`` = tau and the
current limits of ``current_limits()``) and ``default_step()``.
"""
from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from typing import Any, Dict, Optional, Tuple

import numpy as np

from .params import AspiParameters, start_values
from .verdict import DOES_NOT_EXPLAIN, EXPLAINS

__all__ = ["ActuatorParameters", "FORMAT", "VERSION", "STEP_PER_TAU", "LIMIT_MARGIN",
           "monotone_limit", "nice_step"]

FORMAT = "aspifmu.ActuatorParameters"
VERSION = 1
#: default communication step h <= tau / STEP_PER_TAU (docs/timescale.md: the sampled
#: loop's stability limit on h / tau, with margin)
STEP_PER_TAU = 20.0
#: current limits stay this fraction inside the model's monotone range
LIMIT_MARGIN = 0.95
_FIT_FIELDS = {"model_error_percent": float, "rms_error": float, "rms_error_percent": float,
               "residual_norm": float, "n_samples": int, "n_records": int,
               "x0": (float, type(None)), "x0_records": list, "warnings": list,
               "validation_error_percent": float, "validation": str,
               "n_validation_samples": int, "verdict_threshold_percent": float,
               "verdict": str, "verdict_reasons": list, "R1_fitted": bool, "tau_identifiable": (bool, type(None))}
_STRUCTURE_FIELDS = {"kind": str, "n_play": int, "n_shift": int, "rule": str,
                     "description": str}
_FIELDS = ("format", "version", "aspi", "tau", "tau_interval", "sample_time", "structure",
           "current_range", "fit", "source")


def monotone_limit(aspi: AspiParameters) -> float:
    """Largest current (A) below which the model increases for every memory state, from
    docs/model.md §2: just after a reversal at v > 0 only p0, the shifts with c >= 1
    (linear there, slope c) and g act, slope p0 + sum q_j c_j - 2 g1 v; below zero every
    memory state gives a positive slope. inf when g1 = 0."""
    slope0 = aspi.p0 + float(np.sum(aspi.q[aspi.c >= 1.0] * aspi.c[aspi.c >= 1.0]))
    return math.inf if aspi.g1 <= 0.0 else slope0 / (2.0 * aspi.g1)


def nice_step(limit: float) -> float:
    """The largest 1, 2 or 5 times a power of ten that is <= limit."""
    exp = math.floor(math.log10(limit))
    for mant in (5.0, 2.0, 1.0):
        h = mant * 10.0 ** exp
        if h <= limit * (1 + 1e-12):
            return float(f"{h:.1e}")
    return float(f"{10.0 ** exp:.1e}")


def _number(value: Any, name: str, positive: bool = False, optional: bool = False):
    if value is None and optional:
        return None
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value) or (positive and value <= 0.0):
        raise ValueError(f"{name} = {value}: must be finite{' and > 0' if positive else ''}")
    return value


def _typed_dict(data: Any, spec: Dict[str, Any], name: str) -> Dict[str, Any]:
    if not isinstance(data, dict):
        raise ValueError(f"{name}: expected an object with fields {', '.join(spec)}")
    for key, value in data.items():
        if key not in spec:
            raise ValueError(f"{name}.{key}: unknown field (known: {', '.join(spec)})")
        kind = spec[key]
        ok = isinstance(value, kind) and not (isinstance(value, bool) and kind in (int, float))
        if kind is float or (isinstance(kind, tuple) and float in kind):
            ok = ok or (isinstance(value, int) and not isinstance(value, bool))
        if not ok:
            raise ValueError(f"{name}.{key}: expected {getattr(kind, '__name__', kind)}, "
                             f"got {value!r}")
    return dict(data)


@dataclass(frozen=True, eq=False)
class ActuatorParameters:
    """One actuator as both FMUs need it (module docstring).

    Attributes
    ----------
    aspi : AspiParameters
        The hysteresis model u = Pi[v] (docs/model.md §2).
    tau : float or None
        Time constant of tau dx/dt = -x + u in s; None when not identified (a
        quasi-static fit): the FMUs then keep their default 0.1 s.
    sample_time : float or None
        Sample time of the data in s (None: quasi-static fit).
    current_range : (float, float)
        Smallest and largest current in the data, A.
    structure : dict
        ``kind`` ("aspi"), ``n_play``, ``n_shift``, ``rule`` ("range": chosen from the
        current range, aspifmu.structure; "given": by the user) and its ``description``.
    fit : dict
        ``model_error_percent`` (eq. 87), ``rms_error`` (um), ``rms_error_percent``,
        ``residual_norm``, ``n_samples``, ``x0`` (um), ``warnings`` (list of str).
    source : str
        Where the data came from (file name), informative only.
    tau_interval : (float, float) or None
        [tau_lo, tau_hi] in s, the interval of tau its identification allows
        (aspifmu.tau_profile); None when not known. ``fit["tau_identifiable"]`` says
        whether it is narrow enough to count.
    """

    aspi: AspiParameters
    tau: Optional[float]
    sample_time: Optional[float]
    current_range: Tuple[float, float]
    structure: Dict[str, Any] = field(default_factory=dict)
    fit: Dict[str, Any] = field(default_factory=dict)
    source: str = ""
    tau_interval: Optional[Tuple[float, float]] = None

    def __post_init__(self):
        if not isinstance(self.aspi, AspiParameters):
            raise ValueError(f"aspi: expected AspiParameters, got {type(self.aspi).__name__}")
        object.__setattr__(self, "tau", _number(self.tau, "tau", positive=True, optional=True))
        object.__setattr__(self, "sample_time", _number(self.sample_time, "sample_time",
                                                        positive=True, optional=True))
        if self.tau_interval is not None:
            band = self.tau_interval
            if self.tau is None or not isinstance(band, (list, tuple)) or len(band) != 2:
                raise ValueError(f"tau_interval: expected [tau_lo, tau_hi] in s around tau, "
                                 f"got {band!r}")
            t_lo, t_hi = (_number(b, "tau_interval", positive=True) for b in band)
            if not t_lo <= self.tau <= t_hi:
                raise ValueError(f"tau_interval = [{t_lo:g}, {t_hi:g}]: must hold tau = "
                                 f"{self.tau:g} s")
            object.__setattr__(self, "tau_interval", (t_lo, t_hi))
        rng = self.current_range
        if not isinstance(rng, (list, tuple)) or len(rng) != 2:
            raise ValueError(f"current_range: expected [v_min, v_max] in A, got {rng!r}")
        lo, hi = (_number(x, "current_range") for x in rng)
        if not lo < hi:
            raise ValueError(f"current_range = [{lo:g}, {hi:g}]: need v_min < v_max (A)")
        object.__setattr__(self, "current_range", (lo, hi))
        object.__setattr__(self, "structure", _typed_dict(self.structure, _STRUCTURE_FIELDS,
                                                          "structure"))
        object.__setattr__(self, "fit", _typed_dict(self.fit, _FIT_FIELDS, "fit"))
        if self.fit.get("verdict", EXPLAINS) not in (EXPLAINS, DOES_NOT_EXPLAIN):
            raise ValueError(f"fit.verdict = {self.fit['verdict']!r}: expected "
                             f"{EXPLAINS!r} or {DOES_NOT_EXPLAIN!r}")
        for key, n in (("n_play", self.aspi.n_play), ("n_shift", self.aspi.n_shift)):
            if key in self.structure and self.structure[key] != n:
                raise ValueError(f"structure.{key} = {self.structure[key]}: the model has {n}")
        if not isinstance(self.source, str):
            raise ValueError(f"source: expected a string, got {self.source!r}")

    # -- what the FMUs get -------------------------------------------------------------
    def current_limits(self) -> Tuple[float, float]:
        """(vMin, vMax) of the controller: the data's current range, cut to
        LIMIT_MARGIN of the model's monotone range (monotone_limit)."""
        lo, hi = self.current_range
        return lo, min(hi, LIMIT_MARGIN * monotone_limit(self.aspi))

    @property
    def tau_identifiable(self) -> bool:
        """True when tau was identified and its fit did not find it unidentifiable."""
        return self.tau is not None and self.fit.get("tau_identifiable") is not False

    def default_step(self) -> float:
        """Communication step for the FMUs' DefaultExperiment: nice_step(tau /
        STEP_PER_TAU) (tau = 0.1 s when not identified), except where that is below the
        data's sample time and tau is not identifiable: the data's sample time then
        (nice_step of it), a tau the data do not determine being no reason for a finer
        step than they were taken with. step_note() says why a step is below it."""
        step = nice_step((0.1 if self.tau is None else self.tau) / STEP_PER_TAU)
        if self.sample_time is not None and step < self.sample_time and \
                not self.tau_identifiable:
            step = nice_step(self.sample_time)
        return step

    def step_note(self) -> Optional[str]:
        """Why default_step() lies below the data's sample time (None when it does not)."""
        step = self.default_step()
        if self.sample_time is None or step >= self.sample_time * (1 - 1e-12):
            return None
        if self.tau_identifiable:
            return (f"default step {step:g} s is below the data's sample time "
                    f"{self.sample_time:g} s: the identified tau = {self.tau:.4g} s needs "
                    f"a step <= tau/{STEP_PER_TAU:g} for a stable sampled loop "
                    "(docs/timescale.md)")
        return (f"default step {step:g} s is below the data's sample time "
                f"{self.sample_time:g} s: nice_step rounds it down to 1, 2 or 5 times a "
                "power of ten")

    def plant_start_values(self) -> Dict[str, Any]:
        """AspiActuator start values that make it this actuator (its digital twin)."""
        out = start_values(self.aspi)
        if self.tau is not None:
            out["tau"] = self.tau
        return out

    def tau_min(self) -> Optional[float]:
        """The smallest tau the identification allows (the lower end of tau_interval, for
        the controller's tauMin; docs/timescale.md section 4), or None without a tau or an
        interval, and when tau is not identifiable (fit.tau_identifiable false: an interval
        that wide, or at a bound of the search, is no bound on the actuator's tau)."""
        if self.tau is None or self.tau_interval is None or not self.tau_identifiable:
            return None
        return min(self.tau_interval[0], self.tau)

    def controller_start_values(self) -> Dict[str, Any]:
        """AspiController start values: this model, tauModel = tau, tauMin = tau_min()
        when there is one, and current_limits()."""
        out = start_values(self.aspi)
        if self.tau is not None:
            out["tauModel"] = self.tau
        if self.tau_min() is not None:
            out["tauMin"] = self.tau_min()
        out["vMin"], out["vMax"] = self.current_limits()
        return out

    # -- JSON --------------------------------------------------------------------------
    def to_dict(self) -> Dict[str, Any]:
        return {"format": FORMAT, "version": VERSION, "aspi": self.aspi.to_dict(),
                "tau": self.tau,
                "tau_interval": None if self.tau_interval is None else list(self.tau_interval),
                "sample_time": self.sample_time,
                "structure": dict(self.structure), "current_range": list(self.current_range),
                "fit": dict(self.fit), "source": self.source}

    @classmethod
    def from_dict(cls, data: Dict[str, Any]) -> "ActuatorParameters":
        if not isinstance(data, dict):
            raise ValueError(f"parameter file: expected a JSON object, got {type(data).__name__}")
        unknown = sorted(set(data) - set(_FIELDS))
        if unknown:
            raise ValueError(f"{unknown[0]}: unknown field of the parameter file "
                             f"(known: {', '.join(_FIELDS)})")
        if data.get("format") != FORMAT:
            hint = (" (a bare AspiParameters file: load it with AspiParameters.load)"
                    if data.get("format") == "aspifmu.AspiParameters" else "")
            raise ValueError(f"format = {data.get('format')!r}: not a parameter file "
                             f"(expected {FORMAT!r}){hint}")
        if data.get("version") != VERSION:
            raise ValueError(f"version = {data.get('version')!r}: this aspifmu reads "
                             f"parameter files of version {VERSION}")
        missing = [k for k in ("aspi", "current_range") if k not in data]
        if missing:
            raise ValueError(f"{missing[0]}: missing from the parameter file")
        try:
            aspi = AspiParameters.from_dict(data["aspi"])
        except ValueError as exc:
            raise ValueError(f"aspi.{exc}") from None
        return cls(aspi=aspi, tau=data.get("tau"), sample_time=data.get("sample_time"),
                   current_range=data["current_range"], structure=data.get("structure", {}),
                   fit=data.get("fit", {}), source=data.get("source", ""),
                   tau_interval=data.get("tau_interval"))

    def to_json(self, indent: int = 2) -> str:
        return json.dumps(self.to_dict(), indent=indent)

    @classmethod
    def from_json(cls, text: str) -> "ActuatorParameters":
        try:
            data = json.loads(text)
        except json.JSONDecodeError as exc:
            raise ValueError(f"parameter file is not valid JSON: {exc}") from None
        return cls.from_dict(data)

    def save(self, path: "str | os.PathLike") -> None:
        with open(path, "w", encoding="utf-8") as fh:
            fh.write(self.to_json() + "\n")

    @classmethod
    def load(cls, path: "str | os.PathLike") -> "ActuatorParameters":
        with open(path, encoding="utf-8") as fh:
            text = fh.read()
        try:
            return cls.from_json(text)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, ActuatorParameters):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]
