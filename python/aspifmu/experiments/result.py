"""What an experiment hands to the report: typed runs, claims, figures and tables.

An experiment owns everything it shows. ``aspifmu.report`` only lays these out (CSV files,
figure files, Markdown tables); it never looks inside a run or special-cases an experiment.

A claim's ``kind`` says how the paper's value may be read:

* ``Kind.PAPER`` -- the paper's value comes from its simulations, its printed numbers, its
  theory or the qualitative shape of its figures, i.e. from the conditions this project
  reproduces; ``holds`` is computed (True/False).
* ``Kind.HARDWARE`` -- the paper's value was measured on its hardware (unmodelled dynamics,
  a real sensor); it is shown in the report's "paper (hardware)" column for reference and is
  never marked as held or beaten (``holds`` is None).
* ``Kind.CHECK`` -- the paper gives no value; a check of this project's own (e.g. that the
  identification recovers the actuator it was run on); ``holds`` is computed or None.
"""

from __future__ import annotations

import enum
import re
from dataclasses import dataclass, field
from typing import Any, Callable, List, Mapping, Optional, Sequence, Tuple

import numpy as np

__all__ = ["Kind", "Claim", "Run", "Figure", "Table", "ExperimentResult"]


class Kind(enum.Enum):
    """How a claim's paper value compares with this run (see the module docstring)."""

    PAPER = "paper"
    HARDWARE = "hardware"
    CHECK = "check"


@dataclass(frozen=True)
class Claim:
    """One line of the report.

    what:         the quantity, e.g. "peak hysteresis gap, B0 = 3 A"
    paper:        the paper's value (or, for Kind.CHECK, what this project expects)
    this_run:     this run's value, formatted with units
    kind:         Kind.PAPER, Kind.HARDWARE or Kind.CHECK
    holds:        True/False for a comparable claim; None when not a pass/fail claim
    paper_figure: the paper's figure or section, e.g. "Fig. 9"
    figure:       name of this experiment's figure showing it ("" for none)
    """

    what: str
    paper: str
    this_run: str
    kind: Kind
    holds: Optional[bool] = None
    paper_figure: str = ""
    figure: str = ""

    def __post_init__(self):
        if not isinstance(self.kind, Kind):
            raise TypeError(f"Claim {self.what!r}: kind must be a Kind, not {self.kind!r}")
        if self.holds is not None and not isinstance(self.holds, bool):
            raise TypeError(f"Claim {self.what!r}: holds must be True, False or None")
        if self.kind is Kind.PAPER and self.holds is None:
            raise ValueError(f"Claim {self.what!r}: a comparable paper value needs holds "
                             "True/False (use Kind.CHECK for information)")
        if self.kind is Kind.HARDWARE and self.holds is not None:
            raise ValueError(f"Claim {self.what!r}: a hardware value is never held; "
                             "give holds=None")

    @property
    def verdict(self) -> str:
        """'yes', 'NO' or '-' (not a pass/fail claim)."""
        return "-" if self.holds is None else ("yes" if self.holds else "NO")


_NAME = re.compile(r"^[A-Za-z0-9_.-]+$")


@dataclass(frozen=True)
class Run:
    """One simulated (or derived) series of an experiment.

    name:       file-safe identifier, unique within the experiment (the CSV is
                ``<experiment>_<name>.csv``)
    label:      what a reader sees, e.g. "B0 = 3 A"
    parameters: the run's parameters by name, e.g. {"B0": 3.0}
    result:     numpy structured array (a cosim result or a derived series)
    """

    name: str
    label: str
    parameters: Mapping[str, Any]
    result: np.ndarray

    def __post_init__(self):
        if not _NAME.match(self.name):
            raise ValueError(f"Run name {self.name!r}: use letters, digits, '_', '.', '-'")
        if getattr(self.result, "dtype", None) is None or self.result.dtype.names is None:
            raise TypeError(f"Run {self.name!r}: result must be a numpy structured array")


@dataclass(frozen=True)
class Figure:
    """A figure of an experiment: ``draw()`` returns a matplotlib Figure (the report saves
    it as ``<name>.<format>`` and closes it)."""

    name: str
    draw: Callable[[], Any]

    def __post_init__(self):
        if not _NAME.match(self.name):
            raise ValueError(f"Figure name {self.name!r}: use letters, digits, '_', '.', '-'")


@dataclass(frozen=True)
class Table:
    """A small table of values with a caption (cells already formatted)."""

    caption: str
    columns: Tuple[str, ...]
    rows: Tuple[Tuple[str, ...], ...]

    def __post_init__(self):
        for row in self.rows:
            if len(row) != len(self.columns):
                raise ValueError(f"Table {self.caption!r}: row {row!r} has {len(row)} cells "
                                 f"for {len(self.columns)} columns")


@dataclass(kw_only=True)
class ExperimentResult:
    """Everything an experiment shows.

    name:          identifier (module name), e.g. "closed_loop"
    title:         section title
    paper_figures: the paper's figures it reproduces, e.g. "Figs 14-16"
    description:   Markdown paragraph(s): setup and what the numbers show
    runs, claims, figures, tables: as their types say
    notes:         further Markdown paragraphs placed after the tables
    """

    name: str
    title: str
    paper_figures: str = ""
    description: str = ""
    runs: List[Run] = field(default_factory=list)
    claims: List[Claim] = field(default_factory=list)
    figures: List[Figure] = field(default_factory=list)
    tables: List[Table] = field(default_factory=list)
    notes: List[str] = field(default_factory=list)

    @property
    def holds(self) -> bool:
        """No claim fails (claims without a verdict do not count)."""
        return all(c.holds is not False for c in self.claims)

    def run(self, name: str) -> Run:
        """The run called ``name``."""
        for r in self.runs:
            if r.name == name:
                return r
        raise KeyError(f"{self.name}: no run {name!r} (runs: "
                       f"{', '.join(r.name for r in self.runs)})")

    def runs_where(self, **parameters) -> Sequence[Run]:
        """The runs whose parameters include the given values."""
        return [r for r in self.runs
                if all(k in r.parameters and r.parameters[k] == v for k, v in parameters.items())]


def doc_body(doc: Optional[str]) -> str:
    """A module docstring without its summary line, paragraphs joined for Markdown."""
    paragraphs = (doc or "").strip().split("\n\n")[1:]
    return "\n\n".join(" ".join(p.split()) for p in paragraphs)
