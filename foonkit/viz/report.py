"""A self-contained HTML report: a table of stages with their figures and times, then sections
of text, tables, pictures (numpy images, embedded as PNG) and inline SVG. A browser opens it
from disk: no server, nothing fetched.
"""

from __future__ import annotations

import base64
import io
from dataclasses import dataclass, field
from xml.sax.saxutils import escape

import numpy as np

STYLE = """
body { font-family: system-ui, sans-serif; margin: 24px; color: #222; max-width: 1280px; }
h1 { font-size: 22px; } h2 { font-size: 18px; margin-top: 28px; border-bottom: 1px solid #ddd; }
table { border-collapse: collapse; margin: 8px 0; font-size: 13px; }
td, th { border: 1px solid #ddd; padding: 4px 9px; text-align: left; vertical-align: top; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.ok { color: #1a7f37; font-weight: bold; } .bad { color: #c62828; font-weight: bold; }
figure { display: inline-block; margin: 6px 10px 6px 0; vertical-align: top; }
figure img { border: 1px solid #ccc; }
figcaption { font-size: 12px; color: #555; max-width: 340px; }
.plan { overflow: auto; max-height: 620px; border: 1px solid #ddd; }
.files li { font-family: monospace; font-size: 13px; }
"""


@dataclass
class Stage:
    """One row of the stage table."""

    name: str
    seconds: float
    figures: dict[str, object] = field(default_factory=dict)
    ok: bool | None = None  #: a verdict to show (success / failure), if the stage has one


@dataclass
class Section:
    """A section of the report: a title and its items, in order."""

    title: str
    items: list[tuple[str, object]] = field(default_factory=list)

    def text(self, text: str) -> Section:
        self.items.append(("text", text))
        return self

    def table(self, header: list[str], rows: list[list[object]]) -> Section:
        self.items.append(("table", (header, rows)))
        return self

    def image(self, pixels: np.ndarray, caption: str = "", width: int | None = None) -> Section:
        self.items.append(("image", (pixels, caption, width)))
        return self

    def svg(self, svg: str) -> Section:
        self.items.append(("svg", svg))
        return self

    def files(self, names: list[tuple[str, str]]) -> Section:
        """(relative link, what it is) pairs."""
        self.items.append(("files", names))
        return self


def png_data_uri(pixels: np.ndarray) -> str:
    from PIL import Image

    buffer = io.BytesIO()
    Image.fromarray(np.ascontiguousarray(pixels, dtype=np.uint8)).save(buffer, format="PNG")
    return "data:image/png;base64," + base64.b64encode(buffer.getvalue()).decode("ascii")


def number(value: float) -> str:
    """A figure as people read it: three decimals below 10, one above."""
    return f"{value:.3f}" if abs(value) < 10 else f"{value:.1f}"


def _cell(value: object) -> str:
    if isinstance(value, float):
        return f'<td class="num">{number(value)}</td>'
    if isinstance(value, int) and not isinstance(value, bool):
        return f'<td class="num">{value}</td>'
    return f"<td>{escape(str(value))}</td>"


def _table(header: list[str], rows: list[list[object]]) -> str:
    head = "".join(f"<th>{escape(h)}</th>" for h in header)
    body = "".join("<tr>" + "".join(_cell(v) for v in row) + "</tr>" for row in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def report_html(title: str, summary: str, stages: list[Stage], sections: list[Section]) -> str:
    """The report page's text."""
    rows = []
    for stage in stages:
        figures = "; ".join(
            f"{k} {number(v)}" if isinstance(v, float) else f"{k} {v}"
            for k, v in stage.figures.items()
        )
        verdict = ""
        if stage.ok is not None:
            verdict = (
                '<span class="ok">ok</span>' if stage.ok else '<span class="bad">failed</span>'
            )
        rows.append(
            f"<tr><td>{escape(stage.name)}</td><td>{verdict}</td><td>{escape(figures)}</td>"
            f'<td class="num">{stage.seconds:.1f} s</td></tr>'
        )
    parts = [
        "<!DOCTYPE html>",
        f'<html lang="en"><head><meta charset="utf-8"><title>{escape(title)}</title>',
        f"<style>{STYLE}</style></head><body>",
        f"<h1>{escape(title)}</h1><p id='summary'>{escape(summary)}</p>",
        '<table id="stages"><tr><th>stage</th><th></th><th>figures</th><th>time</th></tr>',
        *rows,
        "</table>",
    ]
    for section in sections:
        parts.append(f"<h2>{escape(section.title)}</h2>")
        for kind, item in section.items:
            if kind == "text":
                parts.append(f"<p>{escape(item)}</p>")
            elif kind == "table":
                parts.append(_table(*item))
            elif kind == "image":
                pixels, caption, width = item
                size = f' width="{width}"' if width else ""
                parts.append(
                    f'<figure><img src="{png_data_uri(pixels)}"{size} alt="{escape(caption)}">'
                    f"<figcaption>{escape(caption)}</figcaption></figure>"
                )
            elif kind == "svg":
                parts.append(f'<div class="plan">{item}</div>')
            elif kind == "files":
                links = "".join(
                    f'<li><a href="{escape(link)}">{escape(link)}</a>: {escape(what)}</li>'
                    for link, what in item
                )
                parts.append(f'<ul class="files">{links}</ul>')
    parts.append("</body></html>")
    return "\n".join(parts) + "\n"
