"""Static HTML index pages: tables and figures with relative links, no server, no scripts.

A page is a title and a list of sections; each section holds blocks made with
:func:`text`, :func:`table`, :func:`figures` and :func:`links`. Every path in a
block is written relative to the page's folder so the folder can be moved,
zipped or opened straight from disk.
"""
from __future__ import annotations

import html
import math
import os
from pathlib import Path

from ..io.atomic import write_text

_STYLE = """
body { font-family: system-ui, sans-serif; margin: 1.5em auto; max-width: 80em; padding: 0 1em; color: #222; }
h1 { font-size: 1.5em; } h2 { font-size: 1.2em; margin-top: 1.6em; border-bottom: 1px solid #ccc; }
table { border-collapse: collapse; margin: 0.6em 0; font-size: 0.9em; }
.wide { overflow-x: auto; max-width: 100%; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: right; vertical-align: top; }
th { background: #f2f2f2; text-align: left; } td.text { text-align: left; }
.pass { background: #e3f6e3; } .fail { background: #fbe3e3; } .error { background: #fff0c8; }
figure { display: block; margin: 1em 0; }
figure img { max-width: 100%; height: auto; border: 1px solid #ddd; }
figcaption { font-size: 0.85em; color: #555; }
pre { background: #f7f7f7; padding: 0.5em; overflow-x: auto; }
details summary { cursor: pointer; color: #555; }
"""


def format_cell(value) -> str:
    """A table value for people: 4 significant digits, n/a for None and non-finite."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, float):
        if not math.isfinite(value):
            return "n/a"
        return f"{value:.4g}"
    return str(value)


def text(body: str, pre: bool = False, folded: str | None = None) -> str:
    """A paragraph (or a preformatted block) of escaped text; ``folded``: shown only when
    the reader opens it, under that summary line."""
    escaped = html.escape(body)
    block = f"<pre>{escaped}</pre>" if pre else f"<p>{escaped}</p>"
    return f"<details><summary>{html.escape(folded)}</summary>{block}</details>" if folded else block


def table(rows: list[dict], columns: list[str] | None = None, status_column: str | None = None) -> str:
    """An HTML table of ``rows`` (dicts); rows are shaded by the value of ``status_column``."""
    if not rows:
        return "<p>(no rows)</p>"
    columns = columns or list(dict.fromkeys(k for row in rows for k in row))
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = []
    for row in rows:
        status = str(row.get(status_column, "")) if status_column else ""
        cls = f' class="{html.escape(status)}"' if status in ("pass", "fail", "error") else ""
        cells = []
        for c in columns:
            value = row.get(c)
            if isinstance(value, (list, tuple)):  # one line each
                cells.append('<td class="text">' + "<br>".join(html.escape(format_cell(v)) for v in value) + "</td>")
                continue
            kind = ' class="text"' if isinstance(value, str) else ""
            cells.append(f"<td{kind}>{html.escape(format_cell(value))}</td>")
        body.append(f"<tr{cls}>{''.join(cells)}</tr>")
    # A table wider than the page scrolls inside its box; the page itself never does.
    return f'<div class="wide"><table><tr>{head}</tr>{"".join(body)}</table></div>'


def _relative(path, base: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), base.resolve())).as_posix()


def figures(paths, base: Path, captions: dict | None = None) -> str:
    """Every PNG in ``paths`` at its own size (at most the page's width), linked to
    itself, captioned with its file name and what it shows (``captions``: {name: text})."""
    items = []
    for path in paths:
        rel = html.escape(_relative(path, base))
        what = (captions or {}).get(Path(path).name)
        caption = rel + (f": {html.escape(what)}" if what else "")
        items.append(f'<figure><a href="{rel}"><img src="{rel}" alt="{rel}"></a>'
                     f"<figcaption>{caption}</figcaption></figure>")
    return "".join(items) if items else "<p>(no figures)</p>"


def links(paths, base: Path) -> str:
    """A list of relative links to files (logs, JSON, CSV)."""
    items = [f'<li><a href="{html.escape(_relative(p, base))}">{html.escape(_relative(p, base))}</a></li>'
             for p in paths]
    return f"<ul>{''.join(items)}</ul>" if items else ""


def write_page(path, title: str, sections: list[tuple[str, list[str]]]) -> Path:
    """Write a self-contained HTML page: ``sections`` is [(heading, [block html, ...]), ...]."""
    path = Path(path)
    parts = [f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>",
             f"<style>{_STYLE}</style></head><body><h1>{html.escape(title)}</h1>"]
    for heading, blocks in sections:
        anchor = html.escape("".join(ch if ch.isalnum() else "-" for ch in heading.lower()))
        parts.append(f'<h2 id="{anchor}">{html.escape(heading)}</h2>')
        parts.extend(blocks)
    parts.append("</body></html>\n")
    write_text(path, "\n".join(parts))
    return path
