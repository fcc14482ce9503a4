"""The PI and the ASPI model side by side (paper Sec. 3.2, Table 1, Fig. 2).

The paper illustrates its model with selected densities (Table 1): the PI model
P[v] = integral over r in [0, 4] of p(r) F_r[v] dr with p(r) = 0.4 e^{-0.01 (r + 1/6)},
and the ASPI model P[v] + H[v] with H = R1 sat(H1 / R1), R1 = 10,
H1[v] = integral over c in [1, 4] of chi(c) Psi_c[v] dc + g(v), chi(c) = 0.02 e^{-0.1 (c - 1)},
g(v) = 0.8 arctan(3 v - 2) - 0.05 v^2 + 0.05 v. (The paper's text lost its minus signs in
extraction; they are read back where a sign is missing between terms. Table 1 gives no
linear term: p0 = 0.) The densities are discretised by the midpoint rule into 16 plays on
[0, 4] and 8 shifts on [1, 4] (the C core's capacities); the play and shift operators are
the C core's (``aspifmu.pi_operator``, ``aspifmu.shift_part``). Table 1's arctan g cannot
be written in the FMUs' g(v) = -g1 v^2 + g2, so this figure is computed with the core
directly, not co-simulated; H1 stays far inside R1 = 10 (checked), so the saturation is
inactive. The input is v = 4 e^{-0.2 t} sin 2 pi t over 10 s (nested loops), and
v = 4 sin 2 pi t for the hysteresis gap of the outer loop over its second period.

The paper's point, as its Fig. 2 shows it: the PI model's loops are centrally symmetric,
so its hysteresis gap peaks at v = 0; the ASPI model's loop is left-asymmetric, its gap
peaks at v < 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import pi_operator, shift_part
from ..params import AspiParameters
from ..run import PAPER
from ._plot import legend_outside, subplots
from .loops import loop_gap
from .result import Claim, ExperimentResult, Figure, Kind, Run, doc_body

__all__ = ["run", "table1_models", "responses", "PiVersusAspiResult"]

NAME = "pi_versus_aspi"
R_RANGE, C_RANGE, R1 = (0.0, 4.0), (1.0, 4.0), 10.0
N_PLAY, N_SHIFT = 16, 8
STEP = PAPER.step       # s
SYMMETRIC_PEAK = 0.05   # A: |v_p| of a gap peak "at v = 0" (the grid resolution is 0.01 A)


def density_p(r):
    return 0.4 * np.exp(-0.01 * (r + 1.0 / 6.0))


def density_chi(c):
    return 0.02 * np.exp(-0.1 * (c - 1.0))


def g_table1(v):
    return 0.8 * np.arctan(3.0 * v - 2.0) - 0.05 * v ** 2 + 0.05 * v


def _midpoints(lo, hi, n):
    width = (hi - lo) / n
    return lo + width * (np.arange(n) + 0.5), width


def table1_models():
    """(p, r) of the discretised PI density and the shift-only AspiParameters of chi."""
    r, dr = _midpoints(*R_RANGE, N_PLAY)
    c, dc = _midpoints(*C_RANGE, N_SHIFT)
    # p0 = 1 is never used: shift_part evaluates the shifts alone (g1 = g2 = 0, no clip)
    shifts = AspiParameters(p0=1.0, p=[], r=[], q=density_chi(c) * dc, c=c, g1=0.0, g2=0.0,
                            R1=1e9)
    return density_p(r) * dr, r, shifts


def responses(v):
    """(PI output, ASPI output) of Table 1's models for the input series v."""
    p, r, shifts = table1_models()
    u_pi = pi_operator(0.0, p, r, v)
    h1 = shift_part(shifts, v) + g_table1(v)
    if np.max(np.abs(h1)) >= R1:
        raise ValueError(f"v: H1 reaches {np.max(np.abs(h1)):.3g} >= R1 = {R1:g}; the "
                         "saturation would be active (use a smaller input)")
    return u_pi, u_pi + h1


@dataclass(kw_only=True)
class PiVersusAspiResult(ExperimentResult):
    """peaks: "pi" / "aspi" -> (peak gap in the output's units, v of the peak in A)."""

    peaks: dict


def run(fmus=None, *, identification=None, progress=None):
    """Fig. 2 from Table 1 (no FMU involved: see the module docstring)."""
    t = STEP * np.arange(int(round(10.0 / STEP)) + 1)
    v = 4.0 * np.exp(-0.2 * t) * np.sin(2 * np.pi * t)
    u_pi, u_aspi = responses(v)
    resp = np.empty(len(t), dtype=[("time", float), ("v", float), ("u_pi", float),
                                   ("u_aspi", float)])
    resp["time"], resp["v"], resp["u_pi"], resp["u_aspi"] = t, v, u_pi, u_aspi
    tp = STEP * np.arange(int(round(2.25 / STEP)) + 1)
    vp = 4.0 * np.sin(2 * np.pi * tp)
    periodic = responses(vp)
    peaks, gaps = {}, {}
    for key, u in zip(("pi", "aspi"), periodic, strict=False):
        grid, g = loop_gap(tp, vp, u)
        i = int(np.argmax(g))
        peaks[key] = (float(g[i]), float(grid[i]))
        gaps[key] = (grid, g)
    gap_arr = np.empty(len(gaps["pi"][0]), dtype=[("v", float), ("gap_pi", float),
                                                  ("gap_aspi", float)])
    gap_arr["v"], gap_arr["gap_pi"] = gaps["pi"]
    gap_arr["gap_aspi"] = np.interp(gap_arr["v"], *gaps["aspi"])
    (g_pi, v_pi), (g_aspi, v_aspi) = peaks["pi"], peaks["aspi"]
    holds = bool(abs(v_pi) <= SYMMETRIC_PEAK and v_aspi < -SYMMETRIC_PEAK)
    claims = [Claim("PI vs ASPI response, Table 1 densities: peak of the hysteresis gap",
                    "PI symmetric (peak at v = 0), ASPI left-asymmetric (peak at v < 0)",
                    f"PI {g_pi:.2f} at v = {v_pi:.2f} A; ASPI {g_aspi:.2f} at v = "
                    f"{v_aspi:.2f} A", Kind.PAPER, holds, "Fig. 2", "pi_versus_aspi")]
    result = PiVersusAspiResult(
        name=NAME, title="PI versus ASPI model with the densities of Table 1",
        paper_figures="Fig. 2, Table 1", description=doc_body(__doc__),
        runs=[Run("responses", "Table 1 models, v = 4 e^-0.2t sin 2πt", {}, resp),
              Run("gaps", "hysteresis gap, v = 4 sin 2πt", {}, gap_arr)],
        claims=claims, peaks=peaks)
    result.figures = [Figure("pi_versus_aspi", lambda: _draw(resp, gap_arr, peaks))]
    return result


def _draw(resp, gaps, peaks):
    fig, ax = subplots(1, 3, figsize=(16, 4.6))
    for a, key, title in ((ax[0], "u_pi", "PI model"), (ax[1], "u_aspi", "ASPI model")):
        a.plot(resp["v"], resp[key], lw=0.8, label="v = 4 e^{-0.2t} sin 2πt")
        a.axvline(0, color="k", lw=0.4)
        a.set_xlabel("input v")
        a.set_ylabel("output")
        a.set_title(f"{title} (cf. paper Fig. 2)")
        legend_outside(a)
    for key, label in (("pi", "PI model"), ("aspi", "ASPI model")):
        line, = ax[2].plot(gaps["v"], gaps[f"gap_{key}"], lw=1, label=label)
        g, vp = peaks[key]
        ax[2].plot(vp, g, "o", color=line.get_color(), label=f"peak at v = {vp:.2f}")
    ax[2].axvline(0, color="k", lw=0.4)
    ax[2].set_xlabel("input v")
    ax[2].set_ylabel("gap y_down - y_up")
    ax[2].set_title("hysteresis gap of the outer loop, v = 4 sin 2πt")
    legend_outside(ax[2])
    return fig
