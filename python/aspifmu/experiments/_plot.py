"""Matplotlib helpers shared by the experiments' figures (Agg backend, no display)."""

from __future__ import annotations

__all__ = ["pyplot", "subplots", "legend_outside", "ylim_including"]


def pyplot():
    """matplotlib.pyplot on the Agg backend (figures are only written to files)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def legend_outside(ax, **kw):
    """The legend to the right of the axes, so that it never covers data (the constrained
    layout of ``subplots`` makes room for it inside the figure)."""
    kw.setdefault("fontsize", 8)
    return ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kw)


def ylim_including(ax, *series, margin=0.08):
    """Set the y range to include every value of the given arrays (with a margin), so that
    a line listed in the legend is visible in its panel."""
    import numpy as np

    lo = min(float(np.min(s)) for s in series)
    hi = max(float(np.max(s)) for s in series)
    pad = margin * (hi - lo if hi > lo else max(abs(hi), 1.0))
    ax.set_ylim(lo - pad, hi + pad)


def subplots(*args, **kw):
    """pyplot.subplots with the constrained layout, which makes room for the legends
    placed outside the axes by legend_outside."""
    kw.setdefault("layout", "constrained")
    return pyplot().subplots(*args, **kw)
