"""Instructions per fmi2DoStep of both FMUs in the README's closed loop (the paper's run,
aspifmu.run.PAPER: x(0) = 1.8 um, xd = 5 sin t, 45 s at h = 1e-3, Gauss-Seidel), counted by
callgrind.

    python tools/step_budget.py

Builds both FMU binaries with the FMU build's flags and tools/closed_loop.c, which calls
their fmi2 functions directly (over the loop every C host shares, fmi2_loop.c); callgrind
(valgrind --tool=callgrind) collects only inside the measured FMU's fmi2DoStep. Prints, with the
sensor off and on (aspifmu.run.SENSOR: sensorResolution 0.03553 um,
noiseStd 0.01 um): the mean over the 45,000 steps, and the worst step among the first 20
steps, the 40 steps with the most inverse evaluations and 20 random steps (callgrind cannot
dump every step; those are where the worst one is), against the budgets of issue 11.
Exit 1 when a mean is over its budget.
"""
from __future__ import annotations

import random
import re
import subprocess
import sys
import tempfile
from pathlib import Path

from aspifmu.run import PAPER, SENSOR
from chost import build_fmu_binary, build_host

# AspiController without the sensor: 2200 until issue 18; its measurement filter (the
# model's prediction and the correction, two exponentials per step) and the zetaHat loop's
# sample-rate bound measured 2165 -> 2425 instructions per step on average (with the chatter
# monitor in both).
BUDGETS = {("AspiActuator", False): 450, ("AspiController", False): 2600,
           ("AspiActuator", True): 700, ("AspiController", True): 2600}
STEPS = round(PAPER.stop_time / PAPER.step)


def run_settings(sensor: bool) -> str:
    """closed_loop.c's RUN argument: the paper's run, with the experiment's sensor or none."""
    s = SENSOR if sensor else PAPER.sensor
    return ",".join(repr(float(v)) for v in (PAPER.stop_time, PAPER.x0, PAPER.amplitude, PAPER.omega,
                                            s.resolution, s.noise_std))


def do_step_costs(folder: Path, stem: str) -> list[tuple[str, int]]:
    """(trigger, inclusive instructions of fmi2DoStep) of every callgrind dump of one run:
    the cost of the measured FMU's fmi2DoStep and everything it calls, not of the host."""
    out = []
    for f in folder.glob(f"{stem}*"):
        trigger = re.search(r"^desc: Trigger: (.*)$", f.read_text(), re.M)
        report = subprocess.run(["callgrind_annotate", "--inclusive=yes", str(f)], capture_output=True,
                                text=True, check=True).stdout
        cost = re.search(r"^\s*([\d,]+) .*\bfmi2DoStep \[", report, re.M)
        out.append((trigger.group(1) if trigger else "", int(cost.group(1).replace(",", "")) if cost else 0))
    return out


def measure() -> dict:
    """{(model id, sensor on): (mean, worst)} instructions of fmi2DoStep in the closed loop."""
    out = {}
    with tempfile.TemporaryDirectory(prefix="aspifmu-budget-") as tmp:
        tmp = Path(tmp)
        act = build_fmu_binary("AspiActuator", tmp / "AspiActuator.so")
        ctrl = build_fmu_binary("AspiController", tmp / "AspiController.so")
        loop = build_host("closed_loop.c", tmp / "closed_loop", ["-O2"], closed_loop=True)
        for sensor in (False, True):
            native = subprocess.run([str(loop), str(act), str(ctrl), run_settings(sensor), "none"], capture_output=True,
                                    text=True, check=True).stdout.split()
            evals = [int(e) for e in native[1::2]]
            ranked = sorted(range(STEPS), key=lambda k: -evals[k])
            candidates = sorted(set(range(20)) | set(ranked[:40]) | set(random.Random(1).sample(range(STEPS), 20)))
            (tmp / "candidates").write_text("\n".join(map(str, candidates)) + "\n")
            for model_id, which in (("AspiActuator", "actuator"), ("AspiController", "controller")):
                stem = f"cg.{which}.{int(sensor)}"
                subprocess.run(["valgrind", "--tool=callgrind", "--collect-atstart=no",
                                f"--callgrind-out-file={tmp / stem}.%p", str(loop), str(act), str(ctrl),
                                run_settings(sensor), which, str(tmp / "candidates")],
                               capture_output=True, text=True, check=True)
                dumps = do_step_costs(tmp, stem)
                per_step = [n for trigger, n in dumps if "candidate" in trigger]
                out[model_id, sensor] = (sum(n for _t, n in dumps) / STEPS, max(per_step))
    return out


def main() -> int:
    over = False
    print(f"{'FMU':15s} {'sensor':6s} {'mean':>7s} {'worst':>7s} {'budget':>7s}")
    for (model_id, sensor), (mean, worst) in sorted(measure().items(), key=lambda kv: (kv[0][1], kv[0][0])):
        budget = BUDGETS[model_id, sensor]
        over |= mean > budget
        print(f"{model_id:15s} {'on' if sensor else 'off':6s} {mean:7.0f} {worst:7d} {budget:7d}"
              f"{'  OVER' if mean > budget else ''}")
    print("mean: instructions of fmi2DoStep (inclusive) averaged over the 45 s run; worst: the largest "
          "single step among the candidates (first 20, 40 with the most inverse evaluations, 20 random)")
    return 1 if over else 0


if __name__ == "__main__":
    sys.exit(main())
