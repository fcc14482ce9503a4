"""Co-simulation masters on the README's 45 s closed loop (AspiController, then
AspiActuator, Gauss-Seidel): the C loop, ``aspifmu.cosim.simulate`` with its compiled
and its Python loop, and a plain fmpy ``FMU2Slave`` loop; and a paced real-time run."""
from __future__ import annotations

import tempfile
from typing import Dict

import numpy as np

from ..cosim import System
from ..cosim.fmu import ExtractedFMU
from ..cosim.inputs import input_values
from ..run import PAPER
from .cloop import LoopSide, compile_cloop, run_cloop
from .timing import min_reported, min_time

__all__ = ["readme_system", "fmpy_loop", "bench_closed_loop", "bench_realtime"]

CONTROLLER = {"mode": 1, "x": PAPER.x0}
PLANT = {"x0": PAPER.x0}


def xd(t):
    """The README's reference 5 sin t (also for an array of times)."""
    return PAPER.amplitude * np.sin(PAPER.omega * t)


def dxd(t):
    return PAPER.amplitude * PAPER.omega * np.cos(PAPER.omega * t)


def readme_system(fmus) -> System:
    """The README's closed loop."""
    s = System()
    s.add("controller", fmus["AspiController"], start_values=CONTROLLER)
    s.add("plant", fmus["AspiActuator"], start_values=PLANT)
    s.connect("plant.x", "controller.x")
    s.connect("controller.v", "plant.v")
    s.set_input("controller.xd", xd)
    s.set_input("controller.dxd", dxd)
    return s


def fmpy_loop(fmus, unzip_root, n: int, h: float):
    """The same loop with fmpy's FMU2Slave API (setReal/doStep/getReal... by value
    reference lists), reading every output into a row per step; returns (loop time in s,
    record {column: values})."""
    import time

    from fmpy.fmi2 import FMU2Slave
    sides = []
    for name, key, start, inputs in (("controller", "AspiController", CONTROLLER,
                                      ["x", "xd", "dxd"]),
                                     ("plant", "AspiActuator", PLANT, ["v"])):
        model = ExtractedFMU(fmus[key], unzip_root)
        side = LoopSide(name, model, start, inputs)
        fmu = FMU2Slave(guid=model.md.guid, unzipDirectory=model.unzip_dir,
                        modelIdentifier=model.identifier, instanceName=name)
        vr = {nm: v.valueReference for nm, v in model.variables.items()}
        sides.append((side, fmu, vr, start, [vr[k] for k in inputs]))
    times = h * np.arange(n + 1)
    ref, dref = input_values("xd", xd, times).tolist(), input_values("dxd", dxd, times).tolist()
    (cs, cf, cvr, cstart, cin), (ps, pf, pvr, pstart, pin) = sides
    creal = [cvr[k] for k in cs.outputs["Real"]]
    cint = [cvr[k] for k in cs.outputs["Integer"]]
    cbool = [cvr[k] for k in cs.outputs["Boolean"]]
    preal = [pvr[k] for k in ps.outputs["Real"]]
    iv, ix = cs.outputs["Real"].index("v"), ps.outputs["Real"].index("x")
    cols = cs.columns() + ps.columns()
    rec = np.empty((n + 1, len(cols)))
    try:
        for _side, fmu, vr, start, _ in sides:
            fmu.instantiate()
            for k, value in start.items():
                (fmu.setInteger if isinstance(value, int) else fmu.setReal)([vr[k]], [value])
            fmu.setupExperiment(startTime=0.0, stopTime=n * h)
            fmu.enterInitializationMode()
        x = CONTROLLER["x"]
        cf.setReal(cin, [x, ref[0], dref[0]])
        cf.exitInitializationMode()
        row = cf.getReal(creal) + cf.getInteger(cint) + cf.getBoolean(cbool)
        pf.setReal(pin, [row[iv]])
        pf.exitInitializationMode()
        prow = pf.getReal(preal)
        rec[0] = row + prow
        x = prow[ix]
        t0 = time.perf_counter()
        for k in range(n):
            t = k * h
            cf.setReal(cin, [x, ref[k], dref[k]])
            cf.doStep(t, h)
            row = cf.getReal(creal) + cf.getInteger(cint) + cf.getBoolean(cbool)
            pf.setReal(pin, [row[iv]])
            pf.doStep(t, h)
            prow = pf.getReal(preal)
            rec[k + 1] = row + prow
            x = prow[ix]
        seconds = time.perf_counter() - t0
    finally:
        for _, fmu, _, _, _ in sides:
            if fmu.component is not None:
                fmu.freeInstance()
    return seconds, {c: rec[:, j] for j, c in enumerate(cols)}


def _max_difference(record, result) -> float:
    return max(float(np.max(np.abs(values - result[c].astype(float))))
               for c, values in record.items())


def bench_closed_loop(fmus, stop_time: float, steps, slow_steps: int, repeat: int,
                      p) -> Dict[str, float]:
    """Every master at each step size of ``steps``; the Python loop and the fmpy loop
    (slow) run for the first slow_steps steps only. Prints the table with p, returns the
    figures."""
    f: Dict[str, float] = {}
    unzip_root = tempfile.mkdtemp(prefix="aspifmu-bench-")
    dll, why = compile_cloop(unzip_root)
    ctrl = plant = None
    if dll is not None:
        ctrl = LoopSide("controller", ExtractedFMU(fmus["AspiController"], unzip_root),
                        CONTROLLER, ["x", "xd", "dxd"])
        plant = LoopSide("plant", ExtractedFMU(fmus["AspiActuator"], unzip_root), PLANT, ["v"])
    for h in steps:
        tag = f"{h:g}"
        n = int(round(stop_time / h))
        n_slow = min(n, slow_steps)
        times = h * np.arange(n + 1)
        with readme_system(fmus) as system:
            stats: Dict = {}

            def compiled():
                st = {}
                system.simulate(stop_time, h, stats=st, progress=False)
                stats.setdefault("loop", []).append(st["loop_time"])
            f[f"cosim_whole_{tag}"] = min_time(compiled, repeat) / n
            f[f"cosim_loop_{tag}"] = min(stats["loop"]) / n
            result = system.simulate(stop_time, h, progress=False)

            def python_loop():
                st = {}
                system.simulate(n_slow * h, h, stats=st, engine="python", progress=False)
                return st["loop_time"]
            f[f"python_loop_{tag}"] = min_reported(python_loop, repeat) / n_slow
        if dll is not None:
            rec = {}

            def c_loop():
                seconds, rec["r"] = run_cloop(dll, ctrl, plant, CONTROLLER["x"], h,
                                              input_values("xd", xd, times),
                                              input_values("dxd", dxd, times))
                return seconds
            f[f"c_loop_{tag}"] = min_reported(c_loop, repeat) / n
            f[f"c_agreement_{tag}"] = _max_difference(rec["r"], result)
        rec = {}

        def plain_fmpy():
            seconds, rec["r"] = fmpy_loop(fmus, unzip_root, n_slow, h)
            return seconds
        f[f"fmpy_loop_{tag}"] = min_reported(plain_fmpy, repeat) / n_slow
        f[f"fmpy_agreement_{tag}"] = _max_difference(rec["r"], result[:n_slow + 1])
        f[f"realtime_factor_{tag}"] = stop_time / (f[f"cosim_whole_{tag}"] * n)
    _print_table(f, steps, stop_time, slow_steps, repeat, why, p)
    return f


def _print_table(f, steps, stop_time, slow_steps, repeat, why, p):
    tags = [f"{h:g}" for h in steps]
    have_c = f"c_loop_{tags[0]}" in f
    p(f"Co-simulation: the README's closed loop (AspiController then AspiActuator, "
      f"Gauss-Seidel, every output recorded), {stop_time:g} s; minimum of {repeat} runs each; "
      f"us per macro step (x: ratio to the C loop)")
    p("  " + f"{'':40s}" + "".join(f"{'h = ' + t + ' s':>22s}" for t in tags))
    rows = [("c_loop", "C loop (cloop.c; its loop)"),
            ("cosim_loop", "aspifmu.cosim, compiled: loop_time"),
            ("cosim_whole", "aspifmu.cosim, compiled: whole call"),
            ("python_loop", "aspifmu.cosim, engine='python': loop"),
            ("fmpy_loop", "plain fmpy FMU2Slave loop")]
    for key, label in rows:
        if f"{key}_{tags[0]}" not in f:
            continue
        cells = []
        for t in tags:
            us = f[f"{key}_{t}"] * 1e6
            ratio = f"{f[f'{key}_{t}'] / f[f'c_loop_{t}']:6.1f}x" if have_c else ""
            cells.append(f"{us:12.3f} us {ratio:>7s}")
        p(f"  {label:40s}" + "".join(f"{c:>22s}" for c in cells))
    if not have_c:
        p(f"  C loop: not run ({why})")
    p(f"  the Python loop and the fmpy loop ran for the first {slow_steps} steps at most "
      "(per-step cost; the other rows for the whole run)")
    for t in tags:
        if have_c:
            whole_target = {"0.001": 5, "0.0001": 3}.get(t)
            p(f"  h = {t}: compiled loop / C loop {f[f'cosim_loop_{t}'] / f[f'c_loop_{t}']:.2f}x "
              f"(target <= 3x), whole call / C loop "
              f"{f[f'cosim_whole_{t}'] / f[f'c_loop_{t}']:.2f}x"
              + (f" (target <= {whole_target}x)" if whole_target else "")
              + " (the whole call adds instantiation, initialisation, inputs and the result)")
        p(f"  h = {t}: plain fmpy loop / compiled loop "
          f"{f[f'fmpy_loop_{t}'] / f[f'cosim_loop_{t}']:.1f}x (target >= 15x); {stop_time:g} s "
          f"simulated in {f[f'cosim_whole_{t}'] * stop_time / float(t):.3g} s, "
          f"{f[f'realtime_factor_{t}']:.0f}x faster than real time (whole call"
          + ("; target >= 100x at 10 kHz)" if t == "0.0001" else ")"))
        agree = [f"fmpy loop {f[f'fmpy_agreement_{t}']:.1e}"]
        if have_c:
            agree.insert(0, f"C loop {f[f'c_agreement_{t}']:.1e}")
        p(f"  h = {t}: largest difference of any output from aspifmu.cosim: " + ", ".join(agree))


def bench_realtime(fmus, seconds: float, h: float, p) -> Dict[str, float]:
    """Paced runs (simulate(..., realtime=True)) with the default spin and with spin=0
    (every wait slept through); prints and returns their statistics (the default's keys
    realtime_*, the other's realtime_sleep_*)."""
    from ..cosim.master import DEFAULT_SPIN
    f: Dict[str, float] = {}
    p(f"Real time: simulate(..., realtime=True), {seconds:g} s at h = {h:g} s "
      f"({int(round(seconds / h))} steps); targets: within 1 %, <= 0.1 % misses, on an "
      "otherwise idle machine")
    for key, spin in (("realtime", DEFAULT_SPIN), ("realtime_sleep", 0.0)):
        st: Dict = {}
        with readme_system(fmus) as system:
            system.simulate(seconds, h, realtime=True, spin=spin, stats=st, progress=False)
        n = st["steps"]
        f.update({f"{key}_loop_time": st["loop_time"], f"{key}_steps": n,
                  f"{key}_misses": st["deadline_misses"],
                  f"{key}_lateness_max": st["lateness_max"],
                  f"{key}_lateness_p99": st["lateness_p99"]})
        p(f"  spin = {spin:g} s{' (default)' if spin == DEFAULT_SPIN else ' (sleep only)'}: "
          f"paced loop lasted {st['loop_time']:.4f} s "
          f"({100 * (st['loop_time'] / seconds - 1):+.3f} % of {seconds:g} s); deadline misses "
          f"(> h/2 late) {st['deadline_misses']} = {100 * st['deadline_misses'] / n:.3f} % of "
          f"steps; lateness max {st['lateness_max'] * 1e6:.0f} us, p99 "
          f"{st['lateness_p99'] * 1e6:.0f} us")
        for name in st["do_step_max"]:
            p(f"    {name} fmi2DoStep wall time: max {st['do_step_max'][name] * 1e6:.1f} us, "
              f"p99 {st['do_step_p99'][name] * 1e6:.1f} us")
    return f
