"""Hysteresis loops and their asymmetry (paper Figs 8-9).

AspiActuator (the paper's identified model) is driven with v = B0 sin 2 pi t for
B0 = 3, 5, 8 A over 2.25 s (step 1e-3 s). The loop is read from the FMU's hysteresis output
u against its input v over the second period: the descending branch from the maximum at
t = 1.25 s to the minimum at t = 1.75 s, the ascending branch from there to the maximum at
t = 2.25 s. The hysteresis gap is u_descending(v) - u_ascending(v) at equal v (both branches
interpolated on a common grid); the paper's left asymmetry shows as its peak at v < 0.
"""

from __future__ import annotations

import numpy as np

from ..cosim import simulate
from ._common import ACTUATOR, ExperimentResult, Row, actuator_start, open_system

NAME = "loops"
AMPLITUDES = (3.0, 5.0, 8.0)
PAPER_GAP = {3.0: 1.9, 5.0: 4.7, 8.0: 6.6}  # um, from the identified model (MODEL.md 9)
TOLERANCE = 0.10                            # relative agreement asked of the peak gap


def loop(fmus, amplitude, step=1e-3, frequency=1.0, progress=None):
    """Co-simulate one loop; returns the cosim result (time, plant.v, plant.u)."""
    stop = 2.25 / frequency
    with open_system(fmus, [("plant", ACTUATOR, actuator_start())]) as system:
        system.set_input("plant.v", lambda t: amplitude * np.sin(2 * np.pi * frequency * t))
        return simulate(system, stop, step, outputs=["plant.v", "plant.u"], progress=progress)


def gap(result, amplitude, frequency=1.0, n_grid=801):
    """(v grid, gap(v)) of the second period's loop of ``loop``'s result."""
    t, v, u = result["time"], result["plant.v"], result["plant.u"]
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


def run(fmus, amplitudes=AMPLITUDES, step=1e-3, progress=None):
    """Loops and gaps for each amplitude B0 (A)."""
    rows, data, peaks = [], {}, {}
    for b0 in amplitudes:
        res = loop(fmus, b0, step=step, progress=progress)
        grid, g = gap(res, b0)
        i = int(np.argmax(g))
        peaks[b0] = (float(g[i]), float(grid[i]))
        data[f"loop_B0={b0:g}"] = res
        gap_arr = np.empty(len(grid), dtype=[("v", float), ("gap", float)])
        gap_arr["v"], gap_arr["gap"] = grid, g
        data[f"gap_B0={b0:g}"] = gap_arr
        paper = PAPER_GAP.get(float(b0))
        holds = bool(grid[i] < 0 and (paper is None or abs(g[i] - paper) <= TOLERANCE * paper))
        rows.append(Row(NAME, f"peak hysteresis gap, B0 = {b0:g} A",
                        f"at v < 0, ~{paper:g} um" if paper else "at v < 0",
                        f"{g[i]:.2f} um at v = {grid[i]:.2f} A", holds, "Fig. 9", "gap.png"))
    return ExperimentResult(NAME, "Hysteresis loops and gap (left asymmetry)", rows, data,
                            {"peaks": peaks})


__all__ = ["run", "loop", "gap", "AMPLITUDES", "PAPER_GAP"]
