"""The repository stands on its own: nothing in it refers to a path outside it, and every
citation of a document under docs/ ("docs/model.md §4", "model.md section 8", a bare "§2"
inside docs/model.md) names a file that exists and a section that one of its headings
numbers. Scanned: README, docs/, code, tests, the FMU sources and the built FMUs'
documentation/index.html.

Rules a new citation must follow: name the document (``docs/<file>.md §N``, also
``§N.M``, ``§§N, M``, ``§N-M`` or ``section N``); a bare ``§N`` is allowed only inside a
docs/*.md file, where it means a section of that file. Sections are the numbers that start a
heading of the file (``## 7. The plant``, ``### 7.1 First-order dynamics``).
"""
from __future__ import annotations

import html
import re
import subprocess
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SCANNED = ("README.md", "CHANGELOG.md", "build.py", "setup.py", "pyproject.toml", "MANIFEST.in",
           ".ci/", "docs/", "python/", "fmu_src/", "tests/", "examples/")
TEXT_SUFFIXES = {".md", ".py", ".pyx", ".pxd", ".c", ".h", ".html", ".xml", ".toml", ".txt",
                 ".in", ".cfg", ".json", ".csv", ".ssp", ".sh", ""}
# Not scanned: generated files, and this file, whose examples of bad references must stay.
SKIPPED = {"python/aspifmu/_core.c", "python/aspifmu/_core.html", "tests/test_references.py"}

# The folder names a clone never has (the team's working notes and the development
# machine's checkout root), spelt in pieces so that this file does not name them itself.
_NOTES, _MACHINE_ROOT = "sha" + "red", "wo" + "rk"
OUTSIDE = [re.compile(p) for p in (_NOTES + "/spec", r"\.\./" + _NOTES,
                                      r"(?<![\w.])/" + _MACHINE_ROOT + "/")]
NUM = r"\d+(?:\.\d+)*"
REFS = (rf"(?:[,:]?[ \t]*\(?(?:§§?[ \t]*|[Ss]ections?[ \t]+)){NUM}"
        rf"(?:[ \t]*(?:-|–|,|and|&|or)[ \t]*§?[ \t]*{NUM})*")
DOC_CITE = re.compile(rf"(?P<doc>[\w./-]*\b[\w-]+\.md)\b(?![.\w(])(?P<refs>(?:{REFS})*)", re.I)
BARE_SECTION_SIGN = re.compile(rf"§§?[ \t]*{NUM}")
BARE_SECTION_WORD = re.compile(r"\b[Ss]ections?[ \t]+\d+\b(?!\.\d)")
HEADING = re.compile(rf"^#{{1,6}}[ \t]+(?:§[ \t]*)?(?P<num>{NUM})[.)]?[ \t]", re.M)
PARENT_PATH = re.compile(r"(?:\.\./)+[^\s\"'`)<>\]]*")


def _repo_files():
    try:
        out = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                             cwd=ROOT, capture_output=True, text=True, check=True).stdout
        names = out.splitlines()
    except (OSError, subprocess.CalledProcessError):  # not a git checkout (e.g. an sdist)
        names = [str(p.relative_to(ROOT)) for p in ROOT.rglob("*") if p.is_file()]
    for name in sorted(set(names)):
        path = ROOT / name
        if (name in SKIPPED or not path.is_file() or "__pycache__" in name
                or not any(name == s or (s.endswith("/") and name.startswith(s)) for s in SCANNED)
                or path.suffix not in TEXT_SUFFIXES):
            continue
        yield name, path.read_text(encoding="utf-8", errors="replace")


def docs_sections():
    """{"docs/<file>.md": set of section numbers} from the headings of every docs/*.md."""
    return {f"docs/{p.name}": {m["num"] for m in HEADING.finditer(p.read_text(encoding="utf-8"))}
            for p in sorted((ROOT / "docs").glob("*.md"))}


def _numbers(refs):
    """Section numbers of a reference list such as '§2-5', ' sections 2 and 4', '§§7.1, 8'."""
    nums = []
    for m in re.finditer(rf"({NUM})(?:[ \t]*(?:-|–)[ \t]*§?[ \t]*({NUM}))?", refs):
        lo, hi = m.group(1), m.group(2)
        if hi and lo.isdigit() and hi.isdigit():
            nums += [str(n) for n in range(int(lo), int(hi) + 1)]
        else:
            nums += [lo] + ([hi] if hi else [])
    return nums


def _resolve_doc(doc, where):
    """The docs/ key a cited document name refers to, or None when no such file exists
    (with exact case: 'MODEL.md' is not 'model.md')."""
    base = Path(where).parent
    for candidate in (Path(doc), base / doc):
        try:
            rel = (ROOT / candidate).resolve().relative_to(ROOT)
        except ValueError:
            continue
        if (ROOT / rel).is_file() and rel.name in {p.name for p in (ROOT / rel).parent.iterdir()}:
            return str(rel.as_posix())
    return None


def reference_problems(where, text, sections, root_depth=None):
    """Every problem of one file's text: a path outside the repository, a citation whose
    file or section does not exist, a bare section sign outside docs/. `where` is the path
    relative to the repository root (for a file inside an FMU: "<fmu>/documentation/...",
    with `root_depth` the number of leading parts that make up the FMU's root)."""
    if where.endswith((".html", ".xml")):
        text = html.unescape(text)
    problems = []

    def line_of(pos):
        return text.count("\n", 0, pos) + 1

    for pattern in OUTSIDE:
        for m in pattern.finditer(text):
            problems.append(f"{where}:{line_of(m.start())}: refers outside the repository: "
                            f"{m.group(0)!r}")
    parts = Path(where).parent.parts
    for m in PARENT_PATH.finditer(text):
        depth = len(parts) - (root_depth or 0)
        if m.group(0).count("../") > depth:
            problems.append(f"{where}:{line_of(m.start())}: path {m.group(0)!r} leaves the "
                            "repository" + (" (the FMU)" if root_depth else ""))
    cited = []
    for m in DOC_CITE.finditer(text):
        doc = m["doc"]
        is_model_doc = doc.rsplit("/", 1)[-1].lower() == "model.md"
        if not (is_model_doc or m["refs"]):
            continue  # another Markdown file named without a section: not a citation
        if (doc.rsplit("/", 1)[-1] == "model.md" and not m["refs"]
                and text[m.start() - 1:m.start()] in "\"'"):
            continue  # a path in code, e.g. os.path.join("docs", "model.md"), not a citation
        key = _resolve_doc(doc, where if root_depth is None else "README.md")
        cited.append((m.start(), m.end()))
        if key is None or key not in sections:
            problems.append(f"{where}:{line_of(m.start())}: cites {doc!r}, which is not a file "
                            "under docs/ (cite the model as 'docs/model.md §N')")
            continue
        for n in _numbers(m["refs"]):
            if n not in sections[key]:
                problems.append(f"{where}:{line_of(m.start())}: cites {key} §{n}, but no "
                                f"heading of {key} numbers a section {n}")

    def uncited(pos):
        return not any(a <= pos < b for a, b in cited)

    own = sections.get(where) if where.startswith("docs/") else None
    for m in BARE_SECTION_SIGN.finditer(text):
        if not uncited(m.start()):
            continue
        if own is None:
            problems.append(f"{where}:{line_of(m.start())}: bare {m.group(0)!r}: name the "
                            "document, e.g. 'docs/model.md §N'")
        else:
            problems += [f"{where}:{line_of(m.start())}: {m.group(0)!r}: no section {n} "
                         f"in {where}" for n in _numbers(m.group(0)) if n not in own]
    for m in BARE_SECTION_WORD.finditer(text):
        line = text[text.rfind("\n", 0, m.start()) + 1:text.find("\n", m.end())]
        if uncited(m.start()) and not re.search(r"FMI|SSP|standard|[Ss]pecification", line):
            problems.append(f"{where}:{line_of(m.start())}: {m.group(0)!r} of which "
                            "document? Cite as 'docs/<file>.md §N'")
    return problems


def test_docs_define_the_cited_model_sections():
    sections = docs_sections()
    assert {str(n) for n in range(1, 11)} <= sections["docs/model.md"]


def test_repository_refers_only_to_itself_and_to_existing_sections():
    sections = docs_sections()
    problems, scanned = [], 0
    for where, text in _repo_files():
        scanned += 1
        problems += reference_problems(where, text, sections)
    assert scanned > 30  # the scan found the repository
    assert not problems, "\n".join(problems)


def test_built_fmu_documentation_refers_only_to_existing_sections(fmus):
    sections = docs_sections()
    problems = []
    for model_id, path in fmus.items():
        with zipfile.ZipFile(path) as zf:
            text = zf.read("documentation/index.html").decode("utf-8")
        problems += reference_problems(f"{model_id}/documentation/index.html", text, sections,
                                       root_depth=1)
    assert not problems, "\n".join(problems)


@pytest.mark.parametrize("text, expected", [
    ("see MODEL.md §2", "is not a file under docs/"),
    ("see ../" + _NOTES + "/spec/MODEL.md", "refers outside the repository"),
    ("[model](../../../model.md)", "leaves the repository"),
    ("docs/model.md §11", "no heading of docs/model.md numbers a section 11"),
    ("docs/model.md sections 9-12", "section 11"),
    ("docs/model.md §7.9", "section 7.9"),
    ("docs/nothing.md §1", "not a file under docs/"),
    ("the inverse (§4)", "bare '§4'"),
    ("as in section 4 above", "of which document"),
    ("the path /" + _MACHINE_ROOT + "/main/x", "refers outside the repository"),
    ("<p>MODEL.md &sect;8</p>", "is not a file under docs/"),
])
def test_the_scan_catches(text, expected):
    where = "python/aspifmu/x.html" if "<p>" in text else "python/aspifmu/x.py"
    problems = reference_problems(where, text, docs_sections())
    assert any(expected in p for p in problems), problems


@pytest.mark.parametrize("text", [
    "docs/model.md §4", "docs/model.md §§2, 4", "docs/model.md §2-5", "docs/model.md §7.1",
    "docs/model.md sections 6 and 7", "(docs/model.md, §8)", "FMI 2.0 standard, section 4",
    "state table (section 4.2.4)", "from ..operators import x", "README.md",
    "model.md.logCategories", 'Path("docs") / "model.md"',
])
def test_the_scan_accepts(text):
    assert reference_problems("python/aspifmu/x.py", text, docs_sections()) == []


def test_bare_section_sign_inside_docs_means_that_file():
    sections = docs_sections()
    assert reference_problems("docs/model.md", "as in §4 and §7.3", sections) == []
    assert reference_problems("docs/model.md", "as in §12", sections)
