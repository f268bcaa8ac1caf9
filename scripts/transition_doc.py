"""Regenerate the state machine in docs/controller_api.md from the core's one transition table
(parasafe._core.transitions(): src/core/transitions.cpp): the table and the diagram.

Run: python scripts/transition_doc.py          (rewrites the doc; review the diff)
     python scripts/transition_doc.py --check  (exit 1 when the doc is out of date; the test suite runs it)
"""

from __future__ import annotations

import sys
from pathlib import Path

from docgen import fill, main

from parasafe import _core

DOC = Path(__file__).resolve().parents[1] / "docs" / "controller_api.md"


def table() -> str:
    rows = ["| state | trigger | guard | action | outcome | next state |", "|---|---|---|---|---|---|"]
    for src, trigger, guard, action, does, outcome, dst in _core.transitions():
        rows.append(f"| `{src}` | `{trigger}` | {guard} | `{action}`: {does} | {outcome or 'any'} | `{dst}` |")
    return "\n".join(rows) + "\n"


def diagram() -> str:
    lines = ["```mermaid", "stateDiagram-v2", "    [*] --> task"]
    seen = set()
    for src, trigger, _, action, _, outcome, dst in _core.transitions():
        label = f"{trigger} / {action}" + (f" ({outcome})" if outcome else "")
        if (src, dst, label) not in seen:
            seen.add((src, dst, label))
            lines.append(f"    {src} --> {dst}: {label}")
    return "\n".join(lines + ["```"]) + "\n"


def generated(text: str) -> str:
    text = fill(DOC, text, "transitions-table", table())
    return fill(DOC, text, "transitions-diagram", diagram())


if __name__ == "__main__":
    sys.exit(main(DOC, generated, "transition_doc.py", sys.argv[1:]))
