"""What an FMU says about the package it comes from: the version, the copyright and license,
and the sections of the model document it implements.

Each is read from the one file that holds it (``python/aspifmu/_version.py``, ``LICENSE``,
``docs/model.md``): in a checkout next to the package, in an installed package from the copies
setup.py ships as ``aspifmu/_data/``. This module is loaded without the aspifmu package
(build.py), so it reads the version file instead of importing it.
"""
from __future__ import annotations

import html
import re
from pathlib import Path

__all__ = ["LICENSE_ID", "copyright_notice", "license_text", "model_doc_path",
           "model_sections_html", "package_version", "repo_file"]

#: SPDX identifier of LICENSE (the same as pyproject's ``license``; a test holds them equal)
LICENSE_ID = "BSD-2-Clause"

_PACKAGE = Path(__file__).resolve().parent.parent  # python/aspifmu, or site-packages/aspifmu
_SECTION = re.compile(r"^## (?:(\d+)\. )?(.*)$", re.M)
_SECTION_SIGN = re.compile(r"§(\d+(?:\.\d+)*)")


def repo_file(name: str) -> Path:
    """The repository file `name` (e.g. ``"LICENSE"``, ``"docs/model.md"``).

    Raises
    ------
    RuntimeError
        When neither the checkout nor the installed package data holds it.
    """
    candidates = [_PACKAGE.parent.parent / name, _PACKAGE / "_data" / name]
    for cand in candidates:
        if cand.is_file():
            return cand
    raise RuntimeError(f"cannot find {name} (tried {', '.join(map(str, candidates))}); "
                       "build from a complete checkout or a complete installation")


def package_version() -> str:
    """The package version, from ``aspifmu/_version.py``."""
    text = (_PACKAGE / "_version.py").read_text(encoding="utf-8")
    return re.search(r'^__version__ = "([^"]+)"', text, re.M).group(1)


def license_text() -> str:
    return repo_file("LICENSE").read_text(encoding="utf-8")


def copyright_notice() -> str:
    """The copyright line of LICENSE."""
    return next(line.strip() for line in license_text().splitlines()
                if line.startswith("Copyright"))


def model_doc_path() -> Path:
    return repo_file("docs/model.md")


def model_sections_html(numbers: list[str]) -> str:
    """The sections `numbers` of docs/model.md (with its unnumbered introduction to the
    conventions) as HTML, headings one level down, each with the id ``model-N``. A section
    sign ``§N`` becomes ``docs/model.md §N``, linked when that section is on the page."""
    import markdown

    text = model_doc_path().read_text(encoding="utf-8")
    heads = list(_SECTION.finditer(text))
    wanted = set(numbers)
    chosen = []
    for i, m in enumerate(heads):
        end = heads[i + 1].start() if i + 1 < len(heads) else len(text)
        if m.group(1) is None or m.group(1) in wanted:
            chosen.append(text[m.start():end])
    missing = wanted - {m.group(1) for m in heads}
    if missing:
        raise RuntimeError(f"docs/model.md has no section {', '.join(sorted(missing))}")
    body = re.sub(r"^(#{2,5}) ", r"#\1 ", "".join(chosen), flags=re.M)
    out = markdown.markdown(body, extensions=["tables"], output_format="html")
    out = re.sub(r"<h(\d)>(\d+(?:\.\d+)*)\.? ",
                 lambda m: f'<h{m.group(1)} id="model-{m.group(2)}">{m.group(2)} ', out)
    on_page = set(re.findall(r'id="model-([\d.]+)"', out))

    def cite(m):
        n = m.group(1)
        label = f"docs/model.md §{n}"
        top = n.split(".")[0]
        if n in on_page or top in on_page:
            return f'<a href="#model-{n if n in on_page else top}">{html.escape(label)}</a>'
        return label
    return _SECTION_SIGN.sub(cite, out)
