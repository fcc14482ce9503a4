"""The ASPI model's construction and its inverse compensator (paper Figs 3, 4 and 12).

Fig. 3 -- one shift operator Psi_c[v] = max(c v, min(v, w)) (weight 1, docs/model.md §1)
driven with v = 4 sin 2 pi t: for c = 2 (a left shift) the loop's hysteresis gap
(downscale minus upscale at equal v, over the second period as in the loops experiment)
peaks at v_p < 0, for c = 0.5 (a right shift) at v_p > 0.

Fig. 4 -- the paper's identified model taken apart, v = 5 sin 2 pi t: its PI part P (p0
and the plays) has a centrally symmetric loop, so its gap is an even function of v; its
shift part H (the three left shifts and g, saturated at R1) has a gap peaking at v < 0;
their sum, the ASPI model Pi = P + H, is left-asymmetric: its gap is not even and peaks at
v < 0. Figs 3 and 4 show operators, so they are computed with the C core directly
(``aspifmu.shift_part``, ``aspifmu.hysteresis``), the code the FMUs run.

Fig. 12 -- the inverse compensator: the paper constructs Pi^-1 from the analytic inverse of
the PI part (docs/model.md §3) and prints its thresholds and weights, which
``aspifmu.pi_inverse`` recomputes from the identified model. The loops v = Pi^-1[u_d]
against u_d are those of AspiController in mode 0 (the exact per-step inverse of
docs/model.md §4) driving AspiActuator (the same model) with u_d = B1 sin 2 pi t, B1 = 2,
5, 10 um, 2.25 s at h = 1e-3 s: the inverse's loops run clockwise (at equal u_d the
ascending branch has the larger current), the mirror of the model's counter-clockwise
loops, and the actuator's u then equals u_d.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import AspiParameters, hysteresis, paper_parameters, pi_inverse, shift_part
from ..run import PAPER
from ._plot import legend_outside, subplots
from .compensation import compensate, compensation_error
from .loops import loop_gap
from .result import Claim, ExperimentResult, Figure, Kind, Run, doc_body

__all__ = ["run", "shift_loop", "parts", "ConstructionResult", "PAPER_INVERSE"]

NAME = "construction"
STEP = PAPER.step
SLOPES = (2.0, 0.5)
SHIFT_AMPLITUDE, PARTS_AMPLITUDE = 4.0, 5.0      # A
AMPLITUDES = (2.0, 5.0, 10.0)                    # um, of u_d (Fig. 12)
# the paper's printed analytic PI inverse of its identified model (Sec. 6.2), 4 decimals
PAPER_INVERSE = {"p0": 35.2113,
                 "r": (0.0028, 1.0438, 1.3381, 1.6721, 2.0902, 3.0161, 3.5290, 4.5752),
                 "p": (-34.0848, -0.1308, -0.1178, -0.1768, -0.0679, -0.0617, -0.0111, -0.0944)}
PRINT = 0.5e-4 + 1e-12   # half a unit of the last printed decimal
EVEN = 1e-9              # um: a gap that is even to rounding
EXACT = 1e-9             # um: the composition Pi[Pi^-1[u_d]] = u_d to rounding


@dataclass(kw_only=True)
class ConstructionResult(ExperimentResult):
    """peaks: series name -> (peak gap in um or A, input at the peak)."""

    peaks: dict


def _time():
    return STEP * np.arange(int(round(2.25 / STEP)) + 1)


def shift_loop(c, amplitude=SHIFT_AMPLITUDE):
    """(t, v, Psi_c[v]) of one shift operator of weight 1 under v = amplitude sin 2 pi t."""
    t = _time()
    v = amplitude * np.sin(2 * np.pi * t)
    one = AspiParameters(p0=1.0, p=[], r=[], q=[1.0], c=[c], g1=0.0, g2=0.0, R1=100.0)
    return t, v, shift_part(one, v)


def parts(params=None, amplitude=PARTS_AMPLITUDE):
    """(t, v, P[v], H[v], Pi[v]) of a model (default: the paper's identified one)."""
    p = params or paper_parameters()
    t = _time()
    v = amplitude * np.sin(2 * np.pi * t)
    pi_only = p.replace(q=np.zeros(len(p.q)), g1=0.0, g2=0.0)
    return t, v, hysteresis(pi_only, v), shift_part(p, v), hysteresis(p, v)


def _series(**columns):
    n = len(next(iter(columns.values())))
    out = np.empty(n, dtype=[(k, float) for k in columns])
    for k, col in columns.items():
        out[k] = col
    return out


def _peak(grid, gap):
    i = int(np.argmax(gap))
    return float(gap[i]), float(grid[i])


def run(fmus, *, identification=None, progress=None):
    """Figs 3, 4 and 12; ``identification`` is not used."""
    runs, claims, peaks, gaps = [], [], {}, {}
    for c in SLOPES:
        t, v, y = shift_loop(c)
        grid, gap = loop_gap(t, v, y)
        peaks[f"shift c={c:g}"] = _peak(grid, gap)
        gaps[f"shift c={c:g}"] = (grid, gap, v, y)
        runs.append(Run(f"shift_c{c:g}", f"shift operator c = {c:g}", {"figure": 3, "c": c},
                        _series(time=t, v=v, output=y)))
    left, right = peaks["shift c=2"], peaks["shift c=0.5"]
    claims.append(Claim("hysteresis gap of a shift operator: peak v_p", "c = 2: v_p < 0; c = 0.5: v_p > 0",
                        f"c = 2: {left[0]:.2f} um at v = {left[1]:.2f} A; c = 0.5: {right[0]:.2f} um "
                        f"at v = {right[1]:.2f} A", Kind.PAPER, left[1] < 0 < right[1], "Fig. 3",
                        "construction_shift"))

    t, v, p_out, h_out, u_out = parts()
    runs.append(Run("parts", "PI part, shift part and ASPI model", {"figure": 4},
                    _series(time=t, v=v, P=p_out, H=h_out, u=u_out)))
    asym = {}
    for name, y in (("PI part", p_out), ("shift part", h_out), ("ASPI model", u_out)):
        grid, gap = loop_gap(t, v, y)
        peaks[name] = _peak(grid, gap)
        asym[name] = float(np.max(np.abs(gap - gap[::-1])))  # the grid is symmetric about 0
        gaps[name] = (grid, gap, v, y)
    claims.append(Claim("PI part's gap is even in v (centrally symmetric loop)", "symmetric",
                        f"max |gap(v) - gap(-v)| = {asym['PI part']:.1g} um", Kind.PAPER,
                        asym["PI part"] <= EVEN, "Fig. 4", "construction_parts"))
    sp, total = peaks["shift part"], peaks["ASPI model"]
    claims.append(Claim("shift part's and ASPI model's gap: peak v_p", "v_p < 0 (left asymmetric)",
                        f"shift part {sp[0]:.2f} um at {sp[1]:.2f} A; ASPI {total[0]:.2f} um at "
                        f"{total[1]:.2f} A, max |gap(v) - gap(-v)| = {asym['ASPI model']:.2f} um",
                        Kind.PAPER, sp[1] < 0 and total[1] < 0 and asym["ASPI model"] > 0.1,
                        "Fig. 4", "construction_parts"))

    p0_inv, p_inv, r_inv = pi_inverse(paper_parameters())
    worst = max(abs(p0_inv - PAPER_INVERSE["p0"]),
                float(np.max(np.abs(np.asarray(r_inv) - PAPER_INVERSE["r"]))),
                float(np.max(np.abs(np.asarray(p_inv) - PAPER_INVERSE["p"]))))
    claims.append(Claim("analytic PI inverse: p0', thresholds r', weights p' of the identified model",
                        "the printed values (Sec. 6.2)", f"max deviation {worst:.2g} (print: 5e-5)",
                        Kind.PAPER, worst <= PRINT, "Fig. 12"))
    inverse_loops = {}
    for b1 in AMPLITUDES:
        res = compensate(fmus, b1, periods=2.25, progress=progress)
        t_c, ud, v_c = res["time"][:-1], res["controller.ud"][1:], res["controller.v"][1:]
        grid, gap = loop_gap(t_c, ud, v_c)     # v_desc - v_asc at equal u_d
        err = float(np.max(np.abs(compensation_error(res))))
        inverse_loops[b1] = (float(np.max(gap)), float(np.min(gap)), err)
        runs.append(Run(f"inverse_B1_{b1:g}", f"B1 = {b1:g} um", {"figure": 12, "B1": b1},
                        _series(time=t_c, ud=ud, v=v_c, u=res["plant.u"][1:])))
    clockwise = all(hi <= EXACT and lo < -0.01 for hi, lo, _ in inverse_loops.values())
    exact = max(e for *_, e in inverse_loops.values())
    claims.append(Claim("inverse compensator's loops v against u_d", "clockwise (the model's mirror)",
                        ", ".join(f"B1 = {b:g}: widest {-lo:.2f} A" for b, (_, lo, _) in
                                  inverse_loops.items()), Kind.PAPER, clockwise, "Fig. 12",
                        "construction_inverse"))
    claims.append(Claim("Pi[Pi^-1[u_d]] with the model equal to the actuator",
                        "u_d (hysteresis cancelled)", f"max |u - u_d| = {exact:.1g} um",
                        Kind.PAPER, exact <= EXACT, "Fig. 12", "construction_inverse"))
    result = ConstructionResult(
        name=NAME, title="The ASPI model's construction and its inverse compensator",
        paper_figures="Figs 3, 4, 12", description=doc_body(__doc__), runs=runs, claims=claims,
        peaks=peaks)
    result.figures = [Figure("construction_shift", lambda: _draw_gaps(gaps, [f"shift c={c:g}" for c in SLOPES],
                                                                      "A", "Fig. 3")),
                      Figure("construction_parts", lambda: _draw_gaps(gaps, ["PI part", "shift part",
                                                                             "ASPI model"], "µm", "Fig. 4")),
                      Figure("construction_inverse", lambda: _draw_inverse(result))]
    return result


def _draw_gaps(gaps, names, unit, fig_label):
    fig, axes = subplots(2, len(names), figsize=(3.2 * len(names), 5.5), squeeze=False)
    for j, name in enumerate(names):
        grid, gap, v, y = gaps[name]
        late = slice(int(round(1.25 / STEP)), None)
        axes[0, j].plot(v[late], y[late], lw=0.9)
        axes[0, j].set_title(name, fontsize=9)
        axes[0, j].set_xlabel("input v (A)")
        axes[1, j].plot(grid, gap, lw=0.9)
        i = int(np.argmax(gap))
        axes[1, j].plot(grid[i], gap[i], "o")
        axes[1, j].axvline(0, color="k", lw=0.5)
        axes[1, j].set_xlabel("input v (A)")
    axes[0, 0].set_ylabel("output (µm)")
    axes[1, 0].set_ylabel("gap: downscale − upscale (µm)")
    fig.suptitle(f"Loops over the second period and their hysteresis gap (cf. paper {fig_label})",
                 fontsize=10)
    return fig


def _draw_inverse(result):
    fig, (a, b) = subplots(1, 2, figsize=(9.0, 4.2))
    for r in result.runs_where(figure=12):
        d = r.result[r.result["time"] >= 1.25 - 1e-9]
        a.plot(d["ud"], d["v"], lw=0.9, label=r.label)
        b.plot(d["ud"], d["u"], lw=0.9, label=r.label)
    a.set_xlabel("u_d (µm)")
    a.set_ylabel("v = Π̂⁻¹[u_d] (A)")
    a.set_title("the inverse compensator (cf. paper Fig. 12)", fontsize=9)
    b.set_xlabel("u_d (µm)")
    b.set_ylabel("u = Π[v] (µm)")
    b.set_title("the actuator behind it: u = u_d", fontsize=9)
    legend_outside(b)
    return fig
