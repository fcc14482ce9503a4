"""An actuator of another hysteresis family: an asymmetric Preisach model with first-order
dynamics, closed around the AspiController FMU in Python.

The plant is not ASPI, so no choice of the controller's model parameters reproduces it:
a discrete Preisach model of relays gamma(alpha, beta) on a grid of switching currents
alpha > beta in [-6, 6] A, with the density mu(alpha, beta) = exp(-(alpha - beta) / W) *
exp(-(m - M)^2 / (2 S^2)), m = (alpha + beta) / 2, centred at M < 0 (loops whose gap peaks
at a negative current: left-asymmetric, as the paper's actuator, but with a shape of its
own), plus a reversible linear part. Its output u (um) drives tau x' = -x + u, sampled
with the controller's step (zero-order hold, the AspiActuator FMU's convention; ideal
sensor). The relays start in the demagnetised staircase (up where alpha + beta < 0).

The controller's model is the ASPI model identified from the plant's quasi-static response
to the identification experiment's excitation (``aspifmu.identify`` on the paper's
thresholds and slopes), as a user would obtain it. The cosim master connects FMUs only, so
the loop is stepped here with the controller's raw fmi2 functions (Gauss-Seidel, the
controller first, as ``closed_loop.run_loop``).
"""

from __future__ import annotations

import ctypes
import tempfile

import numpy as np

from .. import identify, paper_parameters
from ..cosim.fmu import ExtractedFMU, Instance
from ..run import PAPER
from ._common import CONTROLLER, fmu_path

__all__ = ["PreisachActuator", "identified_model", "closed_loop"]

V_RANGE = 6.0          # A: relays switch within [-V_RANGE, V_RANGE]
LEVELS = 25            # switching currents on the grid
WIDTH = 1.5            # A: W, decay of the density with the loop width
CENTRE, SPREAD = -1.0, 2.5   # A: M and S, the density's centre and spread of loop centres
RELAYS_UM = 5.0        # um: half the output swing of all relays (sum of mu)
LINEAR_UM_PER_A = 0.9  # um/A: the reversible part


class PreisachActuator:
    """The plant: ``step(v, h)`` applies v over [t, t + h) and returns (x(t + h), u)."""

    def __init__(self, tau=PAPER.tau, x0=0.0):
        grid = np.linspace(-V_RANGE, V_RANGE, LEVELS)
        a, b = np.meshgrid(grid, grid, indexing="ij")
        keep = a > b
        self.alpha, self.beta = a[keep], b[keep]
        m, w = 0.5 * (self.alpha + self.beta), self.alpha - self.beta
        mu = np.exp(-w / WIDTH) * np.exp(-(m - CENTRE) ** 2 / (2 * SPREAD ** 2))
        self.mu = RELAYS_UM * mu / mu.sum()
        self.state = np.where(m < 0, 1.0, -1.0)
        self.tau, self.x = float(tau), float(x0)

    def output(self, v):
        """u = Preisach[v] after the input moved to v (relays switched, memory kept)."""
        self.state[self.alpha <= v] = 1.0
        self.state[self.beta >= v] = -1.0
        return LINEAR_UM_PER_A * v + float(self.mu @ self.state)

    def series(self, v):
        """u for each sample of v, in order (the memory moves with it)."""
        return np.array([self.output(float(x)) for x in v])

    def step(self, v, h):
        u = self.output(v)
        decay = np.exp(-h / self.tau)
        self.x = decay * self.x + (1.0 - decay) * u
        return self.x, u


def identified_model(step=PAPER.step, duration=10.0):
    """The ASPI model identified from a fresh plant's quasi-static response to
    v = 6 e^{-0.25 t} sin 2 pi t (the identification experiment's excitation), on the paper's
    thresholds and slopes; returns (AspiParameters, IdentificationReport)."""
    from .identification import excitation

    t = step * np.arange(int(round(duration / step)) + 1)
    v = excitation(t)
    u = PreisachActuator().series(v)
    p = paper_parameters()
    return identify(v, u, p.r, p.c)


def closed_loop(fmus, controller_start, reference, stop_time, step, tau=PAPER.tau, x0=0.0):
    """The controller FMU (start values ``controller_start``; its x is set to x0) around a
    fresh PreisachActuator; returns the tracking array of ``closed_loop.run_loop``'s fields
    that a Python plant has (time, x, xd, e, v, u, inFunnel) and the controller's funnelResets
    and chatter."""
    plant = PreisachActuator(tau=tau, x0=x0)
    n = int(round(stop_time / step))
    t = step * np.arange(n)
    xd, dxd = reference.xd(t), reference.dxd(t)
    out = np.empty(n, dtype=[("time", float), ("x", float), ("xd", float), ("e", float),
                             ("v", float), ("u", float), ("inFunnel", bool),
                             ("funnelResets", np.int32), ("chatter", float)])
    with tempfile.TemporaryDirectory() as unzip_root:
        model = ExtractedFMU(fmu_path(fmus, CONTROLLER), unzip_root)
        inst = Instance("controller", model)
        try:
            start = dict(controller_start, x=float(x0), xd=float(xd[0]), dxd=float(dxd[0]))
            inst.setup(0.0, stop_time)
            for name, value in start.items():
                vtype = model.variables[name].type
                inst.set_values(vtype, [name], [value])
            inst.exit_initialization(0.0)
            vr = lambda names: (ctypes.c_uint * len(names))(  # noqa: E731
                *[model.variables[n].valueReference for n in names])
            in_vr, out_vr = vr(["x", "xd", "dxd"]), vr(["v", "chatter"])
            flag_vr, count_vr = vr(["inFunnel"]), vr(["funnelResets"])
            inputs, v = (ctypes.c_double * 3)(), (ctypes.c_double * 2)()
            flag, count = (ctypes.c_int * 1)(), (ctypes.c_int * 1)()
            fns, c = inst.fns, inst.component
            x = float(x0)
            for k in range(n):
                inputs[0], inputs[1], inputs[2] = x, xd[k], dxd[k]
                fns["fmi2SetReal"](c, in_vr, 3, inputs)
                inst.check("fmi2DoStep", fns["fmi2DoStep"](c, t[k], step, 1), t[k])
                fns["fmi2GetReal"](c, out_vr, 2, v)
                fns["fmi2GetBoolean"](c, flag_vr, 1, flag)
                fns["fmi2GetInteger"](c, count_vr, 1, count)
                out[k] = (t[k], x, xd[k], x - xd[k], v[0], 0.0, bool(flag[0]), count[0], v[1])
                x, out["u"][k] = plant.step(v[0], step)
        finally:
            inst.free()
    return out

