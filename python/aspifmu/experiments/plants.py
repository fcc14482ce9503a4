"""Actuators the identified structure cannot reproduce exactly, simulated in Python, for
checking what identification makes of them (docs/excitation.md).

Each plant maps a current series v (A, v[k] applied over [t_k, t_k+1)) to the measured
displacement x (um) through its hysteresis u = H[v], the first-order lag
tau x' = -x + u (the exact discretisation the actuator FMU uses, x[0] = 0) and the
experiment's sensor (Gaussian noise, then quantisation to a resolution, as
fmu_src/sources/sensor.c):

* ``random_threshold_aspi(seed)`` -- the paper's actuator with its play thresholds
  redrawn at random (another number of them, the weights spread over them) and its shift
  slopes moved: an ASPI actuator whose thresholds differ from any fitted ones;
* ``PreisachActuator`` -- an asymmetric Preisach model (a grid of relay hysterons with a
  skewed density and a quadratic term), not of the ASPI family at all.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core, paper_parameters
from ..operators import hysteresis
from ..params import AspiParameters
from ..run import SENSOR

__all__ = ["random_threshold_aspi", "PreisachActuator", "measure", "NOISE_STD",
           "RESOLUTION"]

NOISE_STD = SENSOR.noise_std     # um, the sensor noise of the checks
RESOLUTION = SENSOR.resolution   # um, the experiment's quantisation


def random_threshold_aspi(seed: int = 1) -> AspiParameters:
    """The paper's actuator with 6..12 play thresholds drawn uniformly in (0, 1.2 r_max)
    (sorted), the total play weight of the paper spread over them at random, and the shift
    slopes scaled by a random factor in [0.9, 1.1] (kept > 1)."""
    rng = np.random.default_rng(seed)
    paper = paper_parameters()
    n = int(rng.integers(6, 13))
    r = np.sort(rng.uniform(0.02, 1.2 * float(np.max(paper.r)), n))
    share = rng.dirichlet(np.ones(n))
    p = float(np.sum(paper.p)) * share
    c = np.maximum(1.01, paper.c * rng.uniform(0.9, 1.1, paper.c.size))
    return paper.replace(p=p, r=r, c=c)


@dataclass(frozen=True)
class PreisachActuator:
    """u = k v + sum_{alpha >= beta} mu(alpha, beta) gamma_{alpha beta}[v] - g v^2 on an
    n x n grid of switching currents over [-v_max, v_max] (A): a relay gamma is +1 once v
    reached alpha and -1 once it fell to beta. It starts demagnetised (+1 where
    alpha + beta < 0, the state a decaying alternating current leaves), its output then
    taken as u = 0 (the displacement is measured from there). The density mu is a
    Gaussian in the relay's half-width and centre, its centre shifted to positive
    currents and its spread larger on one side: loops that are neither symmetric nor of
    play-operator shape."""

    v_max: float = 6.5
    n: int = 48
    gain: float = 1.6        # um/A, the reversible part k
    weight: float = 14.0     # um, sum of mu over the grid (half the relay swing)
    quadratic: float = 0.06  # um/A^2, g

    def relays(self):
        """(alpha, beta, mu) of the grid's relays."""
        levels = np.linspace(-self.v_max, self.v_max, self.n)
        a, b = np.meshgrid(levels, levels, indexing="ij")
        keep = a > b
        a, b = a[keep], b[keep]
        half, centre = 0.5 * (a - b), 0.5 * (a + b)
        spread = np.where(centre > 0.4, 4.0, 2.5)   # asymmetric in the centre
        mu = (np.exp(-(half / 1.6) ** 2) * np.exp(-((centre - 0.4) / spread) ** 2)
              * (1.0 + 0.3 * a / self.v_max))
        return a, b, self.weight * mu / np.sum(mu)

    def hysteresis(self, v) -> np.ndarray:
        """u = H[v] (um) for the current series v (A)."""
        v = np.asarray(v, dtype=float)
        a, b, mu = self.relays()
        order = np.argsort(a)
        a, b, mu = a[order], b[order], mu[order]
        state = np.where(a + b < 0.0, 1.0, -1.0)
        offset = mu @ state
        out = np.empty(v.size)
        for i, vi in enumerate(v):
            state[a <= vi] = 1.0
            state[b >= vi] = -1.0
            out[i] = mu @ state
        return self.gain * v + (out - offset) - self.quadratic * v * v


def measure(plant, v, dt: float, tau: float, noise_std: float = NOISE_STD,
            resolution: float = RESOLUTION, seed: int = 0) -> np.ndarray:
    """x (um) measured of ``plant`` (AspiParameters or PreisachActuator) under the current
    series v sampled every dt (s): the hysteresis, the lag of time constant tau (s) from
    x = 0, Gaussian noise of std noise_std (um) and quantisation to resolution (um)."""
    v = np.ascontiguousarray(v, dtype=float)
    u = hysteresis(plant, v) if isinstance(plant, AspiParameters) else plant.hysteresis(v)
    x = _core.filter_first_order(dt, tau, 0.0, u)
    x = x + noise_std * np.random.default_rng(seed).standard_normal(x.size)
    return resolution * np.round(x / resolution) if resolution > 0.0 else x
