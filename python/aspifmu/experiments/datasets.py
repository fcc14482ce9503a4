"""The data sets the identification and the compensator comparison run on.

A ``DataSet`` is an actuator ("the truth": its ASPI model and time constant, which the
AspiActuator FMU simulates), sensed data (v, x) of it, the model structure (r, c) a fit
uses, and the signal ranges that suit it:

* ``paper`` -- the paper's identified model as the true actuator, tau = 0.1 s, the
  experiment's sensor; measured by a co-simulation of the actuator FMU. The fit has the
  true structure (same r and c), so it can be exact up to the sensor.
* ``nontwin`` -- the shipped data set ``examples/data/nontwin.csv`` (package data of an
  installed aspifmu, see NONTWIN_FILES) of an actuator the
  fitted structure cannot reproduce (other plays, thresholds and slopes, tau = 5 ms, its
  own sensor and current range; see ``examples/make_nontwin_data.py``). The fit uses the
  structure chosen from the data's current range (``aspifmu.structure``), so any
  advantage of the ASPI inverse is not built into the data.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Mapping, Optional, Tuple

import numpy as np

from .. import paper_parameters
from ..cosim import simulate
from ..params import AspiParameters
from ..run import PAPER, SENSOR
from ._common import ACTUATOR, actuator_start, open_system

__all__ = ["DataSet", "Sensor", "excitation", "measure", "paper_dataset", "nontwin_dataset",
           "NONTWIN_FILES"]

# the shipped non-twin data set, next to the script that makes it
#: The repository files of the non-twin data set; an installed package carries them as
#: aspifmu/_data/examples/data/ (setup.py), found by aspifmu.fmubuild.metadata.repo_file.
NONTWIN_FILES = ("examples/data/nontwin.csv", "examples/data/nontwin_truth.json")


@dataclass(frozen=True)
class Sensor:
    resolution: float  # um, quantisation step
    noise_std: float   # um
    seed: int


@dataclass(frozen=True)
class DataSet:
    """One actuator and sensed data of it (see the module docstring).

    name, label:  identifier ("paper") and what a reader sees
    truth, tau:   the true actuator: ASPI model and time constant (s)
    sensor:       the sensor of the data
    step:         sample time of the data (s)
    time, v, x:   the data: v[k] applied over [t_k, t_k+1), x[k] measured at t_k
    r, c:         thresholds and slopes the fits use
    v_limits:     current limits (A) of a compensator for this actuator
    amplitudes:   the two sine amplitudes (um) of the comparison's open loop
    closed_loop:  closed-loop settings: step (s), stop time (s), window (s: the error is
                  taken over the last window), reference amplitude (um) and angular
                  frequency (rad/s), x0 (um), extra controller start values
    """

    name: str
    label: str
    truth: AspiParameters
    tau: float
    sensor: Sensor
    step: float
    time: np.ndarray = field(repr=False)
    v: np.ndarray = field(repr=False)
    x: np.ndarray = field(repr=False)
    r: Tuple[float, ...]
    c: Tuple[float, ...]
    v_limits: Tuple[float, float]
    amplitudes: Tuple[float, float]
    closed_loop: Mapping[str, object]

    def plant_start(self, x0=0.0, ideal=True):
        """Start values of AspiActuator simulating this actuator (ideal sensor unless
        ideal=False)."""
        s = self.sensor
        return actuator_start(x0=x0, tau=self.tau, params=self.truth,
                              resolution=0.0 if ideal else s.resolution,
                              noise=0.0 if ideal else s.noise_std, seed=s.seed)


def excitation(t, amplitude=6.0, decay=0.25, frequency=1.0):
    """v(t) = A e^{-decay t} sin(2 pi f t), in A."""
    t = np.asarray(t, dtype=float)
    return amplitude * np.exp(-decay * t) * np.sin(2 * np.pi * frequency * t)


def measure(fmus, v, step, tau=PAPER.tau, resolution=SENSOR.resolution, noise=SENSOR.noise_std, seed=1,
            params=None, progress=None):
    """Drive one AspiActuator with the sampled current v (v[k] held over [t_k, t_k+1));
    returns the cosim result (time, plant.v, plant.u, plant.x)."""
    start = actuator_start(x0=0.0, tau=tau, resolution=resolution, noise=noise, seed=seed,
                           params=params)
    with open_system(fmus, [("plant", ACTUATOR, start)]) as system:
        system.set_input("plant.v", v)
        stop = step * (len(v) - 1)
        return simulate(system, stop, step, outputs=["plant.v", "plant.u", "plant.x"],
                        progress=progress)


def paper_dataset(fmus, step=PAPER.step, stop_time=10.0, tau=PAPER.tau, sensor=None,
                  progress=None):
    """The paper's actuator, excited with v = 6 e^{-0.25 t} sin 2 pi t and measured by the
    experiment's sensor in a co-simulation of the actuator FMU."""
    sensor = sensor or Sensor(SENSOR.resolution, SENSOR.noise_std, 1)
    truth = paper_parameters()
    t = step * np.arange(int(round(stop_time / step)) + 1)
    v = excitation(t)
    meas = measure(fmus, v, step, tau=tau, resolution=sensor.resolution,
                                  noise=sensor.noise_std, seed=sensor.seed, params=truth,
                                  progress=progress)
    return DataSet(
        name="paper", label="the paper's actuator", truth=truth, tau=tau, sensor=sensor,
        step=step, time=t, v=v, x=np.asarray(meas["plant.x"]),
        r=tuple(truth.r), c=tuple(truth.c), v_limits=(PAPER.v_min, PAPER.v_max),
        amplitudes=(PAPER.amplitude, 2 * PAPER.amplitude),
        closed_loop={"step": PAPER.step, "stop_time": 15.0, "window": 5.0,
                     "amplitude": PAPER.amplitude, "omega": PAPER.omega, "x0": PAPER.x0,
                     "controller": {}})


def nontwin_dataset(directory: Optional[Path] = None):
    """The shipped non-twin data set (`NONTWIN_FILES`, or those names in `directory`).

    Raises
    ------
    RuntimeError
        When the files are missing (an incomplete installation): the main job never drops
        the data set silently.
    """
    from ..fmubuild.metadata import repo_file

    if directory is None:
        csv, truth_file = (repo_file(name) for name in NONTWIN_FILES)
    else:
        csv, truth_file = (Path(directory) / Path(name).name for name in NONTWIN_FILES)
    from ..csvio import read_measurements, uniform_sample_time
    from ..structure import structure_for_range

    data = read_measurements(csv)
    recorded = json.loads(truth_file.read_text())
    truth = AspiParameters.from_dict(recorded["aspi"])
    time, v, x = (np.asarray(a, dtype=float) for a in (data.time, data.v, data.x))
    lo, hi = float(np.min(v)), float(np.max(v))
    structure = structure_for_range(lo, hi)
    span = float(np.max(np.abs(x)))
    # references inside the measured displacement range, where the fits are valid
    amplitudes = (round(0.4 * span, 1), round(0.8 * span, 1))
    tau = float(recorded["tau"])
    return DataSet(
        name="nontwin", label="the non-twin actuator", truth=truth, tau=tau,
        sensor=Sensor(float(recorded["sensorResolution"]), float(recorded["noiseStd"]),
                      int(recorded["seed"])),
        step=uniform_sample_time(time), time=time, v=v, x=x,
        r=tuple(structure.r), c=tuple(structure.c), v_limits=(lo, hi), amplitudes=amplitudes,
        # the controller's gains scaled to this actuator's time constant, a step of the
        # data's sample time (tau / 10, inside the sampled loop's step limit)
        closed_loop={"step": uniform_sample_time(time), "stop_time": 15.0, "window": 5.0,
                     "amplitude": amplitudes[0], "omega": PAPER.omega, "x0": 0.0,
                     "controller": {"tauModel": tau}})
