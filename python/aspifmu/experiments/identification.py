"""Identification (paper Sec. 6.2, Figs 10-11; docs/model.md §6).

AspiActuator (the paper's identified model as the "true" actuator, tau = 0.1 s, the
experiment's sensor: 35.53 nm quantisation plus Gaussian noise) is excited with an
amplitude-decreasing sinusoid v = 6 e^{-0.25 t} sin 2 pi t over 10 s in a co-simulation
with step 1e-3 s. ``aspifmu.identify(v, x, r, c, dt=step)`` fits the 14 weights and tau
to the measured (v, x) on the paper's thresholds r and slopes c. The identified model then
replays the excitation in a second AspiActuator (ideal sensor) as a cross-check, and is the
controller's model in the "identified" variants of the other experiments.

The same sensed data are also fitted with the symmetric PI model alone
(``structure="pi"``: p0 and the plays) and with a linear gain (a PI model without plays),
so that the model errors compare like with like. The paper's data come from the same ASPI
structure with the same r and c as the fit, so the ASPI model error is a self-consistency
check, not the paper's hardware figure; the shipped non-twin data set (an actuator the
fitted structure cannot reproduce, see ``aspifmu.experiments.datasets``) is fitted the same
way on the structure chosen from its current range.

Data convention: v[k] is the current applied over [t_k, t_k+1) (a DAC output), x[k] the
displacement measured at t_k -- the convention of ``aspifmu.identify`` (x[k+1] follows
from x[k] and v[k]).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Dict, Mapping

import numpy as np

from .. import hysteresis, identify
from ..fitting import IdentificationReport
from ..params import AspiParameters
from ..run import PAPER, SENSOR
from ._plot import legend_outside, subplots
from .datasets import DataSet, Sensor, excitation, measure, nontwin_dataset, paper_dataset
from .result import Claim, ExperimentResult, Figure, Kind, Run, Table, doc_body

__all__ = ["run", "excitation", "measure", "fit_all", "IdentificationResult", "Fits",
           "STRUCTURES", "SENSOR_RESOLUTION", "NOISE_STD"]

SENSOR_RESOLUTION = SENSOR.resolution  # um, the capacitive sensor of the experiment
NOISE_STD = SENSOR.noise_std           # um, this project's assumption (the paper gives none)
PAPER_MODEL_ERROR = 2.5      # %, eq. 87 on the paper's hardware data
TAU_TOLERANCE = 0.01         # relative recovery of the actuator's tau asked of the fit
PI_OVER_ASPI = 3.0           # the PI fit's model error at least this many times the ASPI's
ASPI_SELF_CONSISTENT = 1.0   # %, the ASPI fit's model error on data of its own structure
NAME = "identification"
# the model structures fitted to the same data: label of each
STRUCTURES = {"linear": "linear gain", "pi": "PI model", "aspi": "ASPI model"}
# p0 (the regressor v itself) and the shifts with c = 1.1, 1.2 are nearly collinear: noisy
# data trade them against each other; their combined slope p0 + sum q_j c_j (the model's
# slope just after a reversal) is what the data determine
TRADED = ("p0", "q1", "q2")


@dataclass(frozen=True)
class Fits:
    """The models fitted to one data set: STRUCTURES key -> model and fit report."""

    dataset: DataSet
    models: Mapping[str, AspiParameters]
    reports: Mapping[str, IdentificationReport]

    def error(self, structure):
        """The model error of eq. 87 (%) of one structure's fit."""
        return self.reports[structure].model_error_percent


@dataclass(kw_only=True)
class IdentificationResult(ExperimentResult):
    """The identification experiment: ``identified`` is the ASPI model fitted to the
    paper's actuator (the controller's model in the other experiments' "identified"
    variants); ``fits`` the linear, PI and ASPI fits of every data set, by data set name."""

    identified: AspiParameters
    fit: IdentificationReport
    truth: AspiParameters
    sensor: Sensor
    weight_errors: Dict[str, float]  # weight name -> relative error against the truth
    fits: Dict[str, Fits]


def fit_all(dataset):
    """Fit every structure of STRUCTURES to the data set's (v, x), with its dynamics: the
    linear gain is a PI model without plays."""
    models, reports = {}, {}
    for key in STRUCTURES:
        r = () if key == "linear" else dataset.r
        structure = "aspi" if key == "aspi" else "pi"
        models[key], reports[key] = identify(dataset.v, dataset.x, r, dataset.c,
                                             dt=dataset.step, structure=structure)
    return Fits(dataset, models, reports)


def run(fmus, *, identification=None, stop_time=10.0, step=PAPER.step, tau=PAPER.tau, noise=NOISE_STD,
        resolution=SENSOR_RESOLUTION, seed=1, progress=None):
    """Identify the actuators from sensed data: the paper's from a co-simulation (10 000
    samples), the non-twin one from its shipped data set (when present). Every structure
    is fitted to the same data. ``identification`` is ignored (this experiment makes it)."""
    sensor = Sensor(resolution, noise, seed)
    paper = paper_dataset(fmus, step=step, stop_time=stop_time, tau=tau, sensor=sensor,
                          progress=progress)
    datasets = [paper, nontwin_dataset()]
    fits = {d.name: fit_all(d) for d in datasets}
    truth, t, v, x = paper.truth, paper.time, paper.v, paper.x
    params, rep = fits["paper"].models["aspi"], fits["paper"].reports["aspi"]

    # replay the identified model (and tau) in the FMU, ideal sensor, same excitation
    replay = measure(fmus, v, step, tau=rep.tau, resolution=0.0, noise=0.0, params=params,
                     progress=progress)
    e_replay = 100.0 * (x - replay["plant.x"]) / np.max(np.abs(x))

    data = np.empty(len(t), dtype=[("time", float), ("v", float), ("x", float),
                                   ("u_true", float), ("u_model", float), ("u_pi", float),
                                   ("x_model", float), ("e_m", float), ("x_replay", float),
                                   ("e_replay", float)])
    data["time"], data["v"], data["x"] = t, v, x
    data["u_true"] = hysteresis(truth, v)
    data["u_model"] = hysteresis(params, v)
    data["u_pi"] = hysteresis(fits["paper"].models["pi"], v)
    data["x_model"], data["e_m"] = rep.x_model, rep.e_m
    data["x_replay"], data["e_replay"] = replay["plant.x"], e_replay
    runs = [Run("data", "identification data and fit", {"dataset": "paper"}, data)]
    for name, f in fits.items():
        if name != "paper":
            runs.append(Run(f"data_{name}", f.dataset.label, {"dataset": name},
                            _fit_series(f)))

    names, paper_vals, fitted = _weights(truth), _values(truth), _values(params)
    rel = np.abs(fitted - paper_vals) / np.maximum(np.abs(paper_vals), 1e-12)
    errors = dict(zip(names, rel.tolist(), strict=False))
    rest = [i for i, nm in enumerate(names) if nm not in TRADED]
    worst = rest[int(np.argmax(rel[rest]))]
    slope_paper, slope_fit = _reversal_slope(truth), _reversal_slope(params)
    e_max_replay = float(np.max(np.abs(e_replay)))
    claims = [
        Claim("model error |e_m| (eq. 87), ASPI fit", f"< {PAPER_MODEL_ERROR:g} %",
              f"{rep.model_error_percent:.2f} % (FMU replay {e_max_replay:.2f} %)",
              Kind.HARDWARE, None, "Fig. 11", "identification"),
        _pi_versus_aspi(fits["paper"]),
        Claim("time constant tau", f"not given; recovered within {100 * TAU_TOLERANCE:g} % "
              f"of the plant's {tau:g} s", f"{rep.tau:.5g} s ({100 * (rep.tau / tau - 1):+.2f} %)",
              Kind.CHECK, bool(abs(rep.tau / tau - 1) <= TAU_TOLERANCE), "-", "identification"),
        Claim("14 weights vs the paper's", "the printed table (the true actuator here)",
              f"others within {math.ceil(1000 * rel[worst]) / 10:g} % ({names[worst]} the "
              f"farthest); {', '.join(f'{nm} {100 * errors[nm]:.0f} %' for nm in TRADED)}; "
              f"p0 + sum q c = {slope_fit:.4f} vs {slope_paper:.4f} um/A (p0, q1, q2 trade)",
              Kind.CHECK, None, "Sec. 6.2", "identification_xv"),
    ] + [_pi_versus_aspi(f) for name, f in fits.items() if name != "paper"]
    result = IdentificationResult(
        name=NAME, title="Identification from sensed co-simulation data",
        paper_figures="Figs 10-11", description=doc_body(__doc__), runs=runs,
        claims=claims, identified=params, fit=rep, truth=truth, sensor=sensor,
        weight_errors=errors, fits=fits)
    result.figures = [Figure("identification", lambda: _draw_time(data)),
                      Figure("identification_xv", lambda: _draw_loops(data))]
    if len(fits) > 1:
        result.figures.append(Figure("identification_datasets", lambda: _draw_fits(fits)))
    result.tables = [_error_table(fits), _parameter_table(names, paper_vals, fitted, rel, rep)]
    result.notes = [
        f"Sensor: quantisation {resolution} µm, noise σ = {noise} µm (seed {seed}). "
        "The regressors of p0 (v itself) and of the shifts with c = 1.1 and 1.2 are nearly "
        "collinear, so noisy data trade p0, q1, q2 against each other (errors "
        + ", ".join(f"{nm} {100 * errors[nm]:.0f} %" for nm in TRADED)
        + "); their combined slope after a reversal, p0 + Σ q_j c_j, is well determined: "
        f"paper {slope_paper:.4f}, identified {slope_fit:.4f} µm/A. Every other weight is "
        f"within {math.ceil(1000 * rel[worst]) / 10:g} %."]
    return result


def _pi_versus_aspi(f):
    """The PI-versus-ASPI claim on one data set: on the paper's actuator the paper's case
    (a symmetric PI model cannot describe the left-asymmetric loop) under its own model;
    on another actuator information only."""
    pi, aspi = f.error("pi"), f.error("aspi")
    text = f"PI {pi:.2f} %, ASPI {aspi:.2f} % ({pi / aspi:.1f}x), linear {f.error('linear'):.1f} %"
    what = f"model error (eq. 87), PI vs ASPI fit on the same data ({f.dataset.label})"
    if f.dataset.name == "paper":
        return Claim(what, "a symmetric PI model cannot describe the asymmetric loop; the "
                     f"ASPI model can (Sec. 3, Fig. 2): PI >= {PI_OVER_ASPI:g}x ASPI, ASPI "
                     f"< {ASPI_SELF_CONSISTENT:g} % on data of its own structure", text,
                     Kind.PAPER, bool(pi >= PI_OVER_ASPI * aspi and aspi < ASPI_SELF_CONSISTENT),
                     "Sec. 3", "identification_xv")
    return Claim(what, "not given (the fitted structure differs from the actuator's)", text,
                 Kind.CHECK, None, "-", "identification_datasets")


def _fit_series(f):
    d = f.dataset
    arr = np.empty(len(d.time), dtype=[("time", float), ("v", float), ("x", float),
                                       ("u_true", float)]
                   + [(f"x_{k}", float) for k in STRUCTURES]
                   + [(f"u_{k}", float) for k in STRUCTURES])
    arr["time"], arr["v"], arr["x"] = d.time, d.v, d.x
    arr["u_true"] = hysteresis(d.truth, d.v)
    for k in STRUCTURES:
        arr[f"x_{k}"] = f.reports[k].x_model
        arr[f"u_{k}"] = hysteresis(f.models[k], d.v)
    return arr


def _error_table(fits):
    rows = []
    for f in fits.values():
        rows.append((f.dataset.label, *(f"{f.error(k):.2f} %" for k in STRUCTURES),
                     f"{f.reports['aspi'].tau:.4g} s (true {f.dataset.tau:g} s)",
                     f"{len(f.dataset.r)} plays, {len(f.dataset.c)} shifts"))
    return Table("Model error (eq. 87) of each structure fitted to the same sensed data:",
                 ("data set", *(f"{label} fit" for label in STRUCTURES.values()),
                  "tau (ASPI fit)", "fitted structure"), tuple(rows))


def _weights(p):
    return (["p0"] + [f"p{i}" for i in range(1, p.n_play + 1)]
            + [f"q{j}" for j in range(1, p.n_shift + 1)] + ["g1", "g2"])


def _values(p):
    return np.concatenate([[p.p0], p.p, p.q, [p.g1, p.g2]])


def _reversal_slope(p):
    return float(p.p0 + np.dot(p.q, p.c))


def _parameter_table(names, paper_vals, fitted, rel, rep):
    rows = [(nm, f"{a:.4f}", f"{b:.4f}", f"{100 * e:.1f} %" + (" (traded)" if nm in TRADED
                                                                 else ""))
            for nm, a, b, e in zip(names, paper_vals, fitted, rel, strict=False)]
    rows.append(("tau (s)", "(plant 0.1)", f"{rep.tau:.5f}", ""))
    return Table("Identified parameters (thresholds r and slopes c fixed at the paper's):",
                 ("weight", "paper (true actuator)", "identified", "error"), tuple(rows))


def _draw_time(d):
    fig, ax = subplots(3, 1, figsize=(9, 7.5), sharex=True)
    ax[0].plot(d["time"], d["v"], lw=0.8, label=r"$v = 6\,e^{-0.25t}\sin 2\pi t$")
    ax[0].set_ylabel("current v (A)")
    ax[1].plot(d["time"], d["x"], lw=0.8, label="measured x\n(quantised + noise)")
    ax[1].plot(d["time"], d["x_model"], lw=0.8, ls="--", label="identified model")
    ax[1].set_ylabel("displacement x (µm)")
    ax[2].plot(d["time"], d["e_m"], lw=0.6, label="model error e_m\n(eq. 87)")
    for s in (-PAPER_MODEL_ERROR, PAPER_MODEL_ERROR):
        ax[2].axhline(s, color="r", ls=":", lw=1,
                      label="paper's hardware\nbound ±2.5 %" if s > 0 else None)
    ax[2].set_ylabel("e_m (%)")
    ax[2].set_xlabel("time t (s)")
    for a in ax:
        legend_outside(a)
    fig.suptitle("Identification from co-simulated sensor data (cf. paper Figs 10-11)")
    return fig


def _draw_loops(d):
    fig, ax = subplots(1, 2, figsize=(12, 5))
    panels = (("u_true", "true actuator", "u_model", "hysteresis output u (µm)",
               "quasi-static loop u against v"),
              ("x", "measured x", "x_model", "displacement x (µm)",
               "dynamic x against v (first-order lag)"))
    for a, (data, data_label, model, ylabel, title) in zip(ax, panels, strict=False):
        a.plot(d["v"], d[data], lw=0.7, label=data_label)
        a.plot(d["v"], d[model], lw=0.7, ls="--", label="identified ASPI model")
        if data == "u_true":
            a.plot(d["v"], d["u_pi"], lw=0.7, ls=":", label="identified PI model")
        a.set_xlabel("current v (A)")
        a.set_ylabel(ylabel)
        a.set_title(title)
        legend_outside(a)
    fig.suptitle("Identification data")
    return fig


def _draw_fits(fits):
    fig, ax = subplots(1, len(fits), figsize=(6.5 * len(fits), 5), squeeze=False)
    for a, f in zip(ax[0], fits.values(), strict=False):
        d = f.dataset
        a.plot(d.v, hysteresis(d.truth, d.v), lw=0.8, label="true actuator")
        for k, ls in zip(STRUCTURES, (":", "-.", "--"), strict=False):
            a.plot(d.v, hysteresis(f.models[k], d.v), lw=0.8, ls=ls,
                   label=f"{STRUCTURES[k]} fit ({f.error(k):.2f} %)")
        a.set_xlabel("current v (A)")
        a.set_ylabel("hysteresis output u (µm)")
        a.set_title(f"{d.label}: quasi-static loops")
        legend_outside(a)
    fig.suptitle("Linear, PI and ASPI fits to the same sensed data (model error of eq. 87)")
    return fig
