"""One run of a sweep -> one row of metrics (runs on a Dask worker, or anywhere).

A run is one closed-loop co-simulation of AspiController and AspiActuator (``plant.x ->
controller.x``, ``controller.v -> plant.v``, xd = A sin(2 pi f t) and its derivative fed
to the controller), configured by the dict of ``aspifmu.sweep.factors``. The tracking
data are put on the sample grid as in ``aspifmu.experiments.closed_loop``: at t_k the
measured x(t_k) (row k of the plant) and the controller's outputs for sample t_k (row k+1).

Metrics of a row (``METRICS``; NaN/None when the run failed, ``error`` then says why):

* ``funnel_held``: no re-initialisation of the funnel (``funnelResets`` = 0) and
  ``inFunnel`` true at every sample;
* ``funnel_resets``: the controller's ``funnelResets`` at the end; for a controller
  without that output, the number of samples at which e reaches or leaves the funnel
  (funnelLow < e < funnelUp) after being inside;
* ``e_late_max``, ``e_late_rms``: max and RMS of |e| over the last 5 s (the whole run
  when shorter);
* ``max_abs_v``: max |v|;
* ``saturated_fraction``: fraction of samples with ``saturated`` true (without that
  output: v at vMin or vMax);
* ``chatter``: max after the first second of the controller's ``chatter`` output, the
  share of dv_k = v_k - v_k-1 that is a period-2 oscillation (docs/model.md §8.7; for a
  controller without that output, the same monitor run over v through aspifmu._core);
* ``dv_rms``: max after the first second of its ``dvRms``, the rms of dv per step over the
  last 512 steps (A);
* ``dv_sign_changes``: fraction of samples after the first second at which dv changes
  sign (a period-2 limit cycle gives 1, but so does white sensor noise on ~2/3);
* ``wall_time`` (s), ``worker`` (where it ran), ``error`` (None when it ran).
"""

from __future__ import annotations

import io
import math
import os
import socket
import time
import traceback
import warnings
from typing import Any, Dict, List, Optional, Tuple

import numpy as np

from ..chatter import after_start, series

__all__ = ["METRICS", "run_one", "run_batch", "metrics", "start_values_of"]

LATE_WINDOW = 5.0     # s: the window of e_late_max / e_late_rms

# column -> arrow type name (the row schema after the run id and the factor columns)
METRICS = {
    "funnel_held": "bool",
    "funnel_resets": "int64",
    "e_late_max": "float64",
    "e_late_rms": "float64",
    "max_abs_v": "float64",
    "saturated_fraction": "float64",
    "chatter": "float64",
    "dv_rms": "float64",
    "dv_sign_changes": "float64",
    "wall_time": "float64",
    "worker": "string",
    "error": "string",
}


def start_values_of(config: Dict[str, Any]) -> Tuple[Dict[str, Any], Dict[str, Any]]:
    """(controller, plant) start values of a run configuration."""
    from ..params import AspiParameters, start_values

    starts = []
    for name in ("controller", "plant"):
        section = dict(config[name])
        try:
            model = AspiParameters(**section.pop("model"))
        except ValueError as exc:
            raise ValueError(f"{name} model: {exc}") from None
        starts.append({**start_values(model), **section})
    return starts[0], starts[1]


def _simulate(config, fmus, stats=None):
    from ..cosim import System, simulate
    from ..reference import Sine

    ctrl, plant = start_values_of(config)
    amp = float(config["reference"]["amplitude"])
    w = 2.0 * math.pi * float(config["reference"]["frequency"])
    reference = Sine(amp, w)  # evaluated on the whole grid at once
    with System() as system:
        system.add("controller", fmus["AspiController"], start_values=ctrl)
        system.add("plant", fmus["AspiActuator"], start_values=plant)
        system.connect("plant.x", "controller.x")
        system.connect("controller.v", "plant.v")
        system.set_input("controller.xd", reference.xd)
        system.set_input("controller.dxd", reference.dxd)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # the FMU's warnings: in the metrics
            res = simulate(system, float(config["stop_time"]), float(config["step"]),
                           algorithm=config.get("algorithm", "gauss-seidel"), progress=False,
                           stats=stats)
    t = res["time"]
    track = {"time": t[:-1], "x": res["plant.x"][:-1], "xd": reference.xd(t[:-1])}
    track["e"] = track["x"] - track["xd"]
    for name in ("funnelLow", "funnelUp", "v", "inFunnel", "funnelResets", "saturated", "chatter",
                 "dvRms"):
        if f"controller.{name}" in res.dtype.names:
            track[name] = res[f"controller.{name}"][1:]
    return res, track


def metrics(track: Dict[str, np.ndarray], config: Dict[str, Any]) -> Dict[str, Any]:
    """The metrics of one run from its tracking data (see the module docstring)."""
    t, e, v = track["time"], track["e"], track["v"]
    h = float(config["step"])
    stop = float(config["stop_time"])
    inside = (e > track["funnelLow"]) & (e < track["funnelUp"])
    if "funnelResets" in track:
        resets = int(track["funnelResets"][-1])
    else:
        resets = int(np.count_nonzero(inside[:-1] & ~inside[1:]))
    held = bool(resets == 0 and np.all(track["inFunnel"]))
    late = t >= stop - min(LATE_WINDOW, stop) - 0.5 * h
    e_late = np.abs(e[late])
    if "saturated" in track:
        sat = np.asarray(track["saturated"], dtype=bool)
    else:
        lo, hi = _current_range(config, v)
        sat = (v <= lo + 1e-12 * max(1.0, abs(lo))) | (v >= hi - 1e-12 * max(1.0, abs(hi)))
    after = after_start(t, stop, 0.5 * h)  # chatter, dv_rms, dv_sign_changes leave it out
    dv = np.diff(v[after])
    sign_changes = float(np.mean(dv[1:] * dv[:-1] < 0)) if len(dv) > 1 else math.nan
    if "chatter" in track:
        chatter, dv_rms = track["chatter"], track["dvRms"]
    else:  # a controller without the monitor: the same C monitor over its command
        chatter, dv_rms, _begins = series(v, *_current_range(config, v))
    return {
        "funnel_held": held,
        "funnel_resets": resets,
        "e_late_max": float(np.max(e_late)),
        "e_late_rms": float(np.sqrt(np.mean(e_late ** 2))),
        "max_abs_v": float(np.max(np.abs(v))),
        "saturated_fraction": float(np.mean(sat)),
        "chatter": float(np.max(chatter[after])) if after.any() else math.nan,
        "dv_rms": float(np.max(dv_rms[after])) if after.any() else math.nan,
        "dv_sign_changes": sign_changes,
    }


def _current_range(config, v):
    """(vMin, vMax) of the controller's configuration, else the range v covers."""
    ctrl = config.get("controller", {})
    lo = float(ctrl.get("vMin", np.min(v)))
    hi = float(ctrl.get("vMax", np.max(v)))
    return lo, hi if hi > lo else lo + 1.0


def _worker_name():
    try:
        from distributed import get_worker
        return get_worker().name if get_worker() is not None else socket.gethostname()
    except (ImportError, ValueError):
        return f"{socket.gethostname()}:{os.getpid()}"


def failed_row(error: str) -> Dict[str, Any]:
    """The metric columns of a run that did not finish."""
    return {"funnel_held": None, "funnel_resets": None, "e_late_max": math.nan,
            "e_late_rms": math.nan, "max_abs_v": math.nan, "saturated_fraction": math.nan,
            "chatter": math.nan, "dv_rms": math.nan, "dv_sign_changes": math.nan, "error": error}


def run_one(config: Dict[str, Any], fmus: Dict[str, str],
            keep_trajectory: bool = False) -> Tuple[Dict[str, Any], Optional[bytes]]:
    """Run one configuration: (metric columns, the result array as .npy bytes or None).
    A run that fails (an FMU refusing its parameters, a failing step) gives a row with
    its error text, never an exception."""
    t0 = time.perf_counter()
    blob = None
    try:
        res, track = _simulate(config, fmus)
        row = {**metrics(track, config), "error": None}
        if keep_trajectory:
            buf = io.BytesIO()
            np.save(buf, res, allow_pickle=False)
            blob = buf.getvalue()
    except Exception as exc:  # every failure of a run becomes its row's error text
        text = f"{type(exc).__name__}: {exc}"
        if not isinstance(exc, (ValueError, RuntimeError)):
            text += "\n" + traceback.format_exc(limit=5)
        row = failed_row(text)
    row["wall_time"] = time.perf_counter() - t0
    row["worker"] = str(_worker_name())
    return row, blob


def run_batch(items: List[Tuple[str, Dict[str, Any]]], keep_trajectories: bool = False,
              fmus: Optional[Dict[str, str]] = None):
    """A Dask task: run [(run id, config)] in turn on this worker's copy of the FMUs;
    returns [(run id, metric columns, trajectory bytes or None)]."""
    if fmus is None:
        from .fmus import worker_fmus
        fmus = worker_fmus()
    out = []
    for rid, config in items:
        row, blob = run_one(config, fmus, keep_trajectories)
        out.append((rid, row, blob))
    return out
