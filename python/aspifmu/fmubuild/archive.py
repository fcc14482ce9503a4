"""Writing the FMU archive, and the stamp that lets an unchanged FMU be skipped.

The stamp ``<out_dir>/.<Id>.stamp`` is what a build writes beside ``<Id>.fmu``: line 1
the digest of its inputs (`build_digest`), line 2 a JSON object with the ``recipe``
(``"fmu_src"``: the project's sources as they are; ``"params"``: ``aspifmu build
--params``), the ``platforms`` it was built for (as `resolve_platforms` reads them), its
``fmi_version`` and the ``sha256`` of the FMU it wrote, so that an FMU replaced by someone
else is told from the one the build wrote. Stamps of aspifmu 0.2 and before hold line 1
only.
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import zipfile
from pathlib import Path

from .sources import FMI_VERSIONS, fmi_include_dir

__all__ = ["Stamp", "build_digest", "file_sha256", "read_stamp", "stamp_path", "write_stamp",
           "zip_add"]

_ZIP_DATE = (1980, 1, 1, 0, 0, 0)  # fixed timestamps: identical inputs give identical FMUs


def zip_add(zf: zipfile.ZipFile, name: str, data: bytes, mode: int = 0o644) -> None:
    """Adds ``data`` as ``name`` with a fixed date and Unix permissions ``mode``."""
    zi = zipfile.ZipInfo(name, date_time=_ZIP_DATE)
    zi.compress_type = zipfile.ZIP_DEFLATED
    zi.external_attr = (0o100000 | mode) << 16
    zf.writestr(zi, data)


def _build_code() -> list[Path]:
    """The files of this package: a change to the build itself rebuilds every FMU."""
    here = Path(__file__).resolve().parent
    return sorted(p for p in here.iterdir() if p.is_file() and p.suffix in (".py", ".html", ".c"))


def build_digest(model_id: str, files: list[Path], extra: list[Path], toolchains: list[str]) -> str:
    """SHA-256 over everything an FMU is built from: the build code (flags included),
    the ``toolchains`` (platforms and compiler versions), the FMI headers, the source
    ``files`` and ``extra`` inputs (missing files count as such)."""
    h = hashlib.sha256()
    h.update("\n".join(toolchains).encode())
    h.update(model_id.encode())
    headers = [p for v in FMI_VERSIONS for p in sorted(fmi_include_dir(v).glob("*.h"))]
    for p in _build_code() + headers + files + extra:
        h.update(p.name.encode() + b"\0")
        h.update(p.read_bytes() if p.is_file() else b"<missing>")
        h.update(b"\0")
    return h.hexdigest()


@dataclasses.dataclass(frozen=True)
class Stamp:
    """What a build recorded of one FMU (module docstring); recipe, platforms, sha256 and
    fmi_version are None in a stamp of aspifmu 0.2 and before."""

    digest: str
    recipe: str | None = None
    platforms: tuple[str, ...] | None = None
    sha256: str | None = None
    fmi_version: int | None = None


def stamp_path(out_dir: Path, model_id: str) -> Path:
    return Path(out_dir) / f".{model_id}.stamp"


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def write_stamp(out_dir: Path, model_id: str, digest: str, recipe: str,
                platforms: list[str], fmu_path: Path, fmi_version: int = 2) -> None:
    meta = {"recipe": recipe, "platforms": list(platforms), "sha256": file_sha256(fmu_path),
            "fmi_version": int(fmi_version)}
    stamp_path(out_dir, model_id).write_text(f"{digest}\n{json.dumps(meta)}\n")


def read_stamp(out_dir: Path, model_id: str) -> Stamp | None:
    """The stamp of ``<out_dir>/<model_id>.fmu``, or None when there is none (or it cannot
    be read as one)."""
    path = stamp_path(out_dir, model_id)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or not lines[0].strip():
        return None
    if len(lines) < 2:
        return Stamp(lines[0].strip())
    try:
        meta = json.loads(lines[1])
        return Stamp(lines[0].strip(), str(meta["recipe"]), tuple(meta["platforms"]),
                     str(meta["sha256"]), int(meta.get("fmi_version", 2)))
    except (ValueError, KeyError, TypeError):
        return None
