"""``documentation/index.html`` of an FMU, generated from the variable table."""
from __future__ import annotations

import html
import re
from pathlib import Path

from .description import format_real
from .metadata import LICENSE_ID, copyright_notice, model_sections_html, package_version
from .table import ModelInfo

__all__ = ["INTERFACE_TEXT", "LICENSE_FILE", "MODEL_SECTIONS", "documentation_html"]

#: the license text's name inside the FMU, next to index.html
LICENSE_FILE = "documentation/LICENSE.txt"

#: A fragment names the sections of docs/model.md its FMU carries with a comment such as
#: ``<!-- docs/model.md §1 §2 §7 -->``, replaced by those sections (the FMU travels without
#: the repository, and generating them from docs/model.md keeps them from drifting).
MODEL_SECTIONS = re.compile(r"<!--\s*docs/model\.md((?:\s*§\d+)+)\s*-->")

# The FMI interface as the glue implements it, the same for every FMU.
INTERFACE_TEXT = Path(__file__).with_name("interface.html")


def _interface_text() -> str:
    return INTERFACE_TEXT.read_text(encoding="utf-8")


def _with_model_sections(fragment: str) -> str:
    def sections(m):
        numbers = re.findall(r"\d+", m.group(1))
        return ('<h2 id="model">The model (from docs/model.md of the aspifmu sources)</h2>\n'
                + model_sections_html(numbers))
    return MODEL_SECTIONS.sub(sections, fragment)


def documentation_html(info: ModelInfo, fragment: str) -> str:
    """``documentation/index.html``: the model's own ``fragment`` (with the sections of
    docs/model.md it names, see `MODEL_SECTIONS`), the variable table, the interface text
    every FMU shares (``interface.html`` next to this module), version and license."""
    e = html.escape
    fragment = _with_model_sections(fragment)
    rows = []
    for v in info.variables:
        start = "" if v.causality in ("output", "local") else (
            format_real(v.start) if v.type == "Real" else str(v.start).lower() if v.type == "Boolean" else str(v.start))
        rows.append(f"<tr><td><code>{e(v.name)}</code></td><td>{v.vr}</td><td>{v.type}</td>"
                    f"<td>{v.causality}</td><td>{v.variability}</td><td>{e(v.unit)}</td>"
                    f"<td>{e(start)}</td><td>{e(v.description)}</td></tr>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{e(info.identifier)}</title>
<style>body{{font-family:sans-serif;max-width:60em;margin:auto}} table{{border-collapse:collapse}}
td,th{{border:1px solid #bbb;padding:2px 6px;font-size:90%}}</style></head><body>
<h1>{e(info.identifier)}</h1>
<p>{e(info.description)}</p>
<p>FMI 2.0 co-simulation, GUID <code>{e(info.guid)}</code>. Default experiment: 0 to
{format_real(info.default_stop)} s, step {format_real(info.default_step)} s.</p>
<p>Version {e(package_version())} (the aspifmu package that built it). {e(copyright_notice())};
license {LICENSE_ID}, text in <a href="LICENSE.txt">LICENSE.txt</a> next to this page.</p>
{fragment}
<h2>Variables</h2>
<p>Generated from the variable table compiled into the binary (the same table the FMU uses for
fmi2Get/fmi2Set and start values).</p>
<table><tr><th>name</th><th>vr</th><th>type</th><th>causality</th><th>variability</th><th>unit</th>
<th>start</th><th>description</th></tr>
{chr(10).join(rows)}
</table>

{_interface_text()}
</body></html>
"""
