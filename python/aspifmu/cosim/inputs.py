"""External inputs on the time grid: every kind of ``System.set_input`` value turned into
one array of values at the communication points, computed once before the run."""

from __future__ import annotations

import numpy as np

__all__ = ["input_values"]


def input_values(path, spec, times):
    """Values of the external input ``path`` at the communication points ``times``.

    spec: a callable f(t) (called at each t_k), a 0-d array (constant), a 1-D array of one
    value per communication point, or an (m, 2) array of (t, value) rows linearly
    interpolated (held constant outside its time range).
    """
    if callable(spec):
        return np.array([float(spec(t)) for t in times], dtype=float)
    if spec.ndim == 0:
        return np.full(len(times), float(spec))
    if spec.ndim == 1:
        if len(spec) != len(times):
            raise ValueError(
                f"input '{path}': a sampled array must have one value per communication "
                f"point ({len(times)} for this run), got {len(spec)}; or give (t, value) rows")
        return spec.astype(float)
    return np.interp(times, spec[:, 0], spec[:, 1])
