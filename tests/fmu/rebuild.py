"""An FMU rebuilt from its own sources/, and the check that the rebuilt binary computes what
the shipped one does.

``rebuild_from_sources(fmu, out_dir)`` runs ``fmpy compile`` on a copy of the FMU without its
binaries; ``same_outputs(original, rebuilt)`` drives both the same way and says whether
every output agrees bit for bit. Run it with ``host.run_in_child("rebuild.same_outputs",
...)``: a broken rebuild may crash, and must fail the calling test instead of pytest.
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from pathlib import Path

import numpy as np
from host import Host

__all__ = ["rebuild_from_sources", "same_outputs"]


def rebuild_from_sources(fmu, out_dir) -> Path:
    """`fmpy compile` on a copy of `fmu` without its binaries/, so that the binary it then
    holds can only come from its sources/. Returns the rebuilt FMU's path.

    fmpy compile runs `cmake` from PATH; the test extra installs the cmake wheel into this
    interpreter's scripts folder, which is not on PATH in an unactivated virtual env. Not a
    skip: without cmake the FMU's claim to rebuild from sources would go unchecked."""
    fmu = Path(fmu)
    path = os.pathsep.join([sysconfig.get_path("scripts"), os.environ.get("PATH", "")])
    assert shutil.which("cmake", path=path), \
        "cmake not found: `pip install cmake` (part of the test extra, .[test])"
    rebuilt = Path(out_dir) / fmu.name
    with zipfile.ZipFile(fmu) as src, zipfile.ZipFile(rebuilt, "w") as dst:
        for item in src.infolist():
            if not item.filename.startswith("binaries/"):
                dst.writestr(item, src.read(item))
    proc = subprocess.run([sys.executable, "-m", "fmpy", "compile", str(rebuilt)], cwd=out_dir,
                          capture_output=True, text=True, env=dict(os.environ, PATH=path))
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with zipfile.ZipFile(rebuilt) as zf:
        assert f"binaries/linux64/{fmu.stem}.so" in zf.namelist()
    return rebuilt


def _drive_actuator(path):
    """Every output of the actuator with its sensor on, over a reversing input and steps of
    seven sizes."""
    s = Host(path).init(v=0.5, x0=0.2, noiseStd=0.01, sensorResolution=0.001, seed=3)
    k = np.arange(2000)
    v = 5.0 * np.sin(2 * np.pi * k / 53.0) * np.cos(2 * np.pi * k / 700.0)
    out, t = [], 0.0
    for i in range(len(v)):
        h = 1e-4 * (1 + i % 7)
        s.fmu.setReal([0], [v[i]])
        s.fmu.doStep(t, h)
        t += h
        out.append(s.fmu.getReal([10, 11]))
    s.free()
    return np.array(out)


def _drive_controller(path):
    """The controller's outputs with some plant-like feedback, steps of seven sizes."""
    s = Host(path).init(x=1.8)
    names = ["v", "ud", "e", "z1", "zetaHat", "aHat", "DHat", "inverseResidual"]
    vr = [s.vr(n) for n in names]
    out, t, x = [], 0.0, 1.8
    for i in range(3000):
        h = 1e-4 * (1 + i % 7)
        s.fmu.setReal([s.vr("x"), s.vr("xd"), s.vr("dxd")], [x, 5 * np.sin(t), 5 * np.cos(t)])
        s.fmu.doStep(t, h)
        t += h
        o = s.fmu.getReal(vr)
        x += 0.1 * (0.8 * o[1] + 0.5 - x)
        out.append(o)
    s.free()
    return np.array(out)


_DRIVES = {"AspiActuator": _drive_actuator, "AspiController": _drive_controller}


def same_outputs(original, rebuilt):
    """{"equal": whether both FMUs' outputs agree bit for bit, "max_difference"} over the
    drive of their model (the two files have the same model identifier)."""
    drive = _DRIVES[Path(original).stem]
    a, b = drive(original), drive(rebuilt)
    return {"equal": bool(np.array_equal(a, b)), "max_difference": float(np.max(np.abs(a - b)))}
