"""The one writer of the studies' markdown tables: ``table`` (a header and rows of cells) and
``rows_table`` (typed rows through columns of (header, cell of a row))."""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

Column = tuple[str, Callable[[Any], object]]  # header, the cell of a row


def table(header: Sequence[str], body: Iterable[Sequence[object]]) -> list[str]:
    """The lines of a markdown table; every cell written with ``str``."""
    return [
        "| " + " | ".join(header) + " |",
        "|" + "---|" * len(header),
        *["| " + " | ".join(str(c) for c in row) + " |" for row in body],
    ]


def rows_table(rows: Iterable[Any], columns: Sequence[Column]) -> list[str]:
    """A markdown table of rows: one column per (header, cell) pair."""
    return table([h for h, _ in columns], [[cell(r) for _, cell in columns] for r in rows])


def plain(v: object) -> str:
    """A cell as the studies' CSV-like tables write it: "-" for none (or a non-finite number), %g for a float."""
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:g}" if math.isfinite(v) else "-"
    return str(v)


def dict_table(rows: Sequence[dict], columns: Sequence[str], cell: Callable[[object], str] = plain) -> list[str]:
    """A markdown table of dict rows: the values of ``columns`` (missing: None) through ``cell``."""
    return table(columns, [[cell(r.get(c)) for c in columns] for r in rows])
