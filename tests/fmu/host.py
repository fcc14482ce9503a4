"""The test host for the project's FMUs, on the co-simulation master's own FMU adapter.

``Host(fmu)`` is one instance created by ``aspifmu.cosim.fmu.Instance`` (the adapter the
master uses: extraction, instantiation, logger, freeing), with fmpy's wrappers of the whole
fmi2 API bound to it as ``.fmu``, name-based get/set, ``enter()`` and ``init()`` (start values,
setup, into and out of initialisation mode), ``status()``
returning the status of a raw fmi2 call instead of raising, and ``messages`` as
(status, category, text) tuples parsed from the adapter's log.

``run_in_child(function, *args)`` runs a named function of ``tests/fmu/scenarios.py`` (or,
named ``module.function``, of another module of ``tests/fmu/``) in a fresh Python process, so
that a crash of an FMU (segfault, abort) fails the calling test instead of killing pytest.
"""
from __future__ import annotations

import ctypes
import json
import os
import re
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

from aspifmu.cosim.fmu import STATUS, ExtractedFMU, Instance
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

__all__ = ["Host", "run_in_child", "fnv1a", "reseal", "fmi2OK", "fmi2Warning", "fmi2Discard",
           "fmi2Error", "LAST_SUCCESSFUL_TIME", "DO_STEP_STATUS", "TERMINATED"]

HERE = Path(__file__).resolve().parent
fmi2OK, fmi2Warning, fmi2Discard, fmi2Error = 0, 1, 2, 3
DO_STEP_STATUS, LAST_SUCCESSFUL_TIME, TERMINATED = 0, 2, 3  # fmi2StatusKind

_EXTRACTED: dict = {}
_UNZIP_ROOT = tempfile.mkdtemp(prefix="aspifmu-test-host-")
_LOG_LINE = re.compile(r"\[(\w+)\] (?:(\w+): )?(.*)", re.S)


def fnv1a(data: bytes) -> int:
    """FNV-1a 64, the checksum of the glue's serialized FMU states (for crafting blobs)."""
    h = 0xcbf29ce484222325
    for b in data:
        h = ((h ^ b) * 0x100000001b3) & 0xFFFFFFFFFFFFFFFF
    return h


def reseal(blob) -> bytes:
    """The blob with its trailing checksum recomputed (an edit that passes the checksum)."""
    b = bytearray(blob)
    b[-8:] = fnv1a(bytes(b[:-8])).to_bytes(8, "little")
    return bytes(b)


def extracted(fmu) -> ExtractedFMU:
    """The FMU file read and extracted once per process."""
    key = os.path.abspath(os.fspath(fmu))
    if key not in _EXTRACTED:
        _EXTRACTED[key] = ExtractedFMU(key, _UNZIP_ROOT)
    return _EXTRACTED[key]


class Host:
    """One instance of an FMU (path to the .fmu)."""

    live: set = set()  # not yet freed (tests/fmu/conftest.py frees what a test left)

    def __init__(self, fmu, name="inst", debug_logging=False):
        self.model = extracted(fmu)
        self.md = self.model.md
        self.vars = self.model.variables
        self.instance = Instance(name, self.model, debug_logging=debug_logging)
        self.c = self.instance.component
        # fmpy's wrappers of the whole fmi2 API (the adapter has the master's subset only),
        # bound to the instance the adapter created
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.model.unzip_dir,
                             modelIdentifier=self.model.identifier, instanceName=name)
        self.fmu.component = self.c
        Host.live.add(self)

    # ---- the log
    @property
    def messages(self):
        """(status, category, text) of every message the instance logged (the last 200)."""
        out = []
        for line in self.instance.log:
            m = _LOG_LINE.fullmatch(line)
            label, cat, text = m.groups() if m else ("Fatal", "", line)
            out.append((STATUS.index(label) if label in STATUS else -1, cat or "", text))
        return out

    def errors(self):
        return [m for s, _c, m in self.messages if s == fmi2Error]

    def last_error(self):
        errs = self.errors()
        return errs[-1] if errs else ""

    def last_message(self):
        """The last log line object (identity changes with every new message)."""
        return self.instance.log[-1] if self.instance.log else None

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

    def enter(self, start_time=0.0, stop_time=None, **start_values):
        """Start values, fmi2SetupExperiment, enter initialisation mode."""
        self.set(**start_values)
        self.fmu.setupExperiment(startTime=start_time, stopTime=stop_time)
        self.fmu.enterInitializationMode()
        return self

    def init(self, start_time=0.0, stop_time=None, **start_values):
        """Start values, fmi2SetupExperiment, enter and exit initialisation mode."""
        self.enter(start_time, stop_time, **start_values)
        self.fmu.exitInitializationMode()
        return self

    # ---- raw calls
    def status(self, fname, *args):
        """Status of the fmi2 function fname called with (component, *args), or of the
        fmpy method fname(*args) when fname does not start with 'fmi2'; never raises."""
        try:
            if fname.startswith("fmi2"):
                res = getattr(self.fmu, fname)(self.c, *args)
            else:
                res = getattr(self.fmu, fname)(*args)
        except FMICallException as exc:
            return exc.status
        return res if isinstance(res, int) else fmi2OK

    def blob(self):
        """The serialized current state."""
        state = self.fmu.getFMUstate()
        try:
            return self.fmu.serializeFMUstate(state)
        finally:
            self.fmu.freeFMUstate(state)

    def load(self, blob):
        """Status of fmi2DeSerializeFMUstate(blob) and, when accepted, fmi2SetFMUstate."""
        from fmpy.fmi2 import fmi2FMUstate
        st = fmi2FMUstate()
        buf = ctypes.create_string_buffer(bytes(blob), size=max(len(blob), 1))
        status = self.status("fmi2DeSerializeFMUstate", buf, len(blob), ctypes.byref(st))
        if status != fmi2OK:
            assert st.value is None
            return status
        status = self.status("fmi2SetFMUstate", st)
        self.fmu.freeFMUstate(st)
        return status

    def free(self):
        if self in Host.live:
            Host.live.discard(self)
            self.instance.free()
            self.fmu.freeLibrary()


def run_in_child(function: str, *args, timeout: float = 300.0) -> object:
    """Runs ``scenarios.<function>(*args)`` (JSON-able arguments; ``function`` may name its
    module of tests/fmu/ as ``module.function``) in a fresh Python process and returns its
    JSON-able result. Raises AssertionError with the child's output when it fails or is
    killed by a signal."""
    module, _, name = function.rpartition(".")
    code = ("import importlib, json, sys; sys.path.insert(0, sys.argv[1]); "
            "f = getattr(importlib.import_module(sys.argv[2]), sys.argv[3]); "
            "print('\\nRESULT ' + json.dumps(f(*json.loads(sys.argv[4]))))")
    # the child imports what this process imports (e.g. a relative PYTHONPATH of a checkout)
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(os.path.abspath(p) for p in sys.path if p))
    with tempfile.TemporaryDirectory(prefix="fmu-child-") as tmp:
        proc = subprocess.run([sys.executable, "-c", code, str(HERE), module or "scenarios", name,
                               json.dumps(args)],
                              capture_output=True, text=True, timeout=timeout, cwd=tmp, env=env)
    if proc.returncode != 0:
        how = f"exit code {proc.returncode}"
        if proc.returncode < 0:
            try:
                how = f"killed by {signal.Signals(-proc.returncode).name} (crash)"
            except ValueError:
                how = f"killed by signal {-proc.returncode} (crash)"
        raise AssertionError(f"{function} in a child process failed: {how}\n--- stdout\n{proc.stdout}"
                             f"\n--- stderr\n{proc.stderr}")
    return json.loads(proc.stdout.rsplit("\nRESULT ", 1)[1])
