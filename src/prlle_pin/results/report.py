"""A report as blocks (headings, paragraphs, tables, figures) rendered to Markdown and to HTML."""

from __future__ import annotations

import base64
import html
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from .._io import write_file


@dataclass
class Table:
    """A table: column names, rows of cells (numbers are formatted with ``digits``)."""

    header: list[str]
    rows: list[list] = field(default_factory=list)
    digits: int = 4

    def cell(self, value) -> str:
        """One cell as text (None → "–")."""
        if value is None:
            return "–"
        if isinstance(value, float):
            return f"{value:.{self.digits}f}"
        return str(value)


class Report:
    """An ordered list of blocks, written as ``report.md`` and a self-contained ``report.html``.

    Args:
        title: The document title.
    """

    def __init__(self, title: str) -> None:
        self.title = title
        self.blocks: list[tuple] = []

    def heading(self, text: str, level: int = 2) -> None:
        """A section heading."""
        self.blocks.append(("h", level, text))

    def paragraph(self, text: str) -> None:
        """A paragraph (``**bold**`` and ``code`` in backticks are kept in both formats)."""
        self.blocks.append(("p", text))

    def bullets(self, items: list[str]) -> None:
        """A bulleted list."""
        self.blocks.append(("ul", list(items)))

    def table(self, table: Table, caption: str = "") -> None:
        """A table with an optional caption."""
        self.blocks.append(("table", table, caption))

    def figure(self, path: Path, caption: str) -> None:
        """A PNG figure (linked from the Markdown, embedded in the HTML)."""
        self.blocks.append(("img", Path(path), caption))

    def markdown(self, base: Path) -> str:
        """The report as Markdown; figure links relative to ``base`` (the report's folder)."""
        out = [f"# {self.title}", ""]
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                out += ["#" * block[1] + " " + block[2], ""]
            elif kind == "p":
                out += [block[1], ""]
            elif kind == "ul":
                out += [f"- {item}" for item in block[1]] + [""]
            elif kind == "table":
                table, caption = block[1], block[2]
                if caption:
                    out += [f"*{caption}*", ""]
                out.append("| " + " | ".join(table.header) + " |")
                out.append("|" + "---|" * len(table.header))
                for row in table.rows:
                    out.append("| " + " | ".join(table.cell(c) for c in row) + " |")
                out.append("")
            elif kind == "img":
                rel = Path(os.path.relpath(Path(block[1]).resolve(), Path(base).resolve()))
                out += [f"![{block[2]}]({rel.as_posix()})", "", f"*{block[2]}*", ""]
        return "\n".join(out)

    def html(self) -> str:
        """The report as one self-contained HTML page (figures embedded as data URIs)."""
        body = [f"<h1>{html.escape(self.title)}</h1>"]
        for block in self.blocks:
            kind = block[0]
            if kind == "h":
                body.append(f"<h{block[1]}>{_inline(block[2])}</h{block[1]}>")
            elif kind == "p":
                body.append(f"<p>{_inline(block[1])}</p>")
            elif kind == "ul":
                body.append("<ul>" + "".join(f"<li>{_inline(i)}</li>" for i in block[1]) + "</ul>")
            elif kind == "table":
                table, caption = block[1], block[2]
                rows = ["<tr>" + "".join(f"<th>{_inline(h)}</th>" for h in table.header) + "</tr>"]
                for row in table.rows:
                    cells = "".join(f"<td>{_inline(table.cell(c))}</td>" for c in row)
                    rows.append(f"<tr>{cells}</tr>")
                cap = f"<caption>{_inline(caption)}</caption>" if caption else ""
                body.append(f"<table>{cap}{''.join(rows)}</table>")
            elif kind == "img":
                data = base64.b64encode(block[1].read_bytes()).decode("ascii")
                body.append(
                    f'<figure><img alt="{html.escape(block[2])}" '
                    f'src="data:image/png;base64,{data}"/>'
                    f"<figcaption>{_inline(block[2])}</figcaption></figure>"
                )
        style = (
            "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;"
            "line-height:1.45}table{border-collapse:collapse;margin:1em 0}"
            "td,th{border:1px solid #bbb;padding:3px 8px;text-align:right}"
            "th{background:#eee}td:first-child,th:first-child{text-align:left}"
            "caption{caption-side:top;font-style:italic;text-align:left;padding:4px 0}"
            "img{max-width:100%}figcaption{font-style:italic}"
            "code{background:#f3f3f3;padding:0 3px}"
        )
        return (
            "<!DOCTYPE html><html><head><meta charset='utf-8'>"
            f"<title>{html.escape(self.title)}</title><style>{style}</style></head><body>"
            + "\n".join(body)
            + "</body></html>"
        )

    def write(self, directory: Path) -> tuple[Path, Path]:
        """Write ``report.md`` and ``report.html`` into ``directory`` (atomically)."""
        directory = Path(directory)
        md, page = directory / "report.md", directory / "report.html"
        write_file(md, self.markdown(directory.resolve()))
        write_file(page, self.html())
        return md, page


def _inline(text: str) -> str:
    """Escape HTML, then turn ``**bold**`` and `code` into tags."""
    text = html.escape(str(text))
    text = re.sub(r"\*\*(.+?)\*\*", r"<b>\1</b>", text)
    return re.sub(r"`(.+?)`", r"<code>\1</code>", text)
