"""What a user reads after a sweep: the summary text and the pass/fail map.

``summary(table, spec)`` counts the runs that held the funnel, failed or not, and lists
the worst cases (largest late error, failures first) with their factor values.
``pass_fail_map(table, spec, path)`` draws the map over the spec's ``[plot]`` axes: one
cell per (x, y) pair, coloured by the worst late error max |e| over the last 5 s of the
runs in that cell (the other factors vary inside a cell), marked with a circle when every
run there held the funnel and a cross when one did not (a grey cross: a run failed).
"""

from __future__ import annotations

import math
from typing import List

import numpy as np
import pyarrow as pa

__all__ = ["summary", "pass_fail_map", "draw_map", "cells"]


def _fmt(value):
    if isinstance(value, float):
        return f"{value:.4g}"
    return str(value)


def summary(table: pa.Table, spec, worst: int = 5) -> str:
    """A few lines: totals, held/failed counts, the worst runs with their factor values."""
    rows = table.to_pylist()
    n = len(rows)
    failed = [r for r in rows if r["error"] is not None]
    held = [r for r in rows if r["funnel_held"]]
    lines = [f"{n} runs: {len(held)} held the funnel, {n - len(held) - len(failed)} did not, "
             f"{len(failed)} failed"]
    ok = [r for r in rows if r["error"] is None]
    if ok:
        e = np.array([r["e_late_max"] for r in ok])
        lines.append(f"late error max |e| (last 5 s): median {np.median(e):.4g} um, "
                     f"worst {np.max(e):.4g} um")
    ranked = failed + sorted((r for r in ok), key=lambda r: (r["funnel_held"],
                                                             -r["e_late_max"]))
    if ranked:
        lines.append("worst cases:")
    for r in ranked[:worst]:
        factors = ", ".join(f"{k} = {_fmt(r[k])}" for k in spec.swept)
        if r["error"] is not None:
            msg = [part.strip() for part in r["error"].splitlines() if part.strip()]
            # the first line says which call failed, the last one (the FMU's log) why
            what = "FAILED: " + msg[0][:160] + (f" ... {msg[-1][:160]}" if len(msg) > 1 else "")
        else:
            what = (f"{'held' if r['funnel_held'] else 'NOT held'} "
                    f"(resets {r['funnel_resets']}), late max |e| {r['e_late_max']:.4g} um, "
                    f"chatter {r['chatter']:.2f}, rms dv {r['dv_rms']:.3g} A")
        lines.append(f"  run {r['index']} [{r['run_id']}] {factors}: {what}")
    return "\n".join(lines)


def cells(table: pa.Table, x: str, y: str):
    """(xs, ys, worst late error [iy, ix], all held [iy, ix], any failed [iy, ix])."""
    rows = table.to_pylist()
    xs = sorted({r[x] for r in rows})
    ys = sorted({r[y] for r in rows})
    err = np.full((len(ys), len(xs)), np.nan)
    held = np.ones((len(ys), len(xs)), dtype=bool)
    failed = np.zeros((len(ys), len(xs)), dtype=bool)
    for r in rows:
        i, j = ys.index(r[y]), xs.index(r[x])
        if r["error"] is not None:
            failed[i, j] = True
            held[i, j] = False
            continue
        held[i, j] &= bool(r["funnel_held"])
        e = r["e_late_max"]
        if math.isfinite(e):
            err[i, j] = e if math.isnan(err[i, j]) else max(err[i, j], e)
    return xs, ys, err, held, failed


def _positions(values: List):
    """Plot positions: the values themselves when numeric (log-spaced when they span
    more than a decade), else 0, 1, 2 ... with the values as labels."""
    if all(isinstance(v, (int, float)) for v in values):
        arr = np.asarray(values, dtype=float)
        if len(arr) >= 2 and np.all(arr > 0) and arr.max() / arr.min() >= 10:
            return np.log10(arr), "log"
        return arr, "linear"
    return np.arange(len(values), dtype=float), "category"


def pass_fail_map(table: pa.Table, spec, path, title=None):
    """Draw the pass/fail map over the [plot] axes into ``path`` (PNG); returns the path."""
    import matplotlib.pyplot as plt

    fig = draw_map(table, spec, title)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def draw_map(table: pa.Table, spec, title=None):
    """The pass/fail map as a matplotlib Figure (Agg backend)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.colors import LogNorm

    x, y = spec.plot.get("x"), spec.plot.get("y")
    if x is None or y is None:
        raise ValueError("the spec has no [plot] x and y: no map to draw")
    xs, ys, err, held, failed = cells(table, x, y)
    px, xscale = _positions(xs)
    py, yscale = _positions(ys)
    gx, gy = np.meshgrid(px, py)
    fig, ax = plt.subplots(figsize=(6.5, 5))
    finite = err[np.isfinite(err)]
    norm = None
    if finite.size and finite.min() > 0 and finite.max() / finite.min() > 20:
        norm = LogNorm(vmin=finite.min(), vmax=finite.max())
    sc = ax.scatter(gx[held], gy[held], c=err[held], marker="o", s=160, norm=norm,
                    cmap="viridis", edgecolors="k", label="funnel held")
    bad = ~held & ~failed
    ax.scatter(gx[bad], gy[bad], c=err[bad], marker="X", s=180, norm=sc.norm,
               cmap="viridis", edgecolors="r", label="funnel not held")
    if failed.any():
        ax.scatter(gx[failed], gy[failed], c="0.6", marker="x", s=120, label="run failed")
    fig.colorbar(sc, ax=ax, label="late error max |e|, last 5 s (µm)")
    for axis, vals, pos, _scale, setter in (("x", xs, px, xscale, ax.set_xticks),
                                           ("y", ys, py, yscale, ax.set_yticks)):
        setter(pos)
        labels = [_fmt(v) for v in vals]
        (ax.set_xticklabels if axis == "x" else ax.set_yticklabels)(labels)
    ax.set_xlabel(_axis_label(x, xscale))
    ax.set_ylabel(_axis_label(y, yscale))
    ax.set_title(title or f"Sweep: {len(table)} runs, funnel held / not held")
    ax.margins(0.12)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    fig.legend(*ax.get_legend_handles_labels(), loc="lower center", ncol=3, fontsize=8)
    return fig


def _axis_label(name, scale):
    from .factors import FACTORS
    unit = FACTORS[name].unit
    label = name + (f" ({unit})" if unit not in ("-", "1") else "")
    return label + (" [log scale]" if scale == "log" else "")
