"""Formatting shared by the benchmark scripts (run as ``python benchmarks/<name>.py``)."""

from __future__ import annotations


def fmt(x: float | None, digits: int = 0) -> str:
    """A number with thousands separators, or ``-`` for None and NaN."""
    return "-" if x is None or x != x else f"{x:,.{digits}f}"


def markdown_table(header: list[str], rows: list[list[str]], numbers_right: bool = True) -> str:
    """A markdown table; with ``numbers_right`` every column after the first is right-aligned."""
    align = ["---" if i == 0 or not numbers_right else "---:" for i in range(len(header))]
    lines = ["| " + " | ".join(header) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)
