"""The report's page: sections of text, tables and figures as one self-contained HTML file (a
table of contents, a stamp, the warnings at the top and beside what they concern, verdicts in
colour, tables that scroll inside their box on a phone) and the same content as Markdown."""

import base64
import html
import math
import re
from dataclasses import dataclass, field

import pandas as pd

#: Verdict words and the class that colours them.
VERDICT_CLASSES = (("does not hold", "not"), ("holds", "holds"))

STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;color:#222;"
    "line-height:1.45}"
    ".scroll{overflow-x:auto;max-width:100%;margin:1em 0}"
    "table{border-collapse:collapse;font-size:0.85em}"
    "td,th{border:1px solid #bbb;padding:3px 6px;text-align:left;vertical-align:top}"
    "th{background:#eee}img{max-width:100%;height:auto}figure{margin:1.5em 0}"
    "figcaption{font-size:0.9em}.stamp{color:#555;font-size:0.85em}"
    ".warn{background:#fff4d6;border-left:4px solid #c98a00;padding:0.4em 0.8em;margin:0.6em 0;"
    "font-size:0.9em}.warn ul{margin:0.2em 0;padding-left:1.2em}"
    ".holds{color:#176117;font-weight:bold}.not{color:#a31515;font-weight:bold}"
    "nav ol{padding-left:1.4em}"
    "code{overflow-wrap:anywhere}p,li{overflow-wrap:break-word}"
)


@dataclass
class Table:
    caption: str
    frame: pd.DataFrame
    note: str = ""


@dataclass
class Image:
    stem: str
    caption: str
    warnings: list = field(default_factory=list)


@dataclass
class Section:
    title: str
    text: str = ""
    figures: list = field(default_factory=list)  # Image
    tables: list = field(default_factory=list)  # Table
    warnings: list = field(default_factory=list)

    @property
    def anchor(self) -> str:
        """The heading's id as GitHub derives it, so that report.md's contents link too:
        lower case, punctuation dropped, spaces to hyphens."""
        return re.sub(r"[^\w\- ]", "", self.title.lower()).replace(" ", "-")


def format_cell(value) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "-" if math.isnan(value) else f"{value:.5g}"
    return str(value)


def verdict_class(text: str) -> str:
    for words, name in VERDICT_CLASSES:
        if text.startswith(words):
            return name
    return ""


def _table_html(frame: pd.DataFrame) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = []
    for row in frame.itertuples(index=False):
        cells = []
        for column, value in zip(frame.columns, row, strict=True):
            text = format_cell(value)
            kind = verdict_class(text) if column == "verdict" else ""
            attribute = f" class='{kind}'" if kind else ""
            cells.append(f"<td{attribute}>{html.escape(text)}</td>")
        rows.append("<tr>" + "".join(cells) + "</tr>")
    return (f"<div class='scroll'><table><thead><tr>{head}</tr></thead><tbody>"
            + "".join(rows) + "</tbody></table></div>")


def _warnings_html(messages) -> str:
    if not messages:
        return ""
    items = "".join(f"<li>{html.escape(m)}</li>" for m in messages)
    return f"<div class='warn'><strong>Warnings</strong><ul>{items}</ul></div>"


def _paragraphs(text: str) -> str:
    return "".join(f"<p>{html.escape(p)}</p>" for p in text.split("\n\n") if p)


def render_html(sections, images: dict, title: str, stamp: str, warnings: list) -> str:
    """One self-contained page; `images` maps a figure's stem to its PNG bytes."""
    parts = ["<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
             "<meta name='viewport' content='width=device-width, initial-scale=1'>"
             f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>"
             f"<h1>{html.escape(title)}</h1><p class='stamp'>{html.escape(stamp)}</p>"]
    parts.append("<nav><h2>Contents</h2><ol>" + "".join(
        f"<li><a href='#{s.anchor}'>{html.escape(s.title)}</a></li>" for s in sections)
        + "</ol></nav>")
    parts.append("<h2>All warnings raised while making this report</h2>"
                 + (_warnings_html(warnings) if warnings else "<p>None.</p>"))
    for section in sections:
        parts.append(f"<h2 id='{section.anchor}'>{html.escape(section.title)}</h2>")
        parts.append(_warnings_html(section.warnings))
        parts.append(_paragraphs(section.text))
        for table in section.tables:
            parts.append(f"<h3>{html.escape(table.caption)}</h3>{_paragraphs(table.note)}")
            parts.append(_table_html(table.frame))
        for image in section.figures:
            encoded = base64.b64encode(images[image.stem]).decode("ascii")
            parts.append(f"<figure><img alt='{html.escape(image.caption)}' "
                         f"src='data:image/png;base64,{encoded}'>"
                         f"<figcaption>{html.escape(image.caption)}</figcaption>"
                         f"{_warnings_html(image.warnings)}</figure>")
    parts.append("</body></html>")
    return "".join(parts)


def _markdown_warnings(messages) -> list[str]:
    return ["> **Warnings**", ">"] + [f"> - {m}" for m in messages] + [""] if messages else []


def _markdown_table(frame: pd.DataFrame) -> str:
    shown = frame.apply(lambda column: column.map(format_cell))
    return shown.to_markdown(index=False, disable_numparse=True)


def render_markdown(sections, title: str, stamp: str, warnings: list) -> str:
    lines = [f"# {title}", "", f"*{stamp}*", "", "## Contents", ""]
    lines += [f"{i}. [{s.title}](#{s.anchor})" for i, s in enumerate(sections, 1)] + [""]
    lines += ["## All warnings raised while making this report", ""]
    lines += [f"- {m}" for m in warnings] if warnings else ["None."]
    lines.append("")
    for section in sections:
        lines += [f"## {section.title}", ""] + _markdown_warnings(section.warnings)
        if section.text:
            lines += [section.text, ""]
        for table in section.tables:
            lines += [f"### {table.caption}", ""] + ([table.note, ""] if table.note else [])
            lines += [_markdown_table(table.frame), ""]
        for image in section.figures:
            lines += [f"![{image.caption}](figures/{image.stem}.png)", "", f"*{image.caption}*",
                      ""] + _markdown_warnings(image.warnings)
    return "\n".join(lines)
