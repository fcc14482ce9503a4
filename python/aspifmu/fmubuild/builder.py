"""Building the FMUs: read the table, compile every platform, write XML, documentation, zip."""
from __future__ import annotations

import os
import shutil
import tempfile
import zipfile
from pathlib import Path

from .archive import build_digest, file_sha256, read_stamp, write_stamp, zip_add
from .compiler import native_compiler
from .dependencies import initial_dependencies
from .description import model_description_xml
from .description3 import build_description_xml, model_description3_xml
from .documentation import LICENSE_FILE, documentation_html
from .metadata import license_text, model_doc_path, repo_file
from .platforms import Platform, resolve_platforms
from .sources import c_sources, fmu_src_dir, include_dirs, model_ids, source_files
from .table import build_table_reader, read_model

__all__ = ["build_fmu", "build_fmus", "built_here", "current_digest", "platform_spec",
           "version_folders"]


def version_folders(out: str | os.PathLike, fmi_version: str | int) -> dict[int, Path]:
    """FMI version -> output folder of a ``--fmi-version`` choice: ``2`` or ``3`` is
    ``out`` itself, ``both`` is ``out/fmi2`` and ``out/fmi3``."""
    if str(fmi_version) == "both":
        return {2: Path(out) / "fmi2", 3: Path(out) / "fmi3"}
    return {int(fmi_version): Path(out)}


def _toolchains(platforms: list[Platform]) -> list[str]:
    lines = [f"table reader: {native_compiler().identity()}"]
    for p in platforms:
        lines += [f"{p.name}: {cc.identity()}" for cc in p.compilers()]
    return lines


def build_fmu(model_id: str, out_dir: str | os.PathLike = "build/fmus", force: bool = False,
              update_sources: bool = False, src: Path | None = None,
              platforms: str | list[str] = "native", fmi_version: int = 2,
              recipe: str = "fmu_src") -> Path:
    """Builds one FMU (see `build_fmus`); writes only into `out_dir` unless `update_sources`.
    `recipe` goes into the stamp (`aspifmu.fmubuild.archive`): ``"fmu_src"`` when `src` is
    the project's sources as they are, ``"params"`` for ``aspifmu build --params``.

    Returns
    -------
    Path
        ``<out_dir>/<model_id>.fmu``.

    Raises
    ------
    RuntimeError
        When ``<out_dir>/<model_id>.fmu`` exists and this package did not write it (no
        stamp, or the file changed since): it is never replaced.
    """
    src = fmu_src_dir() if src is None else Path(src)
    model_dir = src / model_id
    if not (model_dir / "model.c").is_file():
        raise RuntimeError(f"no model {model_id!r}: {model_dir / 'model.c'} does not exist "
                           f"(models: {', '.join(model_ids(src)) or 'none'})")
    if fmi_version not in (2, 3):
        raise ValueError(f"fmi_version = {fmi_version!r}: use 2 or 3")
    targets = resolve_platforms(platforms, fmi_version)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    fmu_path = out_dir / f"{model_id}.fmu"
    stamp = read_stamp(out_dir, model_id)
    if fmu_path.exists() and not built_here(fmu_path, stamp):
        raise RuntimeError(f"{fmu_path} was not built there by aspifmu (or has changed "
                           "since); it is not replaced: move it away or build into another "
                           "folder")
    files = source_files(src, model_id, fmi_version)
    fragment_path = model_dir / "documentation.html"
    digest = _digest(model_id, src, files, targets, fmi_version)
    if not (force or update_sources) and fmu_path.is_file() and stamp is not None \
            and stamp.digest == digest:
        return fmu_path

    with tempfile.TemporaryDirectory(prefix=f"aspifmu-{model_id}-") as tmp:
        tmp = Path(tmp)
        reader = build_table_reader(src, model_id, tmp)
        info = read_model(reader)
        if info.identifier != model_id:
            raise RuntimeError(f"fmu_src/{model_id}/model.c declares modelIdentifier {info.identifier!r}; "
                               f"it must equal its folder name {model_id!r}")
        compiled = c_sources(src, model_id, fmi_version)
        described = _descriptions(src, info, initial_dependencies(reader, info))
        xml, extra_sources = described[fmi_version]
        fragment = fragment_path.read_text(encoding="utf-8") if fragment_path.is_file() else ""
        doc = documentation_html(info, fragment)
        if update_sources:  # both versions' copies: a change to the table reaches both
            for version, (text, extra) in described.items():
                committed = model_dir / "fmi3" if version == 3 else model_dir
                committed.mkdir(exist_ok=True)
                for name, content in {"modelDescription.xml": text, **extra}.items():
                    _write_committed_description(committed / name, content)
        binaries = {}
        for target in targets:
            lib = tmp / target.name / f"{model_id}{target.suffix}"
            lib.parent.mkdir()
            target.build(compiled, include_dirs(src, model_id, fmi_version), lib,
                         f"{model_id} (FMI {fmi_version}.0) for {target.name}")
            binaries[f"binaries/{target.name}/{lib.name}"] = lib
        tmp_fmu = tmp / f"{model_id}.fmu"
        with zipfile.ZipFile(tmp_fmu, "w") as zf:
            zip_add(zf, "modelDescription.xml", xml.encode("utf-8"))
            for name, lib in binaries.items():
                zip_add(zf, name, lib.read_bytes(), 0o755)
            for p in files:
                zip_add(zf, f"sources/{p.name}", p.read_bytes())
            for name, text in extra_sources.items():
                zip_add(zf, f"sources/{name}", text.encode("utf-8"))
            zip_add(zf, "documentation/index.html", doc.encode("utf-8"))
            zip_add(zf, LICENSE_FILE, license_text().encode("utf-8"))
        shutil.move(str(tmp_fmu), str(fmu_path))
    write_stamp(out_dir, model_id, digest, recipe, [platform_spec(t) for t in targets],
                fmu_path, fmi_version)
    return fmu_path


def _descriptions(src: Path, info, dependencies) -> dict:
    """FMI version -> (modelDescription.xml, {other file of sources/: text}) of the table."""
    model_id = info.identifier
    fmi2 = model_description_xml(info, [p.name for p in source_files(src, model_id, 2)], dependencies)
    fmi3 = model_description3_xml(info, dependencies)
    build3 = build_description_xml(model_id, [p.name for p in c_sources(src, model_id, 3)])
    return {2: (fmi2, {}), 3: (fmi3, {"buildDescription.xml": build3})}


def _digest(model_id, src, files, targets, fmi_version):
    package_files = [repo_file("LICENSE"), model_doc_path(),
                     Path(__file__).resolve().parent.parent / "_version.py"]
    return build_digest(model_id, files, [src / model_id / "documentation.html"] + package_files,
                        [f"FMI {fmi_version}.0"] + _toolchains(targets))


def platform_spec(target: Platform) -> str:
    """The name `resolve_platforms` reads back as ``target``."""
    return "native" if target.native else target.name


def built_here(fmu_path: Path, stamp) -> bool:
    """Whether the FMU at `fmu_path` is the one a build of this package wrote beside
    `stamp` (a stamp of aspifmu 0.2, without the FMU's hash, counts as such)."""
    if stamp is None or not fmu_path.is_file():
        return False
    return stamp.sha256 is None or stamp.sha256 == file_sha256(fmu_path)


def current_digest(model_id: str, platforms, fmi_version: int = 2, src: Path | None = None) -> str:
    """The digest a build of `model_id` from `src` (default fmu_src) for `platforms`
    and FMI `fmi_version` would stamp now."""
    src = fmu_src_dir() if src is None else Path(src)
    return _digest(model_id, src, source_files(src, model_id, fmi_version),
                   resolve_platforms(list(platforms), fmi_version), fmi_version)


def _write_committed_description(path: Path, xml: str) -> None:
    """Makes ``fmu_src/<Id>/modelDescription.xml`` equal to the generated XML (the
    developer's ``python build.py --update-sources``)."""
    if not path.is_file() or path.read_text(encoding="utf-8") != xml:
        path.write_text(xml, encoding="utf-8")


def build_fmus(out_dir: str | os.PathLike = "build/fmus", ids: list[str] | None = None, force: bool = False,
               update_sources: bool = False, platforms: str | list[str] = "native",
               fmi_version: int = 2) -> dict[str, Path]:
    """Builds the FMUs ``<out_dir>/<Id>.fmu`` of every model in ``fmu_src`` (or of ``ids``).

    Parameters
    ----------
    out_dir : path
        Output folder, created if needed.
    ids : list of str, optional
        Model identifiers; default every ``fmu_src/<Id>/model.c``.
    force : bool
        Rebuild even FMUs whose inputs did not change.
    update_sources : bool
        Also write the generated ``modelDescription.xml`` to ``fmu_src/<Id>/``, and the FMI 3.0
        one and ``buildDescription.xml`` to ``fmu_src/<Id>/fmi3/``, whatever `fmi_version`
        (a developer action: ``python build.py --update-sources``). By default nothing
        outside `out_dir` is written.
    platforms : str or list of str
        ``"native"`` (the host's platform with ``$CC``, default), ``"all"`` (linux64,
        win64 and darwin64 with the Zig toolchain), or platform names
        (`aspifmu.fmubuild.platforms.PLATFORMS`), as a list or separated by commas.
    fmi_version : int
        2 (default) or 3: FMI 2.0 or FMI 3.0 co-simulation FMUs of the same sources
        (FMI 3.0: binaries for x86_64-linux, x86_64-windows, x86_64-darwin and
        aarch64-darwin with ``"all"``; its committed description is
        ``fmu_src/<Id>/fmi3/modelDescription.xml``).

    Returns
    -------
    dict
        Model identifier -> path of its ``.fmu``.

    Raises
    ------
    RuntimeError
        With the compiler's output when compilation fails, or for an unknown model.
    ValueError
        For an unknown platform name.
    """
    src = fmu_src_dir()
    ids = model_ids(src) if ids is None else list(ids)
    if not ids:
        raise RuntimeError(f"no models found in {src} (expected {src}/<Id>/model.c)")
    return {i: build_fmu(i, out_dir, force=force, update_sources=update_sources, src=src, platforms=platforms,
                         fmi_version=fmi_version)
            for i in ids}
