"""Hysteresis loops and their asymmetry (paper Figs 8-9).

AspiActuator (the paper's identified model) is driven with v = B0 sin 2 pi t for
B0 = 3, 5, 8 A over 2.25 s (step 1e-3 s). The loop is read from the FMU's hysteresis output
u against its input v over the second period: the descending branch from the maximum at
t = 1.25 s to the minimum at t = 1.75 s, the ascending branch from there to the maximum at
t = 2.25 s. The hysteresis gap is u_descending(v) - u_ascending(v) at equal v (both branches
interpolated on a common grid); the paper's left asymmetry shows as its peak at v < 0.
The paper's Figs 8-9 are simulations of its identified model, the conditions reproduced
here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..cosim import simulate
from ..run import PAPER
from ._common import ACTUATOR, actuator_start, open_system
from ._plot import legend_outside, subplots
from .result import Claim, ExperimentResult, Figure, Kind, Run, doc_body

__all__ = ["run", "loop", "gap", "loop_gap", "LoopsResult", "AMPLITUDES", "PAPER_GAP"]

NAME = "loops"
AMPLITUDES = (3.0, 5.0, 8.0)
PAPER_GAP = {3.0: 1.9, 5.0: 4.7, 8.0: 6.6}  # um, from the identified model (docs/model.md §9)
TOLERANCE = 0.10                            # relative agreement asked of the peak gap


@dataclass(kw_only=True)
class LoopsResult(ExperimentResult):
    """peaks: B0 (A) -> (peak gap in um, v of the peak in A)."""

    peaks: dict


def loop(fmus, amplitude, step=PAPER.step, frequency=1.0, progress=None):
    """Co-simulate one loop; returns the cosim result (time, plant.v, plant.u)."""
    stop = 2.25 / frequency
    with open_system(fmus, [("plant", ACTUATOR, actuator_start())]) as system:
        system.set_input("plant.v", lambda t: amplitude * np.sin(2 * np.pi * frequency * t))
        return simulate(system, stop, step, outputs=["plant.v", "plant.u"], progress=progress)


def second_period(result, frequency=1.0):
    """Mask of the rows from the maximum at t = 1.25/f to the end (the closed loop of the
    second period, without the virgin curve)."""
    return result["time"] >= 1.25 / frequency - 1e-9 / frequency


def gap(result, amplitude, frequency=1.0, n_grid=801):
    """(v grid, gap(v)) of the second period's loop of ``loop``'s result."""
    return loop_gap(result["time"], result["plant.v"], result["plant.u"], frequency, n_grid)


def loop_gap(t, v, u, frequency=1.0, n_grid=801):
    """(v grid, gap(v)) of the loop u(v) over the second period of v = B sin 2 pi f t
    sampled at times t (which must cover 0 .. 2.25/f)."""
    eps = 1e-9 / frequency
    desc = (t >= 1.25 / frequency - eps) & (t <= 1.75 / frequency + eps)
    asc = (t >= 1.75 / frequency - eps) & (t <= 2.25 / frequency + eps)
    lo = max(v[desc].min(), v[asc].min())
    hi = min(v[desc].max(), v[asc].max())
    grid = np.linspace(lo, hi, n_grid)
    # descending: v decreases in time -> reverse for interpolation
    u_desc = np.interp(grid, v[desc][::-1], u[desc][::-1])
    u_asc = np.interp(grid, v[asc], u[asc])
    return grid, u_desc - u_asc


def run(fmus, *, identification=None, amplitudes=AMPLITUDES, step=PAPER.step, progress=None):
    """Loops and gaps for each amplitude B0 (A); ``identification`` is not used."""
    runs, claims, peaks = [], [], {}
    for b0 in amplitudes:
        res = loop(fmus, b0, step=step, progress=progress)
        grid, g = gap(res, b0)
        i = int(np.argmax(g))
        peaks[float(b0)] = (float(g[i]), float(grid[i]))
        gap_arr = np.empty(len(grid), dtype=[("v", float), ("gap", float)])
        gap_arr["v"], gap_arr["gap"] = grid, g
        runs += [Run(f"loop_B0_{b0:g}", f"B0 = {b0:g} A", {"B0": float(b0), "series": "loop"},
                     res),
                 Run(f"gap_B0_{b0:g}", f"B0 = {b0:g} A", {"B0": float(b0), "series": "gap"},
                     gap_arr)]
        paper = PAPER_GAP.get(float(b0))
        holds = bool(grid[i] < 0 and (paper is None or abs(g[i] - paper) <= TOLERANCE * paper))
        claims.append(Claim(f"peak hysteresis gap, B0 = {b0:g} A",
                            f"at v < 0, ~{paper:g} um" if paper else "at v < 0",
                            f"{g[i]:.2f} um at v = {grid[i]:.2f} A", Kind.PAPER, holds,
                            "Fig. 9", "gap"))
    result = LoopsResult(name=NAME, title="Hysteresis loops and gap (left asymmetry)",
                         paper_figures="Figs 8-9", description=doc_body(__doc__), runs=runs,
                         claims=claims, peaks=peaks)
    result.figures = [Figure("loops", lambda: _draw_loops(result)),
                      Figure("gap", lambda: _draw_gaps(result))]
    return result


def _draw_loops(result):
    fig, ax = subplots(figsize=(7.5, 5))
    for r in result.runs_where(series="loop"):
        d = r.result[second_period(r.result)]
        ax.plot(d["plant.v"], d["plant.u"], lw=0.8, label=r.label)
    ax.set_xlabel("current v (A)")
    ax.set_ylabel("hysteresis output u (µm)")
    ax.set_title("ASPI loops over the second period, v = B0 sin 2πt (cf. paper Fig. 8)")
    legend_outside(ax)
    return fig


def _draw_gaps(result):
    fig, ax = subplots(figsize=(7.5, 4.5))
    for r in result.runs_where(series="gap"):
        d = r.result
        i = int(np.argmax(d["gap"]))
        line, = ax.plot(d["v"], d["gap"], lw=1, label=r.label)
        ax.plot(d["v"][i], d["gap"][i], "o", color=line.get_color())
    ax.axvline(0, color="k", lw=0.5)
    ax.set_xlabel("current v (A)")
    ax.set_ylabel("gap u_desc - u_asc (µm)")
    ax.set_title("Hysteresis gap, peaks at v < 0 (cf. paper Fig. 9)")
    legend_outside(ax)
    return fig
