"""A folder of the project's FMUs that the commands build into and reuse
(``aspifmu simulate/ssp/reproduce --fmu-dir DIR``): `project_fmus`.

The folder is a cache, and the cache is never allowed to destroy anything: an FMU there is

* reused as it is when its stamp (`aspifmu.fmubuild.archive`) says it is what fmu_src/
  builds now for the platforms it was built for (``python build.py --platforms all``
  FMUs stay linux64 + win64 + darwin64);
* rebuilt, for the same platforms, when this package built it there from fmu_src/ and the
  sources have changed since;
* never replaced otherwise: an FMU without a stamp, one changed since it was built, one of
  ``aspifmu build --params`` (an actuator of its own) or one of an older aspifmu built from
  other sources is refused (`NotProjectFmus`), since the command would not run the FMU it
  was given.

A missing FMU is built into the folder only when every FMU there is the project's (or
there is none).
"""
from __future__ import annotations

import os
from pathlib import Path

from .archive import read_stamp
from .builder import build_fmu, built_here, current_digest
from .sources import fmu_src_dir, model_ids

__all__ = ["NotProjectFmus", "project_fmus"]


class NotProjectFmus(RuntimeError):
    """An FMU in the folder that is not the project's build and is left as it is; ``path``
    names it."""

    def __init__(self, path: Path, why: str):
        super().__init__(f"{path} {why}; it is left as it is")
        self.path = path


def _state(folder: Path, model_id: str, src: Path, fmi_version: int):
    """("missing" | "current" | "stale" | "foreign", platforms or reason)."""
    path = folder / f"{model_id}.fmu"
    if not path.exists():
        return "missing", None
    stamp = read_stamp(folder, model_id)
    if stamp is None:
        return "foreign", "was not built there by aspifmu (it has no build stamp)"
    if not built_here(path, stamp):
        return "foreign", "has changed since aspifmu built it"
    if stamp.recipe not in (None, "fmu_src"):
        return "foreign", ("was built by 'aspifmu build --params' (an actuator of its own), "
                           "not from the project's sources")
    if stamp.fmi_version not in (None, fmi_version):
        return "foreign", (f"is an FMI {stamp.fmi_version}.0 FMU, not the FMI {fmi_version}.0 "
                           "one asked for")
    platforms = stamp.platforms if stamp.platforms is not None else ("native",)
    if stamp.digest == current_digest(model_id, platforms, fmi_version, src):
        return "current", platforms
    if stamp.recipe is None:  # an old stamp: its platforms are not known, nor its sources
        return "foreign", "was built by an older aspifmu from other sources"
    return "stale", platforms


def project_fmus(fmu_dir: "str | os.PathLike", ids: "list[str] | None" = None,
                 rebuild: bool = False, fmi_version: int = 2) -> dict[str, Path]:
    """The project's FMI `fmi_version` FMUs ``<fmu_dir>/<Id>.fmu`` of `ids` (default every
    model), reused, rebuilt or built as the module docstring says; `rebuild` rebuilds those
    this package built there. Returns {model id: path}.

    Raises
    ------
    NotProjectFmus
        When one of them is there and is not the project's build (nothing is written).
    """
    src = fmu_src_dir()
    ids = model_ids(src) if ids is None else list(ids)
    folder = Path(fmu_dir)
    states = {m: _state(folder, m, src, fmi_version) for m in ids}
    for m, (state, why) in states.items():
        if state == "foreign":
            raise NotProjectFmus(folder / f"{m}.fmu", why)
    present = {tuple(p) for state, p in states.values() if state != "missing"}
    fresh = sorted(present)[0] if len(present) == 1 else ("native",)
    out = {}
    for m, (state, platforms) in states.items():
        if state == "current" and not rebuild:
            out[m] = folder / f"{m}.fmu"
        else:
            out[m] = build_fmu(m, folder, force=True, src=src,
                               platforms=list(platforms or fresh), fmi_version=fmi_version)
    return out
