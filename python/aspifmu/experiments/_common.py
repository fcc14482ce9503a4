"""Shared pieces of the experiments: report rows, results, FMU lookup."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Dict, List, Optional

import numpy as np

from ..cosim import System

ACTUATOR = "AspiActuator"
CONTROLLER = "AspiController"

# the paper's figures each experiment is held against (Li, Su, Chen 2014)
PAPER_FIGURES = {
    "identification": "Figs 10-11",
    "loops": "Figs 8-9",
    "compensation": "Fig. 13",
    "closed_loop": "Figs 14-16",
}


@dataclass
class Row:
    """One line of the report: a claim of the paper and what this run gives."""

    experiment: str
    quantity: str
    paper: str
    this_run: str
    holds: Optional[bool]   # None: shown for comparison only, not a pass/fail claim
    paper_figure: str = ""  # the paper's figure, e.g. "Fig. 9" (default: the experiment's)
    figure: str = ""        # this run's PNG (aspifmu.report's file name; default: the first)

    @property
    def verdict(self) -> str:
        return "-" if self.holds is None else ("yes" if self.holds else "NO")


@dataclass
class ExperimentResult:
    name: str                      # module name, e.g. "closed_loop"
    title: str
    rows: List[Row]
    data: Dict[str, np.ndarray]    # label -> structured array (cosim result or derived)
    extra: Dict[str, Any] = field(default_factory=dict)

    @property
    def holds(self) -> bool:
        return all(r.holds is not False for r in self.rows)


def fmu_path(fmus, identifier):
    try:
        return fmus[identifier]
    except (KeyError, TypeError):
        raise ValueError(f"no {identifier} FMU given (fmus = {fmus!r}); build them with "
                         "aspifmu.fmubuild.build_fmus()") from None


def actuator_start(x0=0.0, tau=0.1, resolution=0.0, noise=0.0, seed=1, params=None):
    """Start values of AspiActuator: dynamics, sensor and optionally a hysteresis model."""
    from .. import start_values

    start = {"x0": float(x0), "tau": float(tau), "sensorResolution": float(resolution),
             "noiseStd": float(noise), "seed": int(seed)}
    if params is not None:
        start.update(start_values(params))
    return start


def open_system(fmus, instances):
    """A System with instances [(name, identifier, start_values)]."""
    system = System()
    for name, ident, start in instances:
        system.add(name, fmu_path(fmus, ident), start_values=start)
    return system

