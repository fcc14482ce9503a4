"""Writing the FMU archive, and the stamp that lets an unchanged FMU be skipped."""
from __future__ import annotations

import hashlib
import zipfile
from pathlib import Path

from .sources import FMI_VERSIONS, fmi_include_dir

__all__ = ["build_digest", "zip_add"]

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
