"""Report content as simple blocks (paragraphs, tables, figures, preformatted text) with numbers that point
into the report's metrics.json, and the two writers (self-contained HTML, Markdown) that render them.

A number is ``Num(path)``: its path ("matrix/mix50/real_test/delta_1.25") is looked up in the document,
so the HTML and Markdown show exactly what metrics.json holds (4 decimals, integers as integers); in
the HTML it carries ``data-path`` so a test can check every one.
"""

from __future__ import annotations

import base64
import html
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class Num:
    path: str


def lookup(doc, path: str):
    node = doc
    for part in path.split("/"):
        node = node[int(part)] if isinstance(node, list) else node[part]
    return node


def format_number(value) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return str(value)
    if isinstance(value, int):
        return str(value)
    return f"{float(value):.4f}"


def _cell_text(doc, cell) -> str:
    """A Num, a string, or a list of them (one cell or paragraph written out of parts)."""
    if isinstance(cell, list):
        return "".join(_cell_text(doc, part) for part in cell)
    return format_number(lookup(doc, cell.path)) if isinstance(cell, Num) else str(cell)


def _html_inline(doc, parts) -> str:
    out = []
    for p in parts if isinstance(parts, list) else [parts]:
        if isinstance(p, Num):
            out.append(f'<span class="n" data-path="{html.escape(p.path)}">{_cell_text(doc, p)}</span>')
        else:
            out.append(html.escape(str(p)))
    return "".join(out)


CSS = """body{font-family:system-ui,sans-serif;max-width:1200px;margin:2em auto;padding:0 1em;color:#222}
table{border-collapse:collapse;margin:.6em 0;font-size:.85em}td,th{border:1px solid #ccc;padding:.2em .5em;text-align:right}
th{background:#f0f0f0}td:first-child,th:first-child{text-align:left}img{max-width:100%;border:1px solid #ddd}
pre{background:#f6f6f6;padding:.6em;overflow-x:auto;font-size:.8em}figcaption{font-size:.85em;color:#555}"""


def to_html(title: str, sections: list[tuple[str, list]], doc: dict, figures_dir: Path) -> str:
    body = [f"<h1>{html.escape(title)}</h1>"]
    for heading, blocks in sections:
        body.append(f"<h2>{html.escape(heading)}</h2>")
        for block in blocks:
            kind = block[0]
            if kind == "p":
                body.append(f"<p>{_html_inline(doc, block[1])}</p>")
            elif kind == "table":
                _, headers, rows = block
                head = "".join(f"<th>{html.escape(h)}</th>" for h in headers)
                lines = ["<tr>" + "".join(f"<td>{_html_inline(doc, c)}</td>" for c in row) + "</tr>" for row in rows]
                body.append(f"<table><tr>{head}</tr>{''.join(lines)}</table>")
            elif kind == "figure":
                _, name, caption = block
                data = base64.b64encode((figures_dir / name).read_bytes()).decode()
                body.append(f'<figure><img alt="{html.escape(name)}" src="data:image/png;base64,{data}">'
                            f"<figcaption>{html.escape(caption)}</figcaption></figure>")
            elif kind == "pre":
                body.append(f"<pre>{html.escape(block[1])}</pre>")
    return (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{html.escape(title)}</title>"
            f"<style>{CSS}</style></head><body>{''.join(body)}</body></html>\n")


def to_markdown(title: str, sections: list[tuple[str, list]], doc: dict) -> str:
    out = [f"# {title}", ""]
    for heading, blocks in sections:
        out += [f"## {heading}", ""]
        for block in blocks:
            kind = block[0]
            if kind == "p":
                out += [_cell_text(doc, block[1]), ""]
            elif kind == "table":
                _, headers, rows = block
                out.append("| " + " | ".join(headers) + " |")
                out.append("|" + "---|" * len(headers))
                out += ["| " + " | ".join(_cell_text(doc, c) for c in row) + " |" for row in rows]
                out.append("")
            elif kind == "figure":
                out += [f"![{block[2]}](figures/{block[1]})", ""]
            elif kind == "pre":
                out += ["```", block[1], "```", ""]
    return "\n".join(out) + "\n"
