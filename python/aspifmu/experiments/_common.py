"""Shared pieces of the experiments: FMU lookup, start values, systems."""

from __future__ import annotations

from ..cosim import System
from ..run import PAPER

__all__ = ["ACTUATOR", "CONTROLLER", "fmu_path", "actuator_start", "open_system"]

ACTUATOR = "AspiActuator"
CONTROLLER = "AspiController"


def fmu_path(fmus, identifier):
    try:
        return fmus[identifier]
    except (KeyError, TypeError):
        raise ValueError(f"no {identifier} FMU given (fmus = {fmus!r}); build them with "
                         "aspifmu.fmubuild.build_fmus()") from None


def actuator_start(x0=0.0, tau=PAPER.tau, resolution=0.0, noise=0.0, seed=1, params=None):
    """Start values of AspiActuator: dynamics, sensor and optionally a hysteresis model."""
    from .. import start_values

    start = {"x0": float(x0), "tau": float(tau), "sensorResolution": float(resolution),
             "noiseStd": float(noise), "seed": int(seed)}
    if params is not None:
        start.update(start_values(params))
    return start


def open_system(fmus, instances):
    """A System with instances [(name, identifier, start_values)]."""
    system = System()
    for name, ident, start in instances:
        system.add(name, fmu_path(fmus, ident), start_values=start)
    return system
