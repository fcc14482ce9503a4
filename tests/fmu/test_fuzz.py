"""Random FMI 2.0 call sequences (tools/fuzz_fmi2.c, a C host: no Python between the calls,
so a crash is the FMU's) against every FMU: each call returns a defined status, every
fmi2Discard and fmi2Error comes with a logger message, fmi2LastSuccessfulTime and the
outputs stay finite. Here without sanitizers; .ci/run runs the same host on binaries built
with AddressSanitizer and UndefinedBehaviorSanitizer (tools/sanitizer_fuzz.py)."""
import subprocess
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2] / "tools"))
chost = pytest.importorskip("chost", reason="tools/ is part of a checkout, not of the installed package")


@pytest.fixture(scope="module")
def fuzzer(tmp_path_factory):
    return chost.build_host("fuzz_fmi2.c", tmp_path_factory.mktemp("fuzz") / "fuzz_fmi2", ["-O1"])


def test_random_call_sequences_keep_every_promise(fuzzer, fmu_id, tmp_path):
    lib = chost.build_fmu_binary(fmu_id, tmp_path / f"{fmu_id}.so")
    proc = subprocess.run([str(fuzzer), str(lib), "100000", "7"], capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    words = proc.stdout.split()
    counts = dict(zip(words[::2], map(int, words[1::2]), strict=False))
    assert counts["calls"] >= 100000 and counts["violations"] == 0, counts
    # every part of the API was reached: steps, restores, accepted (also resealed) blobs, refusals
    assert counts["steps_ok"] > 1000 and counts["restored_ok"] > 200 and counts["deserialized_ok"] > 200, counts
    assert counts["errors"] > 10000 and counts["discards"] > 500, counts
