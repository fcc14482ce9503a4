"""Helpers for driving the project's FMUs through fmpy's low-level FMI 2.0 API in tests.

* ``Slave``: an extracted FMU, instantiated with a logger that records every message,
  with name-based get/set and ``status(...)`` that returns the status of a raw fmi2 call
  instead of raising.
* ``run_child(code, fmus)``: runs a snippet in a fresh Python process (so that a crash
  of the FMU - segfault, abort - fails the calling test instead of killing pytest). The
  snippet sees ``H`` (this module) and ``FMUS`` (model id -> .fmu path) and fails by
  raising; the child must print nothing special, the runner checks the exit code.

Used by tests/test_fmu_actuator.py and available to the other FMU tests."""
from __future__ import annotations

import ctypes
import json
import os
import shutil
import signal
import subprocess
import sys
import sysconfig
import tempfile
import textwrap
import zipfile
from pathlib import Path

from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (FMU2Slave, fmi2CallbackAllocateMemoryTYPE, fmi2CallbackFreeMemoryTYPE,
                       fmi2CallbackFunctions, fmi2CallbackLoggerTYPE)

HERE = Path(__file__).resolve().parent
STATUS = ["OK", "Warning", "Discard", "Error", "Fatal", "Pending"]
fmi2OK, fmi2Warning, fmi2Discard, fmi2Error = 0, 1, 2, 3


def fnv1a(data: bytes) -> int:
    """FNV-1a 64, the checksum of the glue's serialized FMU states (for crafting blobs)."""
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def make_callbacks(messages: list) -> fmi2CallbackFunctions:
    """fmi2CallbackFunctions whose logger appends (status, category, message) to messages."""

    def log(env, instance, status, category, message):
        text = message.decode("utf-8", "replace").replace("%%", "%") if message else ""
        messages.append((status, category.decode() if category else "", text))

    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(log)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    return cb


class Slave:
    """One instance of an FMU (path to the .fmu or to an extracted folder)."""

    def __init__(self, fmu, name="inst", logging_on=False, unzipdir=None, instantiate=True):
        fmu = str(fmu)
        if unzipdir is None:
            unzipdir = fmu if os.path.isdir(fmu) else extract(fmu)
        self.unzipdir = unzipdir
        self.md = read_model_description(unzipdir)
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.messages: list = []
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=unzipdir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.callbacks = make_callbacks(self.messages)
        if instantiate:
            self.fmu.instantiate(callbacks=self.callbacks, loggingOn=logging_on)

    @property
    def c(self):
        return self.fmu.component

    # ---- name-based access
    def vr(self, name):
        return self.vars[name].valueReference

    def set(self, **values):
        for name, value in values.items():
            v = self.vars[name]
            if v.type == "Real":
                self.fmu.setReal([v.valueReference], [float(value)])
            elif v.type == "Integer":
                self.fmu.setInteger([v.valueReference], [int(value)])
            else:
                self.fmu.setBoolean([v.valueReference], [bool(value)])

    def get(self, name):
        v = self.vars[name]
        if v.type == "Real":
            return self.fmu.getReal([v.valueReference])[0]
        if v.type == "Integer":
            return self.fmu.getInteger([v.valueReference])[0]
        return bool(self.fmu.getBoolean([v.valueReference])[0])

    def init(self, start_time=0.0, **start_values):
        self.set(**start_values)
        self.fmu.setupExperiment(startTime=start_time)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        return self

    # ---- raw calls
    def status(self, fname, *args):
        """Status of self.fmu.<fname>(*args) (an fmi2 function), without raising."""
        try:
            res = getattr(self.fmu, fname)(*args)
        except FMICallException as exc:
            return exc.status
        return res if isinstance(res, int) else fmi2OK

    def errors(self):
        return [m for s, _c, m in self.messages if s == fmi2Error]

    def last_error(self):
        errs = self.errors()
        return errs[-1] if errs else ""

    def free(self):
        self.fmu.freeInstance()


def run_child(code: str, fmus: dict | None = None, timeout: float = 120.0) -> str:
    """Runs code in a fresh Python process; returns its stdout. Raises AssertionError
    (with the child's output) when it exits non-zero or is killed by a signal."""
    prelude = textwrap.dedent(f"""
        import json, sys
        sys.path.insert(0, {str(HERE)!r})
        import fmu_harness as H
        FMUS = json.loads(sys.argv[1])
    """)
    script = prelude + textwrap.dedent(code)
    args = json.dumps({k: str(v) for k, v in (fmus or {}).items()})
    with tempfile.TemporaryDirectory(prefix="fmu-child-") as tmp:
        proc = subprocess.run([sys.executable, "-c", script, args], capture_output=True, text=True,
                              timeout=timeout, cwd=tmp)
    if proc.returncode != 0:
        how = f"exit code {proc.returncode}"
        if proc.returncode < 0:
            try:
                how = f"killed by {signal.Signals(-proc.returncode).name} (crash)"
            except ValueError:
                how = f"killed by signal {-proc.returncode} (crash)"
        raise AssertionError(f"child process failed: {how}\n--- stdout\n{proc.stdout}\n--- stderr\n{proc.stderr}")
    return proc.stdout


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
