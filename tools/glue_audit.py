"""The glue audit's strict mode (issue 20): for every FMU of fmu_src,

1. **bad parameters** -- every parameter and Real input start value set alone to each of a list
   of extreme values (NaN, infinities, 1e308 to 5e-324, 0, -1, capacity + 1, ...), plus the
   issue's pairs and random pairs: each case is refused at the set or at
   fmi2ExitInitializationMode with a message that names one of the variables it set, or
   accepted -- and then steps with moving inputs all succeed (no *deferred refusal*) and the
   FMU's own serialized state is accepted by fmi2DeSerializeFMUstate;
2. **crafted blobs** -- states of the FMU edited so that an output is not one the state can
   have (each resealed with a correct checksum): every one is refused;
3. **random calls** -- tools/fuzz_fmi2.c in its strict mode (``--strict``): besides the
   promises of tools/sanitizer_fuzz.py, every fmi2ExitInitializationMode refusal names a
   parameter or input, no fmi2DoStep fails for a reason other than its arguments or an input,
   and every blob the FMU serializes is accepted again.

    python tools/glue_audit.py                      # the full audit, 350,000 calls per FMU
    python tools/glue_audit.py --calls 30000 --pairs 50

Prints one line per part and FMU and a summary; exit 1 on any violation.
tests/fmu/test_glue_audit.py runs a shorter version.
"""
from __future__ import annotations

import argparse
import ctypes
import math
import random
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests" / "fmu"))  # the FMU test host and the blob layouts

import layout  # noqa: E402
from chost import build_fmu_binary, build_host  # noqa: E402
from host import Host, fmi2Error, fmi2OK, reseal  # noqa: E402

__all__ = ["parameter_cases", "audit_parameters", "audit_blobs", "audit_calls", "main"]

REALS = [math.nan, math.inf, -math.inf, 1e308, -1e308, 1e300, -1e300, 1e200, 1e13, 1e12, -1e12, 1e6, 2.0,
         1.0, 0.5, 1e-12, 1e-300, -1e-300, 5e-324, -5e-324, 0.0, -1.0]
INTEGERS = [0, -1, 1, 2, 3, 8, 9, 16, 17, 1000, 2 ** 31 - 1, -2 ** 31]
# the pairs issue 20 found (a single value of each is valid)
PAIRS = {"AspiReference": [{"amplitude": 1e308, "offset": 1e308}, {"amplitude": 1e200, "omega": 1e200},
                           {"amplitude": 1e308, "omega": 2.0}, {"kind": 2, "nSteps": 8, "stepLevel[8]": 1e308}],
         "AspiController": [{"tauModel": 1e-300, "GammaA": 0.0}, {"Mlow": -1e-300, "Mup": 1e-300},
                            {"satWidth": 1e-300, "DMax": 1e12}, {"nPlay": 12, "p[16]": math.nan}],
         "AspiActuator": [{"nPlay": 12, "p[16]": math.nan}, {"p0": 1e12, "tau": 1e-300}]}


def parameter_cases(md, model_id, pairs=0, seed=1):
    """[{name: value}] for every parameter and Real input of the model description: each alone at
    every extreme value, the known pairs, and ``pairs`` random pairs."""
    names = [v for v in md.modelVariables if v.causality == "parameter" or
             (v.causality == "input" and v.type == "Real")]
    single = [{v.name: x} for v in names for x in (REALS if v.type == "Real" else INTEGERS)]
    rng = random.Random(seed)
    extra = []
    for _ in range(pairs):
        a, b = rng.sample(single, 2)
        if set(a) != set(b):
            extra.append({**a, **b})
    return single + PAIRS.get(model_id, []) + extra


def _names(text, names):
    """Whether the message names one of the variables as a word (p[3], not p[31])."""
    return any(re.search(r"(?<![\w\[])" + re.escape(n) + r"(?![\w\[])", text) for n in names)


def _drive(h, n, dt=1e-3):
    """n steps with the Real inputs moving around 0; the first refused step's message or None."""
    inputs = [v.valueReference for v in h.md.modelVariables if v.causality == "input" and v.type == "Real"]
    t = 0.0
    for k in range(n):
        if inputs:
            h.fmu.setReal(inputs, [2.0 * math.sin((j + 1) * 3.0 * t) for j in range(len(inputs))])
        if h.status("fmi2DoStep", t, dt, 1) == fmi2Error:
            return f"step {k}: {h.last_error()}"
        t += dt
    return None


def audit_parameters(fmu, pairs=0, steps=200, seed=1):
    """Part 1 for one FMU (path): the counts and the first problems of each kind."""
    h = Host(fmu)
    model_id = h.model.identifier
    out = {"cases": 0, "refused_at_set": 0, "refused_at_init": 0, "accepted": 0, "deferred": [], "unnamed": [],
           "own_blob_refused": []}
    for case in parameter_cases(h.md, model_id, pairs, seed):
        out["cases"] += 1
        h.fmu.reset()
        names = list(case)
        refused = None
        for name, value in case.items():
            v = h.vars[name]
            vr = [v.valueReference]
            fn = {"Real": "fmi2SetReal", "Integer": "fmi2SetInteger"}[v.type]
            arr = (ctypes.c_double if v.type == "Real" else ctypes.c_int)(value)
            if h.status(fn, (ctypes.c_uint * 1)(*vr), 1, ctypes.byref(arr)) == fmi2Error:
                refused = "refused_at_set"
                break
        if refused is None:
            h.fmu.setupExperiment(startTime=0.0)
            h.fmu.enterInitializationMode()
            if h.status("fmi2ExitInitializationMode") == fmi2Error:
                refused = "refused_at_init"
        if refused:
            out[refused] += 1
            text = h.last_error().split(": ", 1)[-1]
            if not _names(text, names):
                out["unnamed"].append(f"{case}: {text}")
            continue
        out["accepted"] += 1
        problem = _drive(h, steps)
        if problem:
            out["deferred"].append(f"{case}: {problem}")
            continue
        if h.load(h.blob()) != fmi2OK:
            out["own_blob_refused"].append(f"{case}: {h.last_error()}")
    h.free()
    return out


# ------------------------------------------------------------------ crafted blobs ---

def _reference_edits(md):
    """Edits of an AspiReference blob after steps of a sine: outputs that are not the signal."""
    return {"xd + 1e-9": lambda d: setattr(d, "xd", d.xd + 1e-9), "dxd * 2": lambda d: setattr(d, "dxd", d.dxd * 2),
            "kind 1 -> 0": lambda d: setattr(d, "kind", 0),
            "kind 1 -> 2 with steps": lambda d: (setattr(d, "kind", 2), setattr(d, "nSteps", 1)),
            "amplitude moved": lambda d: setattr(d, "amplitude", d.amplitude + 1.0),
            "phase moved": lambda d: setattr(d, "phase", d.phase + 0.1)}


def _controller_edits(md):
    return {"zetaCap above zetaMaxEff": lambda d: setattr(d, "zetaCap", d.eff.zetaMax * 2),
            "zetaCap below zetaMinEff": lambda d: setattr(d, "zetaCap", d.eff.zetaMin / 2),
            "zetaCap below zetaHat": lambda d: setattr(d, "zetaCap", d.zetaHat * (1 - 1e-9)),
            "rho0 moved, no reset": lambda d: setattr(d.st, "rho0", d.st.rho0 * 1.5),
            "tReset moved, no reset": lambda d: setattr(d.st, "tReset", 0.05),
            "inFunnel 0 without a reset": lambda d: setattr(d, "inFunnel", 0),
            "v not the committed command": lambda d: setattr(d, "v", d.v + 1e-9 if d.v < 5 else d.v - 1e-9)}


def _actuator_edits(md):
    return {"u not Pi[v]": lambda d: setattr(d, "u", d.u + 1e-9),
            "x far from the true displacement": lambda d: setattr(d, "x", d.x + 1.0)}


EDITS = {"AspiReference": (_reference_edits, {}), "AspiController": (_controller_edits, {"x": 1.8}),
         "AspiActuator": (_actuator_edits, {})}


def audit_blobs(fmu):
    """Part 2 for one FMU: {"crafted": n, "accepted": [names of accepted crafted blobs]}."""
    h = Host(fmu)
    model_id = h.model.identifier
    make, start = EDITS[model_id]
    h.init(**start)
    _drive(h, 150)
    blob = h.blob()
    assert h.load(reseal(blob)) == fmi2OK, h.last_error()
    out = {"crafted": 0, "accepted": []}
    for name, change in make(h.md).items():
        data = layout.data_of(model_id, blob)
        change(data)
        out["crafted"] += 1
        if h.load(reseal(layout.with_data(blob, data))) == fmi2OK:
            out["accepted"].append(name)
        h.load(blob)
    h.free()
    return out


# ------------------------------------------------------------------ random calls ---

def audit_calls(model_ids, calls, seed=7, extra=("-O1",), workdir=None):
    """Part 3: the strict fuzzer per FMU; {model_id: counts} (counts of its summary line)."""
    with tempfile.TemporaryDirectory(prefix="aspifmu-audit-", dir=workdir) as tmp:
        tmp = Path(tmp)
        host = build_host("fuzz_fmi2.c", tmp / "fuzz_fmi2", list(extra))
        result = {}
        for model_id in model_ids:
            lib = build_fmu_binary(model_id, tmp / f"{model_id}.so", list(extra))
            proc = subprocess.run([str(host), str(lib), str(calls), str(seed), "--strict"], capture_output=True,
                                  text=True)
            words = proc.stdout.split()
            counts = {}
            if proc.returncode in (0, 1) and len(words) % 2 == 0:
                counts = dict(zip(words[::2], map(int, words[1::2]), strict=True))
            counts["exit"] = proc.returncode
            counts["stderr"] = proc.stderr[-2000:]
            result[model_id] = counts
    return result


def main(argv=None) -> int:
    from aspifmu.fmubuild import build_fmus, model_ids
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=350_000, help="random calls per FMU (0: skip part 3)")
    ap.add_argument("--pairs", type=int, default=300, help="random pairs of bad values per FMU")
    ap.add_argument("--steps", type=int, default=200, help="steps after an accepted initialisation")
    ap.add_argument("--sanitize", action="store_true", help="part 3 under ASan + UBSan")
    args = ap.parse_args(argv)
    start, bad = time.perf_counter(), 0
    with tempfile.TemporaryDirectory(prefix="aspifmu-audit-fmus-") as tmp:
        fmus = build_fmus(Path(tmp), force=True, update_sources=False)
        for model_id, fmu in fmus.items():
            p = audit_parameters(fmu, args.pairs, args.steps)
            n = len(p["deferred"]) + len(p["unnamed"]) + len(p["own_blob_refused"])
            bad += n
            print(f"{model_id} parameters: {p['cases']} cases, {p['refused_at_set']} refused at the set, "
                  f"{p['refused_at_init']} at initialisation, {p['accepted']} accepted; "
                  f"{len(p['deferred'])} deferred refusals, {len(p['unnamed'])} refusals not naming their "
                  f"parameter, {len(p['own_blob_refused'])} own blobs refused")
            for line in (p["deferred"] + p["unnamed"] + p["own_blob_refused"])[:10]:
                print("   ", line)
            b = audit_blobs(fmu)
            bad += len(b["accepted"])
            print(f"{model_id} crafted blobs: {b['crafted']} with an unreachable output, "
                  f"{len(b['accepted'])} accepted {b['accepted'] or ''}")
    if args.calls:
        from chost import SANITIZE
        calls = audit_calls(model_ids(), args.calls, extra=SANITIZE if args.sanitize else ("-O1",))
        total = 0
        for model_id, c in calls.items():
            total += c.get("calls", 0)
            if c["exit"] != 0 or c.get("violations", 1):
                bad += 1
                print(c["stderr"], file=sys.stderr)
            print(f"{model_id} random calls: " + " ".join(f"{k} {v}" for k, v in c.items() if k != "stderr"))
        print(f"{total} random calls in strict mode{' under ASan + UBSan' if args.sanitize else ''}")
    print(f"glue audit (strict) in {time.perf_counter() - start:.0f} s: "
          f"{'FAILED, ' + str(bad) + ' violations' if bad else '0 violations'}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
