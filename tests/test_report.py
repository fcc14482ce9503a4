"""The report's semantics: what "holds" means, where hardware values go, the assumptions,
and that the report only lays out what the experiments hand it."""
import numpy as np
import pytest
from aspifmu import report
from aspifmu.experiments import ASSUMPTIONS, Claim, ExperimentResult, Figure, Kind, Run, Table


def _rows(md):
    lines = [ln for ln in md.splitlines() if ln.startswith("| ") and not ln.startswith("|---")]
    cells = [[c.strip() for c in ln.strip("|").split(" | ")] for ln in lines]
    header = cells[0]
    return [dict(zip(header, row, strict=False)) for row in cells[1:]]


def test_a_hardware_value_cannot_be_held_and_a_paper_value_needs_a_verdict():
    with pytest.raises(ValueError, match="never held"):
        Claim("e", "0.45 um", "0.05 um", Kind.HARDWARE, True)
    with pytest.raises(ValueError, match="needs holds"):
        Claim("e", "0.45 um", "0.05 um", Kind.PAPER)
    with pytest.raises(TypeError):
        Claim("e", "0.45 um", "0.05 um", "hardware")


def test_hardware_values_go_to_their_own_column_without_a_verdict():
    res = ExperimentResult(name="x", title="X", paper_figures="Fig. 1", claims=[
        Claim("a", "1 um", "1.01 um", Kind.PAPER, True, figure="f"),
        Claim("b", "0.45 um", "0.05 um", Kind.HARDWARE),
        Claim("c", "not given", "3", Kind.CHECK, False)])
    rows = _rows(report.table([res], "svg"))
    assert [r["holds"] for r in rows] == ["yes", "-", "NO"]
    assert rows[0]["paper (same conditions)"] == "1 um" and rows[0]["paper (hardware)"] == ""
    assert rows[1]["paper (same conditions)"] == "" and rows[1]["paper (hardware)"] == "0.45 um"
    assert rows[0]["this run's figure"] == "[f.svg](f.svg)"
    assert not res.holds


def test_report_lays_out_runs_figures_tables_and_assumptions(tmp_path):
    from aspifmu.experiments._plot import subplots

    data = np.zeros(3, dtype=[("time", float), ("y", float)])

    def draw():
        fig, ax = subplots()
        ax.plot(data["time"], data["y"])
        return fig
    res = ExperimentResult(name="x", title="X", description="What X shows.",
                           runs=[Run("r1", "run 1", {"a": 1.0}, data)],
                           claims=[Claim("a", "1", "1", Kind.PAPER, True, figure="xfig")],
                           figures=[Figure("xfig", draw)],
                           tables=[Table("T:", ("k", "v"), (("p0", "1.0"),))],
                           notes=["A note."])
    before = (list(res.claims), list(res.runs))
    for fmt, magic in (("png", b"\x89PNG"), ("svg", b"<?xml"), ("pdf", b"%PDF")):
        out = tmp_path / fmt
        md = report.write_report([res], out, assumptions=ASSUMPTIONS, fmt=fmt).read_text()
        assert (out / f"xfig.{fmt}").read_bytes().startswith(magic)
        assert f"![xfig.{fmt}](xfig.{fmt})" in md
    assert (out / "x_r1.csv").exists()
    assert "What X shows." in md and "| p0 | 1.0 |" in md and "A note." in md
    assert (list(res.claims), list(res.runs)) == before   # nothing changed
    top = md.split("| experiment |")[0]
    assert "## Assumptions" in top and "tau = 0.1 s" in top and "paper gives no time constant" in top
    with pytest.raises(ValueError, match="format"):
        report.write_report([res], tmp_path / "bad", fmt="jpg")


def test_report_does_not_special_case_experiments():
    import inspect
    src = inspect.getsource(report)
    for name in ("identification", "closed_loop", "compensation", "loops", "split(",
                 "importlib", "extra"):
        assert name not in src, name
