"""Several records fitted with one set of weights and one tau (docs/parameter-file.md,
"Several records").

Characterisation data are often several records, each starting from its own state (a
major loop and first-order reversal curves, runs at different amplitudes). Joined into
one series they would be read as one history: the operators would carry the memory of
one record into the next and the lag would carry its displacement. Here each record is
its own history instead: its operators start from the demagnetised state (every memory
0, as the model starts a simulation) at its first input, and with dynamics its lag
starts from an initial displacement of its own (identified, one weight per record, or
given). The squared residual, its Gram matrix and its slope in log tau are the sums over
the records, so the tau search (aspifmu.tau_search) runs on ``MultiFit`` as on one
record.
"""
from __future__ import annotations

from typing import List, Optional, Sequence

import numpy as np

from .tau_search import DynamicFit, gram_nnls

__all__ = ["MultiFit", "as_records"]


def as_records(v, x):
    """([v_1, ...], [x_1, ...], True) for a list of records, ([v], [x], False) for one
    series: records are given as lists or tuples whose items are series themselves."""
    many = isinstance(v, (list, tuple)) and len(v) > 0 and np.ndim(v[0]) == 1
    if not many:
        return [v], [x], False
    if not (isinstance(x, (list, tuple)) and len(x) == len(v)):
        raise ValueError(f"x: give one displacement series per record ({len(v)} records of v)")
    return list(v), list(x), True


class MultiFit:
    """The tau search's work problem of several records: ``parts`` are one DynamicFit per
    record, all with the same regressor columns.

    The unknowns are the shared weights (``nw``) followed by the initial displacement of
    each record whose x0 is identified (either sign, ``free``)."""

    def __init__(self, parts: Sequence[DynamicFit]):
        self.parts = list(parts)
        self.dt = self.parts[0].dt
        self.nw = self.parts[0].nw
        self.x = np.concatenate([p.x for p in self.parts])
        self._column: List[Optional[int]] = []
        k = self.nw
        for p in self.parts:
            self._column.append(k if p.free is not None else None)
            k += 0 if p.free is None else 1
        self.k = k
        self.free = [j for j in self._column if j is not None] or None
        self._solved = (None, None)

    def _own(self, y: np.ndarray, i: int) -> np.ndarray:
        """Record i's unknowns (its DynamicFit's layout) out of the shared vector y."""
        j = self._column[i]
        return y[:self.nw] if j is None else np.append(y[:self.nw], y[j])

    def gram(self, s: float) -> np.ndarray:
        """The Gram matrix of the stacked work matrix: the records' Gram matrices added,
        each record's x0 column its own."""
        nw, k = self.nw, self.k
        W = np.zeros((k + 1, k + 1))
        for p, j in zip(self.parts, self._column, strict=True):
            Wp = p.gram(s)
            idx = list(range(nw)) + ([] if j is None else [j]) + [k]
            W[np.ix_(idx, idx)] += Wp
        return W

    def cost(self, s: float) -> float:
        """The residual norm at s (from the Gram matrix)."""
        y, cost = gram_nnls(self.gram(s), self.free)
        return cost if y is not None else float("inf")

    def weights(self, s: float) -> Optional[np.ndarray]:
        """The NNLS solution at s (that of the last slope evaluation when it was at s)."""
        if self._solved[0] == s:
            return self._solved[1]
        return gram_nnls(self.gram(s), self.free)[0]

    def slope(self, s: float) -> float:
        """f'(s) of the squared residual summed over the records, at the shared weights."""
        y, _cost = gram_nnls(self.gram(s), self.free)
        self._solved = (s, y)
        if y is None:
            return float("nan")
        return sum(p.residual_slope(s, self._own(y, i)) for i, p in enumerate(self.parts))

    def fill(self, s: float) -> np.ndarray:
        """The stacked work matrix (n, k + 1), Fortran order, each record's x0 column zero
        outside its rows."""
        nw, k = self.nw, self.k
        M = np.zeros((self.x.size, k + 1), order="F")
        row = 0
        for p, j in zip(self.parts, self._column, strict=True):
            Mp = p.fill(s)
            rows = slice(row, row + Mp.shape[0])
            M[rows, :nw] = Mp[:, :nw]
            if j is not None:
                M[rows, j] = Mp[:, nw]
            M[rows, k] = Mp[:, -1]
            row += Mp.shape[0]
        return M

    def split(self, y: np.ndarray) -> List[float]:
        """Each record's initial displacement: its weight in y, or the one given."""
        return [float(y[j]) if j is not None else float(p.x0)
                for p, j in zip(self.parts, self._column, strict=True)]
