"""The FMUs of a sweep: their identity, and their delivery to the Dask workers.

The client reads each FMU file once; ``FmuPlugin`` (a Dask WorkerPlugin) carries the bytes
to every worker -- also to workers that join or are restarted later -- which writes them
into its own local directory. Workers therefore need no shared disk and receive each FMU
once, not once per run.
"""

from __future__ import annotations

import hashlib
import os
import tempfile
from typing import Dict

from distributed import WorkerPlugin

__all__ = ["FmuPlugin", "identities", "PLUGIN_NAME", "worker_fmus"]

PLUGIN_NAME = "aspifmu-sweep-fmus"
IDENTIFIERS = ("AspiActuator", "AspiController")


def identities(fmus: Dict[str, str]) -> Dict[str, Dict[str, str]]:
    """{model id: {"guid", "version", "sha256"}} of the FMU files (part of every run id)."""
    from fmpy import read_model_description

    out = {}
    for ident in IDENTIFIERS:
        if ident not in fmus:
            raise ValueError(f"no {ident} FMU given (build them with aspifmu.fmubuild.build_fmus)")
        path = os.fspath(fmus[ident])
        try:
            md = read_model_description(path)
        except Exception as exc:
            raise ValueError(f"{path}: not a readable FMU ({type(exc).__name__}: {exc})") from None
        with open(path, "rb") as fh:
            digest = hashlib.sha256(fh.read()).hexdigest()
        out[ident] = {"guid": md.guid, "version": md.version or "", "sha256": digest}
    return out


class FmuPlugin(WorkerPlugin):
    """Holds the FMUs' bytes; on each worker writes them once to its local directory and
    extracts them there."""

    name = PLUGIN_NAME

    def __init__(self, fmus: Dict[str, str]):
        self.blobs = {}
        for ident in IDENTIFIERS:
            with open(fmus[ident], "rb") as fh:
                self.blobs[ident] = fh.read()
        self.paths: Dict[str, str] = {}

    def setup(self, worker):
        root = getattr(worker, "local_directory", None) or tempfile.gettempdir()
        folder = tempfile.mkdtemp(prefix="aspifmu-fmus-", dir=root)
        for ident, blob in self.blobs.items():
            path = os.path.join(folder, f"{ident}.fmu")
            with open(path, "wb") as fh:
                fh.write(blob)
            self.paths[ident] = path
        # prepare the worker once, not in its first run: the master a run calls imported,
        # each FMU read, extracted and loaded (aspifmu.cosim.fmu.extracted); the task module
        # itself arrives with the first task
        try:
            from .. import cosim, reference  # noqa: F401
            from ..cosim.fmu import extracted

            for path in self.paths.values():
                extracted(path)
        except Exception:  # a bad FMU is reported by the runs, each in its row
            pass


def worker_fmus() -> Dict[str, str]:
    """On a worker: {model id: local path} of the FMUs the plugin delivered."""
    from distributed import get_worker

    plugin = get_worker().plugins.get(PLUGIN_NAME)
    if plugin is None or not plugin.paths:
        raise RuntimeError("this Dask worker has no sweep FMUs (FmuPlugin not registered)")
    return plugin.paths
