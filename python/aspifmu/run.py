"""The paper's closed-loop run, written once.

``PAPER`` is the run of the paper's experiment (docs/model.md, docs/presets.md): 45 s at a
communication step of 1e-3 s, Gauss-Seidel with the controller first, the actuator's time
constant tau = 0.1 s (the reproduction's assumption; the paper gives none), which is also
the controller's tauModel, x(0) = 1.8 um, x_d = 5 sin(omega t) um with omega = 1 rad/s, the
controller's current limits +-6 A and an ideal sensor. ``SENSOR`` is the experiment's
capacitive sensor (quantisation 0.03553 um) with this project's noise assumption (0.01 um).

Every other module takes these values from here (tests/test_run_defaults.py greps the
package and tools/ for them); ``presets/paper.json`` is checked equal to ``PAPER``;
``aspifmu.fmubuild.defaults`` writes tau, the limits and the step into the FMUs' defaults
header ``aspi_defaults.h``.

Examples
--------
>>> from aspifmu.run import PAPER
>>> PAPER.stop_time, PAPER.step, PAPER.tau, PAPER.x0
(45.0, 0.001, 0.1, 1.8)
>>> PAPER.replace(stop_time=10.0).stop_time
10.0
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Dict

__all__ = ["LoopConfig", "Sensor", "PAPER", "SENSOR"]


@dataclass(frozen=True)
class Sensor:
    """A displacement sensor: quantisation ``resolution`` and Gaussian noise ``noise_std``
    (both um; 0 is ideal)."""

    resolution: float = 0.0
    noise_std: float = 0.0


@dataclass(frozen=True)
class LoopConfig:
    """The settings of one closed-loop run of AspiController and AspiActuator.

    Attributes
    ----------
    stop_time, step : float
        Stop time and communication step, s.
    tau : float
        The actuator's time constant and the controller's ``tauModel``, s.
    x0 : float
        Initial displacement, um (the controller's first sample sees it too).
    amplitude, omega : float
        The reference x_d = amplitude sin(omega t): um and rad/s.
    v_min, v_max : float
        The controller's current limits ``vMin``/``vMax``, A.
    algorithm : str
        ``"gauss-seidel"`` (controller first) or ``"jacobi"``.
    sensor : Sensor
        The actuator's sensor (``sensorResolution``, ``noiseStd``).
    """

    stop_time: float = 45.0
    step: float = 1e-3
    tau: float = 0.1
    x0: float = 1.8
    amplitude: float = 5.0
    omega: float = 1.0
    v_min: float = -6.0
    v_max: float = 6.0
    algorithm: str = "gauss-seidel"
    sensor: Sensor = Sensor()

    def replace(self, **overrides: Any) -> "LoopConfig":
        """A copy with the fields in ``overrides`` changed (a ValueError names an unknown
        one)."""
        unknown = sorted(set(overrides) - {f.name for f in dataclasses.fields(self)})
        if unknown:
            raise ValueError(f"LoopConfig has no setting {', '.join(unknown)}; the settings: "
                             + ", ".join(f.name for f in dataclasses.fields(self)))
        return dataclasses.replace(self, **overrides)

    def with_params(self, actuator: Any) -> "LoopConfig":
        """The run for an identified actuator (``aspifmu.paramfile.ActuatorParameters``):
        its tau (when identified), its current limits and its default step."""
        v_min, v_max = actuator.current_limits()
        tau = self.tau if actuator.tau is None else actuator.tau
        return self.replace(tau=tau, v_min=v_min, v_max=v_max, step=actuator.default_step())

    def plant_start(self) -> Dict[str, Any]:
        """AspiActuator start values of this run."""
        return {"tau": self.tau, "x0": self.x0, "sensorResolution": self.sensor.resolution,
                "noiseStd": self.sensor.noise_std}

    def controller_start(self) -> Dict[str, Any]:
        """AspiController start values of this run (mode 1, the adaptive controller)."""
        return {"mode": 1, "tauModel": self.tau, "vMin": self.v_min, "vMax": self.v_max,
                "x": self.x0}


#: the run of the paper's experiment
PAPER = LoopConfig()
#: the experiment's capacitive sensor; the noise is this project's assumption
SENSOR = Sensor(resolution=0.03553, noise_std=0.01)
