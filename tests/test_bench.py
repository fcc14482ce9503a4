"""The benchmark runs and prints its ratios (tiny sizes; no timing is asserted)."""
import io
import re
import subprocess
import sys

from aspifmu import bench


def test_bench_prints_ratios_and_identify_times():
    out = io.StringIO()
    figures = bench.run(samples=400, reference_samples=40, repeat=1, out=out)
    text = out.getvalue()
    assert re.search(r"hysteresis per sample .* \d+x", text)
    assert re.search(r"inverse per sample .* \d+x", text)
    assert "identify 400 samples, quasi-static" in text and "with dt (tau)" in text
    for key in ("hysteresis_ratio", "inverse_ratio", "identify_quasi_static_s", "identify_with_dt_s"):
        assert figures[key] > 0
    # the numpy reference and the extension compute the same thing
    assert "agreement with the numpy reference" in text
    assert figures["agreement_hysteresis"] < 1e-10 and figures["agreement_inverse"] < 1e-9


def test_bench_module_runs_from_the_command_line():
    proc = subprocess.run([sys.executable, "-m", "aspifmu.bench", "--samples", "300",
                           "--reference-samples", "20", "--repeat", "1"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert "ratio" in proc.stdout
