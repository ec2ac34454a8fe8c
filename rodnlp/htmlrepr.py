"""Results as they display in Jupyter: a compact HTML card (``_repr_html_``) with the key numbers
and the verdict, built from (label, value) pairs; every text escaped."""

from __future__ import annotations

import html
import math

__all__ = ["card", "number"]


def number(v, digits: int = 6) -> str:
    """A value as a short string (numbers to ``digits`` significant digits, no "-0")."""
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, (int, float)) or hasattr(v, "__float__") and not isinstance(v, str):
        try:
            x = float(v)
        except (TypeError, ValueError):
            return str(v)
        if math.isnan(x):
            return "NaN"
        return f"{x + 0.0:.{digits}g}"
    return str(v)


def card(title: str, rows, note: str = "", table=None, max_rows: int = 12) -> str:
    """An HTML card: a title, a two-column table of (label, value) ``rows``, an optional
    ``note`` (the verdict, say) and the first ``max_rows`` rows of a DataFrame ``table``."""
    e = html.escape
    out = ['<div class="rodnlp-result" style="font-family: sans-serif; font-size: 90%;">',
           f"<strong>{e(title)}</strong>", '<table style="border-collapse: collapse;">']
    for label, value in rows:
        out.append(f'<tr><td style="text-align: left; padding-right: 1em;">{e(str(label))}</td>'
                   f'<td style="text-align: right;"><code>{e(number(value))}</code></td></tr>')
    out.append("</table>")
    if note:
        out.append(f"<p>{e(note)}</p>")
    if table is not None and len(table):
        out.append(table.head(max_rows).to_html(index=False, float_format=lambda v: number(v), border=0))
        if len(table) > max_rows:
            out.append(f"<p>{len(table) - max_rows} more rows in <code>.table</code></p>")
    out.append("</div>")
    return "\n".join(out)
