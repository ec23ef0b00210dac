"""A report document: one list of blocks (headings, paragraphs, notes, tables, figures, code)
written as HTML and as a Markdown twin, so both say the same thing."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any


class Document:
    """Blocks in reading order; :meth:`html` and :meth:`markdown` write the same content. A
    ``note`` says what was not measured (or not drawn) and why."""

    def __init__(self, title: str) -> None:
        self.title = title
        self.blocks: list[tuple] = []
        self.glance: list[list[str]] = []
        """Rows (quantity, these trials, paper) of the "at a glance" table, filled by the
        sections and drawn where :meth:`at_a_glance` was called."""

    def at_a_glance(self) -> None:
        self.blocks.append(("glance",))

    def _expand(self) -> list[tuple]:
        out = []
        for b in self.blocks:
            if b[0] == "glance":
                if self.glance:
                    out.append(("h", "At a glance"))
                    out.append(("table", ["quantity", "these trials", "paper"], self.glance))
            else:
                out.append(b)
        return out

    def h(self, text: str) -> None:
        self.blocks.append(("h", text))

    def p(self, text: str) -> None:
        self.blocks.append(("p", text))

    def note(self, text: str, label: str = "Not measured") -> None:
        """A highlighted note: ``label`` (e.g. "Not measured", "Not drawn") and why."""
        self.blocks.append(("note", text, label))

    def table(self, header: list[str], rows: list[list[Any]]) -> None:
        self.blocks.append(("table", header, rows))

    def figure(self, name: str, caption: str) -> None:
        self.blocks.append(("fig", name, caption))

    def code(self, text: str) -> None:
        self.blocks.append(("code", text))

    def markdown(self) -> str:
        out = [f"# {self.title}", ""]
        for b in self._expand():
            if b[0] == "h":
                out += [f"## {b[1]}", ""]
            elif b[0] == "p":
                out += [b[1], ""]
            elif b[0] == "note":
                out += [f"> **{b[2]}:** {b[1]}", ""]
            elif b[0] == "table":
                out.append("| " + " | ".join(str(c).replace("|", "\\|") for c in b[1]) + " |")
                out.append("|" + "---|" * len(b[1]))
                out += ["| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ")
                                          for c in r) + " |" for r in b[2]]
                out.append("")
            elif b[0] == "fig":
                out += [f"![{Path(b[1]).stem}]({b[1]})", "", f"*{b[2]}*", ""]
            elif b[0] == "code":
                out += ["```toml", b[1].rstrip(), "```", ""]
        return "\n".join(out)

    def html(self) -> str:
        e = html.escape
        body = [f"<h1>{e(self.title)}</h1>"]
        for b in self._expand():
            if b[0] == "h":
                body.append(f"<h2>{e(b[1])}</h2>")
            elif b[0] == "p":
                body.append(f"<p>{e(b[1])}</p>")
            elif b[0] == "note":
                body.append(f'<p class="note"><b>{e(b[2])}:</b> {e(b[1])}</p>')
            elif b[0] == "table":
                head = "".join(f"<th>{e(str(c))}</th>" for c in b[1])
                rows = "".join("<tr>" + "".join(f"<td>{e(str(c))}</td>" for c in r) + "</tr>"
                               for r in b[2])
                body.append(f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody>"
                            "</table>")
            elif b[0] == "fig":
                body.append(f'<figure><img src="{e(b[1])}" alt="{e(b[2])}">'
                            f"<figcaption>{e(b[2])}</figcaption></figure>")
            elif b[0] == "code":
                body.append(f"<pre>{e(b[1])}</pre>")
        style = ("body{font-family:sans-serif;max-width:1200px;margin:2em auto;line-height:1.45;"
                 "color:#222}table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid "
                 "#bbb;padding:3px 8px;text-align:left}th{background:#eee}img{max-width:100%}"
                 "figcaption{font-size:90%;color:#444}.note{background:#fff6e0;padding:6px 10px;"
                 "border-left:4px solid #e0a000}pre{background:#f4f4f4;padding:8px;"
                 "overflow-x:auto}")
        return (f"<!DOCTYPE html><html><head><meta charset=\"utf-8\"><title>{e(self.title)}"
                f"</title><style>{style}</style></head><body>\n" + "\n".join(body)
                + "\n</body></html>\n")
