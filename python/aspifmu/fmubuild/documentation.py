"""``documentation/index.html`` of an FMU, generated from the variable table."""
from __future__ import annotations

import html
from pathlib import Path

from .description import format_real
from .table import ModelInfo

__all__ = ["INTERFACE_TEXT", "documentation_html"]

# The FMI interface as the glue implements it, the same for every FMU.
INTERFACE_TEXT = Path(__file__).with_name("interface.html")


def _interface_text() -> str:
    return INTERFACE_TEXT.read_text(encoding="utf-8")


def documentation_html(info: ModelInfo, fragment: str) -> str:
    """``documentation/index.html``: the model's own ``fragment``, the variable table and
    the interface text every FMU shares (``interface.html`` next to this module)."""
    e = html.escape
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
