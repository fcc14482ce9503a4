"""The win64 DLLs tested, not just built: a small FMI master (tests/c/closed_loop_host.c
over the closed loop every C host shares, ``aspifmu.bench.cloop.LOOP_SOURCE``)
cross-compiled for Windows runs the README's closed loop under wine with the win64
binaries of ``--platforms all``; the same program compiled for the host runs it with the
linux64 binaries. The outputs agree to 1e-12.

Without wine the test is skipped with the reason, except in CI (``CI`` or
``ASPIFMU_REQUIRE_WINE`` set; .ci/run installs wine64 and sets the latter), where it fails.
"""
import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from aspifmu import fmubuild
from aspifmu.bench.cloop import LOOP_SOURCE
from aspifmu.fmubuild.compiler import native_compiler, zig_compiler
from fmpy import read_model_description

pytestmark = [pytest.mark.wine]

HOST = Path(__file__).resolve().parent / "c" / "closed_loop_host.c"
STOP, STEP = 3.0, 1e-3   # 3,000 closed-loop steps: a few seconds of simulated time
BINARIES = {"linux64": ".so", "win64": ".dll"}


def wine_loader():
    """wine64 or wine on PATH, else where Debian's wine64 package puts its loader."""
    for cand in (shutil.which("wine64"), shutil.which("wine"), "/usr/lib/wine/wine64", "/usr/lib/wine/wine"):
        if cand and os.access(cand, os.X_OK):
            return cand
    return None


def _wine_or_skip():
    wine = wine_loader()
    if wine is None:
        reason = ("wine is not installed, so the win64 DLLs cannot be run "
                  "(Debian: apt-get install wine64; its loader lands in /usr/lib/wine/wine64)")
        if os.environ.get("CI") or os.environ.get("ASPIFMU_REQUIRE_WINE"):
            pytest.fail(reason)
        pytest.skip(reason)
    return wine


def _arguments(fmus, platform, unpacked, to_path=str):
    """The host's command line: libraries, GUIDs, stop, step, value references."""
    ctrl = read_model_description(str(fmus["AspiController"]))
    plant = read_model_description(str(fmus["AspiActuator"]))
    vr = {(m, v.name): v.valueReference for m, md in (("c", ctrl), ("p", plant)) for v in md.modelVariables}
    libs = {}
    for model_id in ("AspiController", "AspiActuator"):
        path = unpacked / platform / f"{model_id}{BINARIES[platform]}"
        path.parent.mkdir(exist_ok=True)
        with zipfile.ZipFile(fmus[model_id]) as zf:
            path.write_bytes(zf.read(f"binaries/{platform}/{path.name}"))
        libs[model_id] = to_path(path)
    refs = [vr["c", "x"], vr["c", "xd"], vr["c", "dxd"], vr["c", "v"], vr["c", "e"], vr["c", "mode"],
            vr["p", "v"], vr["p", "x"], vr["p", "x0"]]
    return ([libs["AspiController"], ctrl.guid, libs["AspiActuator"], plant.guid, repr(STOP), repr(STEP)]
            + [str(r) for r in refs])


def _table(stdout):
    rows = [line for line in stdout.splitlines() if line.strip()]
    return np.array([[float(x) for x in row.split(",")] for row in rows])


def _windows_path(path: Path) -> str:
    return "Z:" + str(path).replace("/", "\\")  # wine maps / to drive Z:


def test_win64_dlls_reproduce_the_linux64_closed_loop(all_fmus, tmp_path):
    wine = _wine_or_skip()
    include = [fmubuild.fmi_include_dir(), LOOP_SOURCE.parent]
    native_exe = tmp_path / "closed_loop_host"
    native_compiler().executable([HOST, LOOP_SOURCE], include, native_exe, "the native test host", ["-ldl", "-lm"])
    windows_exe = tmp_path / "closed_loop_host.exe"
    zig_compiler("x86_64-windows-gnu").executable([HOST, LOOP_SOURCE], include, windows_exe, "the Windows test host")

    native = subprocess.run([str(native_exe)] + _arguments(all_fmus, "linux64", tmp_path),
                            capture_output=True, text=True, timeout=300)
    assert native.returncode == 0, native.stderr
    env = {**os.environ, "WINEDEBUG": "-all", "WINEDLLOVERRIDES": "mscoree=;mshtml="}
    windows = subprocess.run([wine, str(windows_exe)] + _arguments(all_fmus, "win64", tmp_path, _windows_path),
                             capture_output=True, text=True, timeout=900, env=env)
    assert windows.returncode == 0, windows.stderr[-2000:]

    ref, got = _table(native.stdout), _table(windows.stdout)
    assert ref.shape == (round(STOP / STEP), 4)
    assert got.shape == ref.shape
    assert np.all(np.isfinite(ref))
    # the loop did something: the error shrinks from its start and v moves
    assert abs(ref[-1, 3]) < 0.5 * abs(ref[0, 3]) and np.ptp(ref[:, 2]) > 0.1
    deviation = np.max(np.abs(got - ref))
    print(f"max |win64 under wine - linux64| over {len(ref)} steps of t, x, v, e: {deviation:.3g}")
    assert deviation <= 1e-12
