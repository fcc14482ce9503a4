"""AspiController -> AspiActuator closed loop for the controller's time-scale, recovery and
saturation tests: a fixed-step master on the raw FMI functions (fmu_harness.Slave), with
either timing a user meets:

* ``jacobi=False`` (Gauss-Seidel, controller first): the command computed from x(t_k) acts
  over [t_k, t_k+1) - no sample of delay;
* ``jacobi=True``: both FMUs get their inputs from the values at t_k, so the actuator holds
  over [t_k, t_k+1) the command computed from x(t_k-1) - one sample of delay.

``run_loop`` returns per-sample arrays (t, x, xd, and the controller's outputs at t) plus
the controller's log, its fmi2DoStep statuses and its final funnelResets."""
from __future__ import annotations

import ctypes

import numpy as np

from fmu_harness import Slave

CTRL, ACT = "AspiController", "AspiActuator"
REALS = ["v", "e", "funnelLow", "funnelUp", "ud", "zetaHat", "inverseResidual"]
BOOLS = ["inFunnel", "saturated"]


def _port(inst, names, ctype=ctypes.c_double):
    vr = (ctypes.c_uint * len(names))(*[inst.vr(n) for n in names])
    return vr, (ctype * len(names))()


def run_loop(unzipped, h, T, xd, dxd, ctrl=None, act=None, jacobi=False, save_at=None, resume=None):
    """unzipped: model id -> extracted folder. xd, dxd: vectorised callables of t.
    save_at: step index at which both FMU states are serialized (out["saved"]); resume: such
    a saved dict, loaded into the fresh instances, which then continue from its step."""
    c = Slave(unzipped[CTRL], name=CTRL, logging_on=True, unzipdir=unzipped[CTRL])
    a = Slave(unzipped[ACT], name=ACT, logging_on=True, unzipdir=unzipped[ACT])
    try:
        a.init(**(act or {}))
        x = a.get("x")
        n = int(round(T / h))
        t = np.arange(n) * h
        xd_k = np.broadcast_to(xd(t), (n,)).astype(float).tolist()
        dxd_k = np.broadcast_to(dxd(t), (n,)).astype(float).tolist()
        c.init(**dict(ctrl or {}, x=x, xd=xd_k[0], dxd=dxd_k[0]))
        v_prev = c.get("v")
        k0 = 0
        if resume is not None:
            c.fmu.setFMUstate(c.fmu.deSerializeFMUstate(resume["ctrl"]))
            a.fmu.setFMUstate(a.fmu.deSerializeFMUstate(resume["act"]))
            k0, x, v_prev = resume["k"], a.get("x"), resume["v_prev"]
        saved = None
        fc, fa = c.fmu._functions, a.fmu._functions
        cc, ac = c.c, a.c
        set_c, step_c, get_c, getb_c = fc["fmi2SetReal"], fc["fmi2DoStep"], fc["fmi2GetReal"], fc["fmi2GetBoolean"]
        set_a, step_a, get_a = fa["fmi2SetReal"], fa["fmi2DoStep"], fa["fmi2GetReal"]
        cin_vr, cin = _port(c, ["x", "xd", "dxd"])
        cout_vr, cout = _port(c, REALS)
        cb_vr, cb = _port(c, BOOLS, ctypes.c_int)
        ain_vr, ain = _port(a, ["v"])
        aout_vr, aout = _port(a, ["x"])
        nr, nb = len(REALS), len(BOOLS)
        rec = np.empty((n, nr))
        recb = np.empty((n, nb), dtype=bool)
        rec_x = np.empty(n)
        statuses = []
        for k in range(k0, n):
            if k == save_at:
                saved = {"k": k, "v_prev": v_prev,
                         "ctrl": c.fmu.serializeFMUstate(c.fmu.getFMUstate()),
                         "act": a.fmu.serializeFMUstate(a.fmu.getFMUstate())}
            tk = k * h
            rec_x[k] = x
            cin[0], cin[1], cin[2] = x, xd_k[k], dxd_k[k]
            if jacobi:
                ain[0] = v_prev
                set_a(ac, ain_vr, 1, ain)
            set_c(cc, cin_vr, 3, cin)
            st = step_c(cc, tk, h, 1)
            if st:
                statuses.append((tk, st))
                if st > 1:
                    raise RuntimeError(f"controller fmi2DoStep at t = {tk}: {c.messages[-3:]}")
            get_c(cc, cout_vr, nr, cout)
            getb_c(cc, cb_vr, nb, cb)
            if not jacobi:
                ain[0] = cout[0]
                set_a(ac, ain_vr, 1, ain)
            if step_a(ac, tk, h, 1):
                raise RuntimeError(f"actuator fmi2DoStep at t = {tk}: {a.messages[-3:]}")
            get_a(ac, aout_vr, 1, aout)
            x = aout[0]
            v_prev = cout[0]
            rec[k] = cout
            recb[k] = cb
        out = {"t": t, "x": rec_x, "xd": np.asarray(xd_k)}
        out.update({name: rec[:, j] for j, name in enumerate(REALS)})
        out.update({name: recb[:, j] for j, name in enumerate(BOOLS)})
        out["funnelResets"] = c.get("funnelResets")
        out["saved"] = saved
        out["statuses"] = statuses
        out["messages"] = list(c.messages)
        out["warnings"] = [m for s, _cat, m in c.messages if s == 1]
        out["warning_categories"] = {cat for s, cat, _m in c.messages if s == 1}
        return out
    finally:
        c.free()
        a.free()


def sign_change_fraction(v, t, after=1.0):
    """Fraction of the samples after `after` at which the command's increment changes sign."""
    dv = np.diff(v)[t[1:] >= after]
    return float(np.mean(np.sign(dv[1:]) != np.sign(dv[:-1])))
