"""Identification (paper Sec. 6.2, Figs 10-11; MODEL.md section 6).

AspiActuator (the paper's identified model as the "true" actuator, tau = 0.1 s, the
experiment's sensor: 35.53 nm quantisation plus Gaussian noise) is excited with an
amplitude-decreasing sinusoid v = 6 e^{-0.25 t} sin 2 pi t over 10 s in a co-simulation
with step 1e-3 s. ``aspifmu.identify(v, x, r, c, dt=step)`` fits the 14 weights and tau
to the measured (v, x) on the paper's thresholds r and slopes c. The identified model then
replays the excitation in a second AspiActuator (ideal sensor) as a cross-check, and is the
controller's model in the "identified" variants of the other experiments.

Data convention: v[k] is the current applied over [t_k, t_k+1) (a DAC output), x[k] the
displacement measured at t_k -- the convention of ``aspifmu.identify`` (x[k+1] follows
from x[k] and v[k]).
"""

from __future__ import annotations

import math

import numpy as np

from .. import identify, paper_parameters
from ..cosim import simulate
from ._common import ACTUATOR, ExperimentResult, Row, actuator_start, open_system

SENSOR_RESOLUTION = 0.03553  # um, the capacitive sensor of the experiment
NAME = "identification"


def excitation(t, amplitude=6.0, decay=0.25, frequency=1.0):
    """v(t) = A e^{-decay t} sin(2 pi f t), in A."""
    t = np.asarray(t, dtype=float)
    return amplitude * np.exp(-decay * t) * np.sin(2 * np.pi * frequency * t)


def measure(fmus, v, step, tau=0.1, resolution=SENSOR_RESOLUTION, noise=0.01, seed=1,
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


def run(fmus, stop_time=10.0, step=1e-3, tau=0.1, noise=0.01,
        resolution=SENSOR_RESOLUTION, seed=1, progress=None):
    """Identify the actuator from co-simulated, sensed data (10 000 samples)."""
    n = int(round(stop_time / step))
    t = step * np.arange(n + 1)
    v = excitation(t)
    truth = paper_parameters()
    meas = measure(fmus, v, step, tau=tau, resolution=resolution, noise=noise, seed=seed,
                   progress=progress)
    x = meas["plant.x"]
    params, rep = identify(v, x, truth.r, truth.c, dt=step)

    # replay the identified model (and tau) in the FMU, ideal sensor, same excitation
    replay = measure(fmus, v, step, tau=rep.tau, resolution=0.0, noise=0.0, params=params,
                     progress=progress)
    e_replay = 100.0 * (x - replay["plant.x"]) / np.max(np.abs(x))

    data = np.empty(n + 1, dtype=[("time", float), ("v", float), ("x", float),
                                  ("u_true", float), ("x_model", float), ("e_m", float),
                                  ("x_replay", float), ("e_replay", float)])
    data["time"], data["v"], data["x"] = t, v, x
    data["u_true"] = meas["plant.u"]
    data["x_model"], data["e_m"] = rep.x_model, rep.e_m
    data["x_replay"], data["e_replay"] = replay["plant.x"], e_replay

    names, paper_vals, fitted = _weights(truth), _values(truth), _values(params)
    rel = np.abs(fitted - paper_vals) / np.maximum(np.abs(paper_vals), 1e-12)
    # p0 (the regressor v itself) and the shifts with c = 1.1, 1.2 are nearly collinear:
    # noisy data trade them against each other, their combined slope p0 + sum q_j c_j
    # (the model's slope just after a reversal) is what the data determine
    traded = {"p0", "q1", "q2"}
    rest = [i for i, nm in enumerate(names) if nm not in traded]
    worst = rest[int(np.argmax(rel[rest]))]
    slope_paper = truth.p0 + float(np.dot(truth.q, truth.c))
    slope_fit = params.p0 + float(np.dot(params.q, params.c))
    rows = [
        Row(NAME, "model error |e_m| (eq. 87)", "< 2.5 %",
            f"{rep.model_error_percent:.2f} % (FMU replay {np.max(np.abs(e_replay)):.2f} %)",
            bool(rep.model_error_percent < 2.5), "Fig. 11", "identification.png"),
        Row(NAME, "time constant tau", "not given (plant: 0.1 s)",
            f"{rep.tau:.5g} s ({100 * (rep.tau / tau - 1):+.2f} %)", None, "-",
            "identification.png"),
        Row(NAME, "14 weights vs the paper's", "the printed table",
            f"others within {math.ceil(1000 * rel[worst]) / 10:g} % ({names[worst]} the farthest); "
            f"p0 + sum q c = {slope_fit:.4f} vs {slope_paper:.4f} um/A (p0, q1, q2 trade)",
            None, "Sec. 6.2",
            "identification_xv.png"),
    ]
    extra = {"identified": params, "report": rep, "truth": truth,
             "parameter_table": list(zip(names, paper_vals.tolist(), fitted.tolist())),
             "sensor": {"resolution": resolution, "noiseStd": noise, "seed": seed}}
    return ExperimentResult(NAME, "Identification from sensed co-simulation data", rows,
                            {"data": data}, extra)


def _weights(p):
    return (["p0"] + [f"p{i}" for i in range(1, p.n_play + 1)]
            + [f"q{j}" for j in range(1, p.n_shift + 1)] + ["g1", "g2"])


def _values(p):
    return np.concatenate([[p.p0], p.p, p.q, [p.g1, p.g2]])


__all__ = ["run", "excitation", "measure", "SENSOR_RESOLUTION"]
