"""Figures (PNG, matplotlib Agg), CSV files and report.md for the experiments.

``write_report(results, out_dir)`` takes the list of ``ExperimentResult`` of
``aspifmu.experiments.run_all`` and writes into out_dir:

* ``<experiment>_<label>.csv`` -- every simulated array (cosim results and derived series);
* ``<figure>.png`` -- the paper's figures redrawn from this run (axes with units, legends);
* ``report.md`` -- one table row per claim: the paper's figure and value, this run's figure
  and value, and whether it holds; then the figures and the identified parameters.

Returns the path of report.md. ``table(results)`` gives the table alone (markdown).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from .cosim import write_csv
from .experiments._common import PAPER_FIGURES


def _plt():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, out_dir, name):
    path = Path(out_dir) / name
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _plt().close(fig)
    return name


# --------------------------------------------------------------------------------- figures


def fig_identification(res, out_dir):
    plt = _plt()
    d = res.data["data"]
    fig, ax = plt.subplots(3, 1, figsize=(8, 7.5), sharex=True)
    ax[0].plot(d["time"], d["v"], lw=0.8, label=r"$v = 6\,e^{-0.25t}\sin 2\pi t$")
    ax[0].set_ylabel("current v (A)")
    ax[0].legend(loc="upper right")
    ax[1].plot(d["time"], d["x"], lw=0.8, label="measured x (quantised + noise)")
    ax[1].plot(d["time"], d["x_model"], lw=0.8, ls="--", label="identified model")
    ax[1].set_ylabel("displacement x (µm)")
    ax[1].legend(loc="upper right")
    ax[2].plot(d["time"], d["e_m"], lw=0.6, label="model error e_m (eq. 87)")
    for s in (-2.5, 2.5):
        ax[2].axhline(s, color="r", ls=":", lw=1, label="paper's bound ±2.5 %" if s > 0 else None)
    ax[2].set_ylabel("e_m (%)")
    ax[2].set_xlabel("time t (s)")
    ax[2].legend(loc="upper right")
    fig.suptitle("Identification from co-simulated sensor data (cf. paper Figs 10-11)")
    fig2, bx = plt.subplots(figsize=(6, 5))
    bx.plot(d["v"], d["x"], lw=0.6, label="measured")
    bx.plot(d["v"], d["x_model"], lw=0.6, ls="--", label="identified model")
    bx.set_xlabel("current v (A)")
    bx.set_ylabel("displacement x (µm)")
    bx.legend()
    bx.set_title("Identification data: x against v")
    return [_save(fig, out_dir, "identification.png"),
            _save(fig2, out_dir, "identification_xv.png")]


def fig_loops(res, out_dir):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6.5, 5))
    fig2, bx = plt.subplots(figsize=(6.5, 4.5))
    for key, d in res.data.items():
        if key.startswith("loop_"):
            b0 = key.split("=")[1]
            ax.plot(d["plant.v"], d["plant.u"], lw=0.8, label=f"B0 = {b0} A")
        elif key.startswith("gap_"):
            b0 = key.split("=")[1]
            i = int(np.argmax(d["gap"]))
            line, = bx.plot(d["v"], d["gap"], lw=1, label=f"B0 = {b0} A")
            bx.plot(d["v"][i], d["gap"][i], "o", color=line.get_color())
    ax.set_xlabel("current v (A)")
    ax.set_ylabel("hysteresis output u (µm)")
    ax.set_title("ASPI loops, v = B0 sin 2πt (cf. paper Fig. 8)")
    ax.legend()
    bx.axvline(0, color="k", lw=0.5)
    bx.set_xlabel("current v (A)")
    bx.set_ylabel("gap u_desc - u_asc (µm)")
    bx.set_title("Hysteresis gap, peaks at v < 0 (cf. paper Fig. 9)")
    bx.legend()
    return [_save(fig, out_dir, "loops.png"), _save(fig2, out_dir, "gap.png")]


def fig_compensation(res, out_dir):
    plt = _plt()
    labels = sorted({k.split("_")[0] for k in res.data}, key=["exact", "identified"].index)
    fig, ax = plt.subplots(1, len(labels), figsize=(5.5 * len(labels), 5), squeeze=False)
    for j, label in enumerate(labels):
        runs = [(k, d) for k, d in res.data.items() if k.startswith(label + "_")]
        for n, (key, d) in enumerate(reversed(runs)):  # largest first, so all stay visible
            b1 = key.split("=")[1]
            ax[0, j].plot(d["controller.ud"], d["plant.u"], lw=3.0 - 1.0 * n,
                          label=f"B1 = {b1} µm")
        ax[0, j].set_xlabel("desired output u_d (µm)")
        ax[0, j].set_ylabel("actuator output u (µm)")
        ax[0, j].set_title(f"{label} model in the inverse")
        ax[0, j].legend()
    fig.suptitle("Open-loop inverse compensation, u_d = B1 sin 2πt (cf. paper Fig. 13)")
    out = [_save(fig, out_dir, "compensation.png")]
    if "identified" in labels:
        fig2, bx = plt.subplots(figsize=(8, 4))
        for key, d in res.data.items():
            if key.startswith("identified_"):
                bx.plot(d["time"], d["plant.u"] - d["controller.ud"], lw=0.8,
                        label=f"B1 = {key.split('=')[1]} µm")
        bx.set_xlabel("time t (s)")
        bx.set_ylabel("u - u_d (µm)")
        bx.set_title("Compensation error with the identified model")
        bx.legend()
        out.append(_save(fig2, out_dir, "compensation_error.png"))
    return out


def fig_closed_loop(res, out_dir):
    plt = _plt()
    keys = [k for k in ("exact", "identified") if f"{k}_tracking" in res.data]
    names = {"exact": "exact model", "identified": "identified model + sensor"}
    fig, ax = plt.subplots(len(keys), 2, figsize=(11, 3.6 * len(keys)), squeeze=False)
    for i, k in enumerate(keys):
        d = res.data[f"{k}_tracking"]
        for j, (lo, hi) in enumerate(((0.0, d["time"][-1]), (40.0, d["time"][-1]))):
            m = (d["time"] >= lo) & (d["time"] <= hi)
            a = ax[i, j]
            a.plot(d["time"][m], d["e"][m], lw=0.7, label="error e = x - x_d")
            a.plot(d["time"][m], d["funnelUp"][m], "r--", lw=0.8, label="funnel Mlow ρ(t), Mup ρ(t)")
            a.plot(d["time"][m], d["funnelLow"][m], "r--", lw=0.8)
            if j == 0:
                a.set_ylim(-2.5, 2.5)
            else:
                a.axhline(0.45, color="g", ls=":", lw=1, label="paper's ±0.45 µm")
                a.axhline(-0.45, color="g", ls=":", lw=1)
                a.set_ylim(-0.6, 0.6)
            a.set_xlabel("time t (s)")
            a.set_ylabel("tracking error (µm)")
            a.set_title(f"{names[k]}: " + ("whole run" if j == 0 else "last 5 s"))
            a.legend(loc="upper right", fontsize=8)
    fig.suptitle("Tracking error inside the prescribed funnel (cf. paper Fig. 14)")
    out = [_save(fig, out_dir, "closed_loop_error.png")]

    # the noisy identified-model trace is drawn first, below the smooth exact one
    # (drawn last it covered the exact trace completely)
    zorder = {"exact": 3, "identified": 2}
    fig2, bx = plt.subplots(1, 2, figsize=(11, 4.5))
    for k in keys:
        d = res.data[f"{k}_tracking"]
        late = d["time"] >= 5.0
        bx[0].plot(d["xd"][late], d["x"][late], lw=0.7, label=names[k] + " (t ≥ 5 s)",
                   zorder=zorder[k])
        bx[1].plot(d["time"], d["x"], lw=0.7, label=f"x, {names[k]}", zorder=zorder[k])
    d = res.data[f"{keys[0]}_tracking"]
    bx[1].plot(d["time"], d["xd"], "k--", lw=0.7, label="x_d = 5 sin t")
    bx[0].set_xlabel("reference x_d (µm)")
    bx[0].set_ylabel("displacement x (µm)")
    bx[0].set_title("x against x_d (cf. paper Fig. 15)")
    bx[0].legend()
    bx[1].set_xlim(0, 15)
    bx[1].set_xlabel("time t (s)")
    bx[1].set_ylabel("displacement (µm)")
    bx[1].set_title("first 15 s")
    bx[1].legend(fontsize=8)
    out.append(_save(fig2, out_dir, "closed_loop_tracking.png"))

    fig3, cx = plt.subplots(figsize=(8, 4))
    for k in keys:
        d = res.data[f"{k}_tracking"]
        cx.plot(d["time"], d["v"], lw=0.6, label=names[k], zorder=zorder[k])
    cx.axhline(3, color="g", ls=":", lw=1, label="paper's ≈ ±3 A")
    cx.axhline(-3, color="g", ls=":", lw=1)
    cx.set_xlabel("time t (s)")
    cx.set_ylabel("current v (A)")
    cx.set_title("Control current (cf. paper Fig. 16)")
    cx.legend(fontsize=8)
    out.append(_save(fig3, out_dir, "closed_loop_current.png"))
    return out


FIGURES = {
    "identification": fig_identification,
    "loops": fig_loops,
    "compensation": fig_compensation,
    "closed_loop": fig_closed_loop,
}


# --------------------------------------------------------------------------------- report


def table(results):
    """The markdown table: one row per claim."""
    lines = ["| experiment | paper | quantity | paper's value | this run | this run's figure | holds |",
             "|---|---|---|---|---|---|---|"]
    for res in results:
        for row in res.rows:
            fig = f"[{row.figure}]({row.figure})" if row.figure else ""
            cells = [res.name, row.paper_figure or PAPER_FIGURES.get(res.name, ""),
                     row.quantity, row.paper, row.this_run, fig, row.verdict]
            lines.append("| " + " | ".join(c.replace("|", "\\|") for c in cells) + " |")
    return "\n".join(lines)


def write_csvs(results, out_dir):
    names = []
    for res in results:
        for label, arr in res.data.items():
            name = f"{res.name}_{label}.csv".replace("=", "_").replace(" ", "_")
            write_csv(arr, Path(out_dir) / name)
            names.append(name)
    return names


def write_report(results, out_dir, runtime=None, fmus=None):
    """Write CSVs, PNGs and report.md into out_dir; returns the path of report.md."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csvs = write_csvs(results, out_dir)
    figures = {}
    for res in results:
        figs = FIGURES[res.name](res, out_dir) if res.name in FIGURES else []
        figures[res.name] = figs
        for row in res.rows:
            if not row.figure or row.figure not in figs:
                row.figure = figs[0] if figs else ""
    ok = all(r.holds for r in results)
    md = ["# aspifmu: reproduction of Li, Su, Chen (2014)", ""]
    md.append("Every experiment is a fixed-step co-simulation of the FMUs AspiActuator and "
              "AspiController (`aspifmu.cosim`, Gauss-Seidel, controller first). "
              "Claims marked `-` are shown for comparison only.")
    md.append("")
    md += [table(results), ""]
    md.append(f"**Overall: {'every claim holds' if ok else 'SOME CLAIMS DO NOT HOLD'}.**")
    if runtime is not None:
        md.append(f"Build check and co-simulations: {runtime:.1f} s.")
    md.append("")
    for res in results:
        md += [f"## {res.title} ({PAPER_FIGURES.get(res.name, '')})", ""]
        doc = _module_doc(res.name)
        if doc:
            md += [doc, ""]
        for fig in figures[res.name]:
            md += [f"![{fig}]({fig})", ""]
        if res.name == "identification":
            md += _parameter_table(res)
        if res.name == "closed_loop":
            mism = {k: v for k, v in res.extra.items() if k.endswith("timing_mismatch")}
            if mism:
                md += ["Timing check: the controller's own error output equals x(t_k) - x_d(t_k) "
                       "from the plant's row k to " + ", ".join(f"{v:.1e} um ({k.split('_')[0]})"
                                                                for k, v in mism.items()) + ".", ""]
    md += ["## Files", "", "CSV (header row of column names, full precision): "
           + ", ".join(f"`{c}`" for c in csvs) + ".", ""]
    if fmus:
        md += ["FMUs: " + ", ".join(f"`{os.path.relpath(p, out_dir)}`" for p in fmus.values())
               + ".", ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(md))
    return path


def _module_doc(name):
    import importlib
    try:
        mod = importlib.import_module(f"aspifmu.experiments.{name}")
    except ImportError:
        return ""
    doc = (mod.__doc__ or "").strip().split("\n\n")
    return "\n\n".join(" ".join(p.split()) for p in doc[1:]) if len(doc) > 1 else ""


def _parameter_table(res):
    rep = res.extra.get("report")
    rows = ["| weight | paper | identified |", "|---|---|---|"]
    for name, paper, fitted in res.extra.get("parameter_table", []):
        rows.append(f"| {name} | {paper:.4f} | {fitted:.4f} |")
    if rep is not None:
        rows.append(f"| tau (s) | (plant 0.1) | {rep.tau:.5f} |")
    sensor = res.extra.get("sensor", {})
    note = (f"Sensor: quantisation {sensor.get('resolution')} µm, noise σ = "
            f"{sensor.get('noiseStd')} µm (seed {sensor.get('seed')}). ")
    truth, fit = res.extra.get("truth"), res.extra.get("identified")
    if truth is not None and fit is not None:
        def slope(p):
            return float(p.p0 + np.dot(p.q, p.c))
        note += ("The regressors of p0 (v itself) and of the shifts with c = 1.1 and 1.2 are "
                 "nearly collinear, so noisy data trade p0, q1, q2 against each other; their "
                 "combined slope after a reversal, p0 + Σ q_j c_j, is well determined: "
                 f"paper {slope(truth):.4f}, identified {slope(fit):.4f} µm/A.")
    return ["Identified parameters (thresholds r and slopes c fixed at the paper's):", ""] + \
        rows + ["", note, ""]


__all__ = ["write_report", "table", "write_csvs", "FIGURES"]
