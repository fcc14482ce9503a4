"""Figures, CSV files and report.md for the experiments.

``write_report(results, out_dir)`` takes the list of ``ExperimentResult`` of
``aspifmu.experiments.run_all`` and writes into out_dir:

* ``<experiment>_<run>.csv`` -- every run's array (cosim results and derived series);
* ``<figure>.<format>`` -- each experiment's figures (PNG by default; SVG or PDF);
* ``report.md`` -- the assumptions, one table row per claim (the paper's figure, its value
  under the same conditions or on hardware, this run's value and figure, whether it
  holds), then per experiment its description, figures, tables and notes.

Returns the path of report.md. ``table(results)`` gives the claims table alone (Markdown).
The report only lays out what the experiments hand it; it does not change their results.
"""

from __future__ import annotations

import os
from pathlib import Path

from .cosim import write_csv
from .experiments.result import Kind

__all__ = ["write_report", "table", "write_csvs", "write_figures", "FORMATS", "HEADER"]

FORMATS = ("png", "svg", "pdf")
HEADER = ("experiment", "paper", "quantity", "paper (same conditions)", "paper (hardware)",
          "this run", "this run's figure", "holds")
_DPI = 110


def _cell(text):
    return str(text).replace("|", "\\|")


def _markdown_table(columns, rows):
    lines = ["| " + " | ".join(_cell(c) for c in columns) + " |",
             "|" + "---|" * len(columns)]
    lines += ["| " + " | ".join(_cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def _figure_file(name, fmt):
    return f"{name}.{fmt}" if name else ""


def table(results, fmt="png"):
    """The Markdown table: one row per claim. A claim's paper value goes to the column its
    kind names: "paper (same conditions)" (held or not) or "paper (hardware)" (never held)."""
    rows = []
    for res in results:
        for c in res.claims:
            same = "" if c.kind is Kind.HARDWARE else c.paper
            hardware = c.paper if c.kind is Kind.HARDWARE else ""
            fig = _figure_file(c.figure, fmt)
            rows.append((res.name, c.paper_figure or res.paper_figures, c.what, same, hardware,
                         c.this_run, f"[{fig}]({fig})" if fig else "", c.verdict))
    return _markdown_table(HEADER, rows)


def write_csvs(results, out_dir):
    """One CSV per run; returns the file names."""
    names = []
    for res in results:
        for run in res.runs:
            name = f"{res.name}_{run.name}.csv"
            write_csv(run.result, Path(out_dir) / name)
            names.append(name)
    return names


def write_figures(result, out_dir, fmt="png"):
    """Draw and save each figure of one experiment; returns the file names."""
    names = []
    for figure in result.figures:
        fig = figure.draw()
        import matplotlib.pyplot as plt  # after draw(), which chose the Agg backend
        name = _figure_file(figure.name, fmt)
        try:
            fig.savefig(Path(out_dir) / name, dpi=_DPI, format=fmt)
        finally:
            plt.close(fig)
        names.append(name)
    return names


def write_report(results, out_dir, runtime=None, fmus=None, assumptions=(), fmt="png"):
    """Write CSVs, figures and report.md into out_dir; returns the path of report.md.

    assumptions: Markdown bullet texts stated at the top (this project's assumptions);
    fmt: figure format, one of FORMATS."""
    if fmt not in FORMATS:
        raise ValueError(f"figure format {fmt!r}: use one of {', '.join(FORMATS)}")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    csvs = write_csvs(results, out_dir)
    figures = {res.name: write_figures(res, out_dir, fmt) for res in results}
    ok = all(r.holds for r in results)
    md = ["# aspifmu: reproduction of Li, Su, Chen (2014)", ""]
    if assumptions:
        md += ["## Assumptions of this reproduction", ""]
        md += [f"- {a}" for a in assumptions] + [""]
    md += ["Every experiment is a fixed-step co-simulation of the FMUs AspiActuator and "
           "AspiController (`aspifmu.cosim`). **holds** is given only where the paper's "
           "value was obtained under the conditions reproduced here (its simulations, its "
           "printed numbers, its theory, its figures' qualitative shape). Values the paper "
           "measured on hardware are shown in the column *paper (hardware)* for reference "
           "and are never marked as held; `-` marks a row without a verdict.", ""]
    md += [table(results, fmt), ""]
    md.append(f"**Overall: {'every claim holds' if ok else 'SOME CLAIMS DO NOT HOLD'}.**")
    if runtime is not None:
        md.append(f"Build check and co-simulations: {runtime:.1f} s.")
    md.append("")
    for res in results:
        md += [f"## {res.title}" + (f" ({res.paper_figures})" if res.paper_figures else ""), ""]
        if res.description:
            md += [res.description, ""]
        for fig in figures[res.name]:
            md += [f"![{fig}]({fig})", ""]
        for t in res.tables:
            md += [t.caption, "", _markdown_table(t.columns, t.rows), ""]
        for note in res.notes:
            md += [note, ""]
    md += ["## Files", "", "CSV (header row of column names, full precision): "
           + ", ".join(f"`{c}`" for c in csvs) + ".", ""]
    if fmus:
        md += ["FMUs: " + ", ".join(f"`{os.path.relpath(p, out_dir)}`" for p in fmus.values())
               + ".", ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(md))
    return path
