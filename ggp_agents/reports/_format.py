"""What the reports share: numbers and durations for people, matplotlib figures saved atomically, CSS,
a document written as markdown and HTML at once.

Used by :mod:`~ggp_agents.reports.report` (one run) and :mod:`~ggp_agents.reports.compare`
(several runs); matplotlib is imported only when a figure is made.
"""

from __future__ import annotations

import html
import math
import os
from pathlib import Path

import numpy as np

from ggp_agents.reports._optional import require


def number(x, digits: int = 6) -> str:
    """Integers with thousands separators, floats to ``digits`` significant digits, None and NaN as n/a."""
    if x is None:
        return "n/a"
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return f"{int(x):,}"
    x = float(x)
    return "n/a" if math.isnan(x) else format(x, f".{digits}g")


def duration(seconds) -> str:
    """``12.3 s``, ``4 min 5 s``, ``1 h 2 min 3 s``; None as n/a."""
    if seconds is None:
        return "n/a"
    s = float(seconds)
    if s < 60:
        return f"{s:.1f} s"
    m, s = divmod(round(s), 60)
    h, m = divmod(m, 60)
    return f"{h} h {m} min {s} s" if h else f"{m} min {s} s"


def figure(width: float = 7.0, height: float = 3.6):
    """A matplotlib Figure (no pyplot, no display), or an ImportError naming the report extra."""
    Figure = require("matplotlib.figure", "plotting reports").Figure
    return Figure(figsize=(width, height), layout="constrained")


def integer_axis(axis) -> None:
    """Integer ticks only on ``axis`` (an Axes' xaxis or yaxis)."""
    axis.set_major_locator(require("matplotlib.ticker", "plotting reports").MaxNLocator(integer=True))


def generation_axis(ax) -> None:
    integer_axis(ax.xaxis)
    ax.set_xlabel("generation")
    ax.grid(alpha=0.3)


def save_figure(fig, path: Path) -> Path:
    """Save ``fig`` to a temporary name beside ``path`` and rename it (format from the suffix)."""
    tmp = path.with_name(f".{path.stem}.{os.getpid()}.tmp{path.suffix}")
    try:
        fig.savefig(tmp, format=path.suffix[1:], dpi=120)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def column(rows: list[dict], key: str) -> np.ndarray:
    """``rows[i][key]`` as floats, NaN where missing or None."""
    return np.array([np.nan if r.get(key) is None else float(r[key]) for r in rows], dtype=np.float64)


def md_cell(value) -> str:
    return str(value).replace("|", "\\|").replace("\n", " ")


CSS = """
body { font-family: system-ui, -apple-system, 'Segoe UI', Helvetica, Arial, sans-serif; max-width: 60rem;
       margin: 2rem auto; padding: 0 1rem; color: #222; line-height: 1.45; }
table { border-collapse: collapse; margin: 1rem 0; }
td { border-bottom: 1px solid #ddd; padding: 0.3rem 0.8rem; vertical-align: top; }
td:first-child { font-weight: 600; white-space: nowrap; }
img { max-width: 100%; height: auto; display: block; margin: 0.5rem 0 1.5rem; }
footer { color: #777; font-size: 0.85rem; margin-top: 2rem; }
"""


class Document:
    """The same report as markdown and as HTML, block by block; images are links relative to the report."""

    def __init__(self, title: str):
        self.title = title
        self.md = [f"# {title}", ""]
        self.html = [f"<h1>{html.escape(title)}</h1>"]

    def heading(self, text: str, level: int = 2) -> None:
        self.md += ["#" * level + " " + text, ""]
        self.html.append(f"<h{level}>{html.escape(text)}</h{level}>")

    def paragraph(self, text: str) -> None:
        self.md += [text, ""]
        self.html.append(f"<p>{html.escape(text)}</p>")

    def table(self, header: list[str], rows: list[list]) -> None:
        self.md += ["| " + " | ".join(md_cell(h) for h in header) + " |", "|" + "---|" * len(header)]
        self.md += ["| " + " | ".join(md_cell(c) for c in row) + " |" for row in rows] + [""]
        cells = "".join(f"<th>{html.escape(h)}</th>" for h in header)
        body = "".join("<tr>" + "".join(f"<td>{html.escape(str(c))}</td>" for c in row) + "</tr>" for row in rows)
        self.html.append(f"<table><thead><tr>{cells}</tr></thead><tbody>{body}</tbody></table>")

    def image(self, link: str, alt: str) -> None:
        self.md += [f"![{alt}]({link})", ""]
        self.html.append(f'<img src="{html.escape(link)}" alt="{html.escape(alt)}">')

    def markdown(self) -> str:
        return "\n".join(self.md).rstrip() + "\n"

    def page(self, version: str) -> str:
        css = CSS + "th { text-align: left; border-bottom: 2px solid #999; padding: 0.3rem 0.8rem; }\n"
        head = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
                '<meta name="viewport" content="width=device-width, initial-scale=1">',
                f"<title>{html.escape(self.title)}</title>", f"<style>{css}</style>", "</head>", "<body>"]
        foot = [f"<footer>Written by ggp {html.escape(version)} (ggp report).</footer>", "</body>", "</html>"]
        return "\n".join(head + self.html + foot) + "\n"
