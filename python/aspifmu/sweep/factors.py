"""The factor table: every quantity a sweep can vary, with the FMU variable behind it.

A run's configuration is a plain dict (JSON-serialisable, so that it can be hashed and
shipped to a worker)::

    {"plant":      {"model": {ASPI fields}, "tau", "x0", "sensorResolution", "noiseStd", "seed"},
     "controller": {"model": {ASPI fields}, "mode", "x", "vMin", "vMax", ["tauModel"]},
     "reference":  {"amplitude", "frequency"},
     "stop_time", "step", "algorithm"}

A factor's ``apply(config, value)`` changes that dict; ``aspifmu.sweep.tasks`` turns it into
start values of the two FMUs. The names in ``FACTORS`` are the names used in a sweep
specification's ``[factors]``, ``[random]`` and ``[base]`` tables and in the Python API
(``Spec(factors={...})``); ``docs/sweeps.md`` lists the same table.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Dict

__all__ = ["Factor", "FACTORS", "factor", "MODEL_STRUCTURES"]

# controller model structures a sweep can pick (structure mismatch of the controller's
# model against the actuator, which keeps its own)
MODEL_STRUCTURES = ("aspi", "pi")


@dataclass(frozen=True)
class Factor:
    """One sweepable quantity.

    name: the name in specs and the Python API; unit; kind: "real", "integer" or
    "choice"; variables: the FMU variables it sets (documentation); meaning; apply:
    f(config, value) changing the run configuration in place."""

    name: str
    unit: str
    kind: str
    variables: str
    meaning: str
    apply: Callable[[Dict[str, Any], Any], None]


def _set(section, key):
    def apply(config, value):
        config[section][key] = value
    return apply


def _top(key):
    def apply(config, value):
        config[key] = value
    return apply


def _weight_scale(config, value):
    # the actuator's true weights p0, p, q scaled against the controller's model
    model = config["plant"]["model"]
    model["p0"] = model["p0"] * value
    model["p"] = [w * value for w in model["p"]]
    model["q"] = [w * value for w in model["q"]]


def _model_structure(config, value):
    if value not in MODEL_STRUCTURES:
        raise ValueError(f"model_structure = {value!r}: use one of {', '.join(MODEL_STRUCTURES)}")
    if value == "pi":  # the symmetric PI part alone: no shifts, no g(v)
        model = config["controller"]["model"]
        model.update(q=[], c=[], g1=0.0, g2=0.0)


def _x0(config, value):
    config["plant"]["x0"] = value
    config["controller"]["x"] = value  # the controller's first sample sees x(t0)


_TABLE = [
    Factor("weight_scale", "1", "real", "AspiActuator p0, p[i], q[j]",
           "model mismatch: the actuator's true weights are this times the controller's "
           "model (1 = exact model)", _weight_scale),
    Factor("model_structure", "-", "choice", "AspiController nShift, q[j], c[j], g1, g2",
           "structure of the controller's model: 'aspi' (the actuator's) or 'pi' (the "
           "symmetric PI part alone, no shift operators and g = 0)", _model_structure),
    Factor("tau", "s", "real", "AspiActuator tau", "the actuator's time constant",
           _set("plant", "tau")),
    Factor("tau_model", "s", "real", "AspiController tauModel",
           "the controller's time scale (its gains are scaled from it); may be given as "
           "\"tau\" to follow the actuator's time constant", _set("controller", "tauModel")),
    Factor("step", "s", "real", "communication step h of the co-simulation",
           "sample time of the loop", _top("step")),
    Factor("noise_std", "um", "real", "AspiActuator noiseStd",
           "standard deviation of the Gaussian sensor noise", _set("plant", "noiseStd")),
    Factor("noise_seed", "-", "integer", "AspiActuator seed", "seed of the sensor noise",
           _set("plant", "seed")),
    Factor("sensor_resolution", "um", "real", "AspiActuator sensorResolution",
           "quantisation step of the measured x (0 = ideal)", _set("plant", "sensorResolution")),
    Factor("amplitude", "um", "real", "controller inputs xd, dxd",
           "amplitude A of the reference xd = A sin(2 pi f t)", _set("reference", "amplitude")),
    Factor("frequency", "Hz", "real", "controller inputs xd, dxd",
           "frequency f of the reference (the paper's xd = 5 sin t: 1/(2 pi))",
           _set("reference", "frequency")),
    Factor("v_min", "A", "real", "AspiController vMin", "lower current limit",
           _set("controller", "vMin")),
    Factor("v_max", "A", "real", "AspiController vMax", "upper current limit",
           _set("controller", "vMax")),
    Factor("x0", "um", "real", "AspiActuator x0, AspiController x (start)",
           "initial displacement", _x0),
]

FACTORS: Dict[str, Factor] = {f.name: f for f in _TABLE}


def factor(name: str) -> Factor:
    """The factor called ``name``; ValueError listing the known names otherwise."""
    try:
        return FACTORS[name]
    except KeyError:
        import difflib
        close = difflib.get_close_matches(name, list(FACTORS), n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise ValueError(f"unknown factor {name!r}{hint}; known factors: "
                         f"{', '.join(FACTORS)}") from None
