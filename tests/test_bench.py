"""The benchmark runs at tiny sizes, prints every table, and its contestants compute the
same thing (no timing is asserted: timings depend on the machine and its load)."""
import io
import re
import subprocess
import sys

import pytest
from aspifmu import bench


def test_bench_runs_every_part_and_its_contestants_agree(fmus):
    out = io.StringIO()
    f = bench.run(stop_time=0.05, steps=(1e-3, 1e-4), slow_steps=20,
                  realtime_seconds=0.02, core_samples=400, reference_samples=40,
                  identify_sizes=(500,), repeat=1, fmus=fmus, out=out)
    text = out.getvalue()
    for h in ("0.001", "0.0001"):
        # the C loop, the fmpy loop and aspifmu.cosim record the same outputs, bit for bit
        assert f[f"c_agreement_{h}"] == 0.0 and f[f"fmpy_agreement_{h}"] == 0.0
        for key in ("c_loop", "cosim_loop", "cosim_whole", "python_loop", "fmpy_loop"):
            assert f[f"{key}_{h}"] > 0, key
        assert re.search(rf"h = {h}: compiled loop / C loop \d+\.\d+x \(target <= 3x\), "
                         r"whole call / C loop \d+\.\d+x", text)
        assert re.search(rf"h = {h}: plain fmpy loop / compiled loop \d+\.\dx \(target >= 15x\)", text)
        assert re.search(rf"h = {h}: .* faster than real time", text)
    assert "C loop (cloop.c; its loop)" in text and "plain fmpy FMU2Slave loop" in text
    assert f["realtime_steps"] == 20 and f["realtime_loop_time"] >= 0.02 - 1e-6
    assert f["realtime_sleep_steps"] == 20 and f["realtime_sleep_loop_time"] >= 0.02 - 1e-6
    assert re.search(r"deadline misses \(> h/2 late\) \d+", text)
    assert re.search(r"controller fmi2DoStep wall time: max", text)
    assert re.search(r"hysteresis per sample .* \d+x", text)
    assert "52-step bisection" in text
    assert f["agreement_hysteresis"] < 1e-10 and f["agreement_inverse"] < 1e-9
    assert re.search(r"BLAS threads available: ", text)
    assert f["identify_with_dt_500_s"] > 0 and "with dt (tau search)" in text


@pytest.mark.slow
def test_bench_module_runs_from_the_command_line():
    proc = subprocess.run([sys.executable, "-m", "aspifmu.bench", "--quick", "--repeat", "1"],
                          capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    assert "faster than real time" in proc.stdout and "ratio" in proc.stdout
