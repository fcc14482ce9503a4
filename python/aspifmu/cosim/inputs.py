"""External inputs on the time grid: every kind of ``System.set_input`` value turned into
one array of values at the communication points, computed once before the run (both
stepping engines read the same array, so their inputs are bit-identical)."""

from __future__ import annotations

import numpy as np

__all__ = ["input_values"]


def input_values(path, spec, times):
    """Values of the external input ``path`` at the communication points ``times``.

    spec: a callable, a 0-d array (constant), a 1-D array of one value per communication
    point, or an (m, 2) array of (t, value) rows linearly interpolated (held constant
    outside its time range). A callable is first given the whole grid (a read-only array):
    if it returns an array of the grid's shape, that is the input; otherwise (it returns
    something else or raises) it is called at each t_k.
    """
    if callable(spec):
        grid = times.view()
        grid.flags.writeable = False
        try:
            whole = spec(grid)
        except Exception:  # a scalar function of t, e.g. math.sin or an if on t
            whole = None
        if isinstance(whole, np.ndarray) and whole.shape == times.shape:
            return np.asarray(whole, dtype=float)   # no copy: the master only reads it
        return np.fromiter((float(spec(t)) for t in times), dtype=float, count=len(times))
    if spec.ndim == 0:
        return np.full(len(times), float(spec))
    if spec.ndim == 1:
        if len(spec) != len(times):
            raise ValueError(
                f"input '{path}': a sampled array must have one value per communication "
                f"point ({len(times)} for this run), got {len(spec)}; or give (t, value) rows")
        return np.asarray(spec, dtype=float)
    return np.interp(times, spec[:, 0], spec[:, 1])
