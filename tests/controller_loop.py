"""AspiController -> AspiActuator closed loop for the controller tests: a fixed-step master on
the raw FMI functions of two test hosts (tests/fmu/host.py), with either timing a user meets:

* ``jacobi=False`` (Gauss-Seidel, controller first): the command computed from x(t_k) acts
  over [t_k, t_k+1) - no sample of delay;
* ``jacobi=True``: both FMUs get their inputs from the values at t_k, so the actuator holds
  over [t_k, t_k+1) the command computed from x(t_k-1) - one sample of delay.

``Loop`` runs the loop in stretches and saves and restores both FMU states between them;
``run_loop`` is one whole run with the controller's log, its fmi2DoStep statuses and its
final funnelResets. Written against the raw functions so that a 45 s run at h = 1e-3 takes
about a second.
"""
from __future__ import annotations

import ctypes

import numpy as np
from host import Host, fmi2Warning

CTRL, ACT = "AspiController", "AspiActuator"
CTRL_OUTPUTS = ["v", "ud", "e", "rho", "funnelLow", "funnelUp", "z1", "zetaHat", "aHat", "DHat",
                "inverseResidual", "chatter", "dvRms", "xHat"]
CTRL_FLAGS = ["inFunnel", "saturated"]
V_LIMIT = 6.0  # A, the controller's default vMax = -vMin


def sine(amplitude, omega):
    """xd = amplitude sin(omega t) and its derivative, as vectorised callables of t."""
    return (lambda t: amplitude * np.sin(omega * t)), (lambda t: amplitude * omega * np.cos(omega * t))


def _port(inst, names, ctype=ctypes.c_double):
    """Value references and a value buffer for raw fmi2Get*/fmi2Set* calls."""
    vr = (ctypes.c_uint * len(names))(*[inst.vr(n) for n in names])
    return vr, (ctype * len(names))()


class Loop:
    """Controller -> actuator loop with a fixed step h; the reference is xd(t), dxd(t)
    (vectorised callables); ctrl, act: start values of the two FMUs."""

    def __init__(self, fmus, h, xd, dxd, ctrl=None, act=None, jacobi=False):
        self.h, self.xd, self.dxd, self.jacobi = h, xd, dxd, jacobi
        self.ctrl = Host(fmus[CTRL], name=CTRL)
        self.act = Host(fmus[ACT], name=ACT)
        self.act.init(**(act or {}))
        self.x = self.act.get("x")  # the measurement the controller sees next
        self.ctrl.init(**dict(ctrl or {}, x=self.x, xd=float(xd(0.0)), dxd=float(dxd(0.0))))
        self.v_prev = self.ctrl.get("v")  # the command the actuator holds under jacobi
        self.k = 0  # steps done
        self.statuses = []  # (t, status) of every controller fmi2DoStep not returning fmi2OK

    def run(self, n):
        """n steps; returns a dict of arrays: t, x (measured, at t), xd, u (actuator, over
        [t, t + h)), inverseEvaluations and the controller's outputs and flags at t."""
        h = self.h
        t = (self.k + np.arange(n)) * h
        xd = np.broadcast_to(self.xd(t), (n,)).astype(float).tolist()
        dxd = np.broadcast_to(self.dxd(t), (n,)).astype(float).tolist()
        fc, fa = self.ctrl.instance.fns, self.act.instance.fns
        c, a = self.ctrl.c, self.act.c
        set_c, step_c, get_c = fc["fmi2SetReal"], fc["fmi2DoStep"], fc["fmi2GetReal"]
        getb_c, geti_c = fc["fmi2GetBoolean"], fc["fmi2GetInteger"]
        set_a, step_a, get_a = fa["fmi2SetReal"], fa["fmi2DoStep"], fa["fmi2GetReal"]
        cin_vr, cin = _port(self.ctrl, ["x", "xd", "dxd"])
        cout_vr, cout = _port(self.ctrl, CTRL_OUTPUTS)
        cb_vr, cb = _port(self.ctrl, CTRL_FLAGS, ctypes.c_int)
        ev_vr, ev = _port(self.ctrl, ["inverseEvaluations"], ctypes.c_int)
        ain_vr, ain = _port(self.act, ["v"])
        aout_vr, aout = _port(self.act, ["x", "u"])
        nr, nb = len(CTRL_OUTPUTS), len(CTRL_FLAGS)
        rec = np.empty((n, nr))
        recb = np.empty((n, nb), dtype=bool)
        rec_x, rec_u = np.empty(n), np.empty(n)
        rec_ev = np.empty(n, dtype=int)
        x, v_prev = self.x, self.v_prev
        for i in range(n):
            tk = (self.k + i) * h
            rec_x[i] = x
            cin[0], cin[1], cin[2] = x, xd[i], dxd[i]
            if self.jacobi:
                ain[0] = v_prev
                set_a(a, ain_vr, 1, ain)
            if set_c(c, cin_vr, 3, cin):
                raise RuntimeError(f"controller fmi2SetReal at t = {tk}: {self.ctrl.messages[-3:]}")
            status = step_c(c, tk, h, 1)
            if status:
                self.statuses.append((tk, status))
                if status > fmi2Warning:
                    raise RuntimeError(f"controller fmi2DoStep at t = {tk}: {self.ctrl.messages[-3:]}")
            get_c(c, cout_vr, nr, cout)
            getb_c(c, cb_vr, nb, cb)
            geti_c(c, ev_vr, 1, ev)
            if not self.jacobi:
                ain[0] = cout[0]
                set_a(a, ain_vr, 1, ain)
            if step_a(a, tk, h, 1):
                raise RuntimeError(f"actuator fmi2DoStep at t = {tk}: {self.act.messages[-3:]}")
            get_a(a, aout_vr, 2, aout)
            x = aout[0]
            v_prev = cout[0]
            rec_u[i] = aout[1]
            rec_ev[i] = ev[0]
            rec[i] = cout
            recb[i] = cb
        self.x, self.v_prev = x, v_prev
        self.k += n
        out = {"t": t, "x": rec_x, "xd": np.asarray(xd), "u": rec_u, "inverseEvaluations": rec_ev}
        out.update({name: rec[:, j] for j, name in enumerate(CTRL_OUTPUTS)})
        out.update({name: recb[:, j] for j, name in enumerate(CTRL_FLAGS)})
        return out

    def save(self):
        """Both FMU states (fmi2GetFMUstate) and the loop's own position."""
        return {"k": self.k, "v_prev": self.v_prev,
                "ctrl": self.ctrl.fmu.getFMUstate(), "act": self.act.fmu.getFMUstate()}

    def serialize(self, saved):
        """A saved position with both FMU states serialized (for fresh instances)."""
        return dict(saved, ctrl=self.ctrl.fmu.serializeFMUstate(saved["ctrl"]),
                    act=self.act.fmu.serializeFMUstate(saved["act"]))

    def restore(self, saved):
        """Back to a saved position, from its FMU states or their serialized bytes."""
        for host, state in ((self.ctrl, saved["ctrl"]), (self.act, saved["act"])):
            if isinstance(state, (bytes, bytearray)):
                state = host.fmu.deSerializeFMUstate(state)
            host.fmu.setFMUstate(state)
        self.k, self.v_prev = saved["k"], saved["v_prev"]
        self.x = self.act.get("x")

    def free(self):
        self.ctrl.free()
        self.act.free()


def run_loop(fmus, h, T, xd, dxd, ctrl=None, act=None, jacobi=False, save_at=None, resume=None):
    """One run over [0, T) (per-sample arrays as ``Loop.run``) plus the controller's log
    ("messages", "warnings", "warning_categories"), its fmi2DoStep "statuses" and its final
    "funnelResets". save_at: step index at which both FMU states are serialized
    (out["saved"]); resume: such a saved dict, loaded into the fresh instances, which then
    continue from its step (the arrays then begin at that step)."""
    loop = Loop(fmus, h, xd, dxd, ctrl=ctrl, act=act, jacobi=jacobi)
    try:
        n = int(round(T / h))
        saved = None
        if resume is not None:
            loop.restore(resume)
        if save_at is not None:
            first = loop.run(save_at)
            saved = loop.serialize(loop.save())
            rest = loop.run(n - save_at)
            out = {name: np.concatenate([first[name], rest[name]]) for name in first}
        else:
            out = loop.run(n - loop.k)
        messages = loop.ctrl.messages
        out["funnelResets"] = loop.ctrl.get("funnelResets")
        out["saved"] = saved
        out["statuses"] = loop.statuses
        out["messages"] = messages
        out["warnings"] = [m for s, _cat, m in messages if s == fmi2Warning]
        out["warning_categories"] = {cat for s, cat, _m in messages if s == fmi2Warning}
        return out
    finally:
        loop.free()


def sign_change_fraction(v, t, after=1.0):
    """Fraction of the samples after `after` at which the command's increment changes sign."""
    dv = np.diff(v)[t[1:] >= after]
    return float(np.mean(np.sign(dv[1:]) != np.sign(dv[:-1])))
