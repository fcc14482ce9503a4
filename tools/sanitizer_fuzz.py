"""Random FMI 2.0 call sequences against every FMU of fmu_src, built with AddressSanitizer and
UndefinedBehaviorSanitizer (tools/fuzz_fmi2.c is the host; no Python in the process, so no
sanitizer runtime preloading).

    python tools/sanitizer_fuzz.py --calls 200000          # per FMU; CI runs this
    python tools/sanitizer_fuzz.py --calls 600000 --seeds 3

Fails (exit 1) on any sanitizer report (all are fatal), on a status outside OK, Warning,
Discard, Error, on a Discard or Error without a logger message, on a non-finite
fmi2LastSuccessfulTime or output after a step, and on leaked memory at exit (LeakSanitizer).
Prints the calls, successful steps, accepted blobs and restores per FMU.
"""
from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from chost import SANITIZE, build_fmu_binary, build_host, model_ids


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--calls", type=int, default=200_000, help="random calls per FMU and seed")
    ap.add_argument("--seeds", type=int, default=1, help="independent runs per FMU")
    args = ap.parse_args(argv)
    env = dict(os.environ, ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:exitcode=99",
               UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1:exitcode=98")
    total, failed, start = 0, False, time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="aspifmu-fuzz-") as tmp:
        tmp = Path(tmp)
        host = build_host("fuzz_fmi2.c", tmp / "fuzz_fmi2", SANITIZE)
        for model_id in model_ids():
            lib = build_fmu_binary(model_id, tmp / f"{model_id}.so", SANITIZE)
            for seed in range(1, args.seeds + 1):
                proc = subprocess.run([str(host), str(lib), str(args.calls), str(seed)], capture_output=True,
                                      text=True, env=env)
                line = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
                print(f"{model_id} seed {seed}: {line or '(no summary)'} (exit {proc.returncode})")
                if proc.returncode != 0:
                    failed = True
                    print(proc.stderr[-4000:], file=sys.stderr)
                else:
                    total += int(line.split()[1])
    print(f"{total} random calls under ASan + UBSan in {time.perf_counter() - start:.1f} s: "
          f"{'FAILED' if failed else '0 crashes, 0 sanitizer reports, 0 violations'}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
