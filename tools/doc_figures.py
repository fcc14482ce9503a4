"""The numbers the docs quote, computed: every block between ``<!-- doc_figures:NAME -->`` and
``<!-- /doc_figures -->`` in README.md and docs/ is the output of the function NAME below.

    python tools/doc_figures.py            # rewrite every block (after a change of the numbers)
    python tools/doc_figures.py --check    # exit 1 when a block differs from a fresh run
    python tools/doc_figures.py --only simulink_table

Deterministic blocks (co-simulation results) must match a fresh run exactly;
tests/test_doc_figures.py checks them. Measured blocks (``TIMINGS``: timings, which depend on
the machine and its load, and callgrind's instruction counts, which depend on the compiler):
``--check`` re-measures them and accepts a figure within a factor of ``TIMING_TOLERANCE`` of
the quoted one; the test only checks that such a block is the script's rendering of its own
figures (no timing is asserted by the tests).
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

__all__ = ["BLOCKS", "TIMINGS", "TIMING_TOLERANCE", "blocks_in", "readme_timing_text", "render", "rewrite",
           "main"]

ROOT = Path(__file__).resolve().parent.parent
BLOCK = re.compile(r"(<!-- doc_figures:(\w+) -->\n)(.*?)(<!-- /doc_figures -->)", re.S)
TIMING_TOLERANCE = 3.0
STEADY_FROM = 40.0


def _loop_figures(res, track):
    """Late max |e|, max |v|, the first funnel exit (None) and the resets of one closed loop."""
    late = track["time"] >= STEADY_FROM
    out_of_funnel = ~track["inFunnel"]
    first = float(track["time"][np.argmax(out_of_funnel)]) if out_of_funnel.any() else None
    return {"e_late": float(np.max(np.abs(track["e"][late]))), "v_max": float(np.max(np.abs(track["v"]))),
            "first_exit": first, "resets": int(res["controller.funnelResets"][-1])}


def _describe(f, long=True):
    if f["first_exit"] is None:
        return (f"max \\|e\\| over 40–45 s = {f['e_late']:.2g} µm, \\|v\\| ≤ {f['v_max']:.3g} A, inside the funnel"
                if long else f"{f['e_late']:.2g} µm, \\|v\\| ≤ {f['v_max']:.3g} A, inside")
    return (f"**leaves the funnel** first at t = {f['first_exit']:.3g} s ({f['resets']} re-initialisations), "
            f"max \\|e\\| over 40–45 s = {f['e_late']:.2g} µm")


def simulink_table(fmus):
    """docs/guides/simulink.md: one sample of delay (Jacobi) against none (Gauss-Seidel)."""
    from aspifmu.experiments.closed_loop import closed_loop
    from aspifmu.run import PAPER
    warnings.filterwarnings("ignore", "FMU warnings during the co-simulation")  # the funnel exits are the point
    rows = ["| step h | h/τ | one sample of delay (Simulink, Jacobi) | no delay (Gauss-Seidel) |",
            "|---|---|---|---|"]
    for h in (1e-3, 5e-3, 1e-2, 2e-2):
        cells = [_describe(_loop_figures(*closed_loop(fmus, step=h, tau=PAPER.tau, algorithm=algorithm)), long)
                 for algorithm, long in (("jacobi", True), ("gauss-seidel", False))]
        rows.append(f"| {h:.0e} s | {h / PAPER.tau:g} | {cells[0]} | {cells[1]} |".replace("e-0", "e-"))
    return "\n".join(rows) + "\n"


def openmodelica_expect(fmus):
    """docs/guides/openmodelica.md: the paper's SSP in aspifmu.cosim with both exchange orders."""
    from aspifmu import presets
    from aspifmu.cosim.ssp import simulate_ssp
    from aspifmu.ssp import write_ssp
    with tempfile.TemporaryDirectory(prefix="aspifmu-doc-") as tmp:
        ssp = write_ssp(Path(tmp) / "closed_loop.ssp", presets.load("paper"), fmus=fmus)
        runs = {a: simulate_ssp(ssp, algorithm=a) for a in ("jacobi", "gauss-seidel")}
    j, g = runs["jacobi"], runs["gauss-seidel"]
    late = j["time"] >= STEADY_FROM
    e = j["controller.e"]
    inside = bool(np.all(j["controller.inFunnel"][1:]))
    return (f"With the Jacobi order, the tracking error `controller.e` starts at {e[0]:.3g} µm, "
            f"{'stays inside the funnel throughout' if inside else 'leaves the funnel'}, and over "
            f"40–45 s max \\|e\\| = {np.max(np.abs(e[late])):.2g} µm with \\|`controller.v`\\| ≤ "
            f"{np.max(np.abs(j['controller.v'])):.3g} A. Gauss–Seidel (the controller sees the plant's x "
            f"of the same communication point) differs from it by up to "
            f"{np.max(np.abs(j['plant.x'] - g['plant.x'])):.2g} µm in x and "
            f"{np.max(np.abs(j['controller.v'] - g['controller.v'])):.2g} A in v.\n")


def readme_timing(fmus):
    """README.md: the benchmark's 45 s loop at h = 1e-4 and the paced run (timings), with the
    machine's load when they were measured."""
    import os

    from aspifmu.bench.closed_loop import bench_closed_loop, bench_realtime
    from aspifmu.run import PAPER
    load = os.getloadavg()[0]
    f = bench_closed_loop(fmus, PAPER.stop_time, (1e-4,), 2000, 3, lambda *a: None)
    f.update(bench_realtime(fmus, 2.0, PAPER.step, lambda *a: None))
    c_loop = f.get("c_loop_0.0001")
    return readme_timing_text(f["cosim_whole_0.0001"] * 450_000, f["cosim_loop_0.0001"] / c_loop if c_loop else None,
                              int(f["realtime_misses"]), int(f["realtime_steps"]), max(load, os.getloadavg()[0]))


def readme_timing_text(whole, ratio, misses, steps, load):
    """The README's timing sentence from its figures: the whole run (s), the stepping loop over the
    C loop (None: no C compiler), the paced run's deadline misses and steps, the 1-minute load
    average of the machine while they were measured."""
    ratio = f", with the stepping loop within {ratio:.2g} times a hand-written C loop making the same " \
            "fmi2 calls" if ratio else ""
    return (f"Measured on the 2-core development machine by `python tools/doc_figures.py` (the code of "
            f"`python -m aspifmu.bench`; 1-minute load average {load:.1f}, and timings grow with the load): "
            f"the README's 45 s closed loop at h = 1e-4 (450,000 steps, every output recorded) ran in {whole:.2g} s, "
            f"about {float(f'{45.0 / whole:.2g}'):,.0f} times faster than real time{ratio}; "
            "a run paced to wall-clock time at 1 kHz "
            f"missed {'none' if misses == 0 else misses} of its {steps:,} deadlines (on a quiet machine: "
            "[docs/realtime.md](docs/realtime.md)).\n")


def baseline_comparison(fmus):
    """README.md: the adaptive loop (mode 1) against the baseline (mode 2), the table and the
    verdicts of the report's baseline experiment."""
    from aspifmu.experiments import baseline
    result = baseline.run(fmus)
    return baseline.readme_table(result) + "\n\n" + "\n".join("- " + n for n in result.notes) + "\n"


def readme_step_budget(fmus):
    """README.md: instructions per fmi2DoStep in the closed loop (callgrind, tools/step_budget.py)."""
    import step_budget
    m = step_budget.measure()
    return step_budget_table(*(f"{x:,.0f}" for key in STEP_BUDGET_ORDER for x in m[key]))


STEP_BUDGET_ORDER = [("AspiActuator", False), ("AspiActuator", True), ("AspiController", False),
                     ("AspiController", True)]


def step_budget_table(*counts):
    """The README's table from the mean and worst count of each (FMU, sensor) of STEP_BUDGET_ORDER."""
    a_off, a_off_w, a_on, a_on_w, c_off, c_off_w, c_on, c_on_w = counts
    return ("| FMU | sensor off: mean / worst | sensor on (0.03553 µm, noise 0.01 µm): mean / worst |\n"
            "|---|---|---|\n"
            f"| AspiActuator | {a_off} / {a_off_w} | {a_on} / {a_on_w} |\n"
            f"| AspiController | {c_off} / {c_off_w} | {c_on} / {c_on_w} |\n")


AUDIT_CALLS = 350_000


def glue_audit_table(fmus):
    """docs/fmu-state.md: the strict glue audit (tools/glue_audit.py) at its default size."""
    import glue_audit
    calls = glue_audit.audit_calls(list(fmus), AUDIT_CALLS)
    cells = []
    for model_id, fmu in fmus.items():
        p, b, c = glue_audit.audit_parameters(fmu, 300, 200), glue_audit.audit_blobs(fmu), calls[model_id]
        cells += [model_id, p["cases"], p["refused_at_set"], p["refused_at_init"], p["accepted"], len(p["deferred"]),
                  len(p["unnamed"]), len(p["own_blob_refused"]), len(b["accepted"]), b["crafted"], c["calls"],
                  c["violations"], c["own_blobs_ok"]]
    return glue_audit_text(*map(str, cells))


AUDIT_HEAD = ("| FMU | bad-parameter cases | refused at the set / at initialisation / accepted | deferred refusals | "
              "refusals not naming a variable set | own blobs refused | crafted blobs (unreachable output) accepted | "
              "strict random calls (violations) | own blobs of those accepted back |\n"
              "|---|---|---|---|---|---|---|---|---|\n")
AUDIT_ROW = "| {} | {} | {} / {} / {} | {} | {} | {} | {} of {} | {} ({}) | {} |\n"
AUDIT_ROW_RE = re.compile(r"^\| (Aspi\w+) \| ([\d,]+) \| ([\d,]+) / ([\d,]+) / ([\d,]+) \| (\d+) \| (\d+) \| (\d+) \| "
                          r"(\d+) of (\d+) \| ([\d,]+) \((\d+)\) \| ([\d,]+) \|$", re.M)


def glue_audit_text(*cells):
    """The audit's table from 13 cells per FMU (strings): id, cases, refused at the set, at
    initialisation, accepted, deferred, unnamed, own blobs refused, crafted blobs accepted, crafted,
    calls, violations, own blobs accepted back."""
    rows = [cells[i:i + 13] for i in range(0, len(cells), 13)]
    num = [[int(x.replace(",", "")) for x in r[1:]] for r in rows]
    text = AUDIT_HEAD + "".join(AUDIT_ROW.format(r[0], *(f"{x:,}" for x in n)) for r, n in zip(rows, num, strict=True))
    return text + (f"\n{sum(n[9] for n in num):,} random calls in strict mode, {sum(n[10] for n in num)} "
                   "violations.\n")


SANITIZER_CALLS = 400_000
FUZZ_COLUMNS = ("calls", "steps_ok", "deserialized_ok", "restored_ok", "errors", "discards", "violations")
FUZZ_ROW_RE = re.compile(r"^\| (Aspi\w+) \| " + r" \| ".join([r"([\d,]+)"] * len(FUZZ_COLUMNS)) + r" \|$", re.M)


def sanitizer_fuzz_table(fmus):
    """docs/fmu-state.md: random calls (tools/fuzz_fmi2.c, strict) under ASan + UBSan, seed 1."""
    import glue_audit
    from chost import SANITIZE
    out = glue_audit.audit_calls(list(fmus), SANITIZER_CALLS, seed=1, extra=SANITIZE)
    bad = [m for m, c in out.items() if c["exit"] != 0]
    if bad:
        raise RuntimeError(f"the sanitizer run of {bad} failed:\n" + "\n".join(out[m]["stderr"] for m in bad))
    return sanitizer_fuzz_text(*(str(x) for m, c in out.items() for x in (m, *(c[k] for k in FUZZ_COLUMNS))))


def sanitizer_fuzz_text(*cells):
    """The table from 8 cells per FMU (strings): id and the counts of FUZZ_COLUMNS."""
    k = 1 + len(FUZZ_COLUMNS)
    rows = [(cells[i], [int(x.replace(",", "")) for x in cells[i + 1:i + k]]) for i in range(0, len(cells), k)]
    text = ("| FMU | calls | successful steps | accepted blobs | restores | fmi2Error | fmi2Discard | violations |\n"
            "|---|---|---|---|---|---|---|---|\n")
    text += "".join(f"| {m} | " + " | ".join(f"{x:,}" for x in n) + " |\n" for m, n in rows)
    return text + (f"\n{sum(n[0] for _m, n in rows):,} calls under ASan + UBSan: 0 crashes, 0 sanitizer reports, "
                   f"{sum(n[6] for _m, n in rows)} violations of the strict checks.\n")


BLOCKS = {"simulink_table": simulink_table, "openmodelica_expect": openmodelica_expect,
          "readme_timing": readme_timing, "readme_step_budget": readme_step_budget,
          "glue_audit_table": glue_audit_table, "baseline_comparison": baseline_comparison,
          "sanitizer_fuzz_table": sanitizer_fuzz_table}


def _groups(pattern):
    def parse(text):
        m = pattern.search(text)
        return m.groups() if m else None
    return parse


# measured blocks (timings, instruction counts, the audit): how to read their figures back from the
# text, their text from those figures (strings), and which figures --check compares within the tolerance
TIMINGS = {
    "readme_timing": (_groups(re.compile(r"load average ([\d.]+),.*?ran in ([\d.e+-]+) s, about [\d.e+-]+ times "
                                         r"faster than real time(?:, with the stepping loop within ([\d.e+-]+) "
                                         r"times)?.*? missed (\w+) of its ([\d,]+) deadlines", re.S)),
                      lambda load, whole, ratio, misses, steps: readme_timing_text(
                          float(whole), float(ratio) if ratio else None, 0 if misses == "none" else int(misses),
                          int(steps.replace(",", "")), float(load)), slice(1, 3)),
    "readme_step_budget": (_groups(re.compile(r"\| AspiActuator \| ([\d,]+) / ([\d,]+) \| ([\d,]+) / ([\d,]+) \|\n"
                                              r"\| AspiController \| ([\d,]+) / ([\d,]+) \| ([\d,]+) / ([\d,]+) \|")),
                           step_budget_table, slice(0, 8)),
    # deterministic (seeded), but minutes long and moved by any change of the glue
    "glue_audit_table": (lambda text: tuple(c for m in AUDIT_ROW_RE.finditer(text) for c in m.groups()) or None,
                         glue_audit_text, slice(0, 0)),
    "sanitizer_fuzz_table": (lambda text: tuple(c for m in FUZZ_ROW_RE.finditer(text) for c in m.groups()) or None,
                             sanitizer_fuzz_text, slice(0, 0)),
}
FILES = ["README.md", *sorted(str(p.relative_to(ROOT)) for p in (ROOT / "docs").rglob("*.md"))]


def blocks_in(text):
    """[(name, current text)] of the blocks in a document."""
    return [(m.group(2), m.group(3)) for m in BLOCK.finditer(text)]


def render(names, fmus=None):
    """{name: fresh text} of the named blocks (FMUs built now unless given)."""
    if fmus is None:
        from aspifmu.fmubuild import build_fmus
        fmus = build_fmus(tempfile.mkdtemp(prefix="aspifmu-doc-fmus-"), update_sources=False)
    return {name: BLOCKS[name](fmus) for name in names}


def rewrite(text, fresh):
    """The document with each block of ``fresh`` replaced."""
    return BLOCK.sub(lambda m: m.group(1) + fresh.get(m.group(2), m.group(3)) + m.group(4), text)


def _number(text):
    return float(text.replace(",", ""))


def _timing_close(name, old, new):
    parse, _render, keep = TIMINGS[name]
    a, b = parse(old), parse(new)
    if not a or not b:
        return False
    return all(x is None or y is None or 1 / TIMING_TOLERANCE <= _number(x) / _number(y) <= TIMING_TOLERANCE
               for x, y in zip(a[keep], b[keep], strict=True))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--check", action="store_true", help="compare instead of rewriting; exit 1 on a difference")
    ap.add_argument("--only", nargs="*", default=None, help="block names (default: all)")
    args = ap.parse_args(argv)
    names = args.only or list(BLOCKS)
    docs = {f: (ROOT / f).read_text(encoding="utf-8") for f in FILES}
    used = {n for text in docs.values() for n, _ in blocks_in(text)}
    fresh = render([n for n in names if n in used])
    bad = 0
    for f, text in docs.items():
        for name, old in blocks_in(text):
            if name not in fresh or old == fresh[name]:
                continue
            close = name in TIMINGS and _timing_close(name, old, fresh[name])
            print(f"{f}: block {name} {'within the timing tolerance' if close else 'differs'}:\n"
                  f"--- in the document\n{old}--- now\n{fresh[name]}")
            bad += not close
        if not args.check:
            new = rewrite(text, fresh)
            if new != text:
                (ROOT / f).write_text(new, encoding="utf-8")
                print(f"rewrote {f}")
    return 1 if args.check and bad else 0


if __name__ == "__main__":
    sys.exit(main())
