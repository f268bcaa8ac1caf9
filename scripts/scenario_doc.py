"""Regenerate the generated parts of docs/scenario.md: the key table and the renamed keys.

Run: python scripts/scenario_doc.py          (rewrites the doc; review the diff)
     python scripts/scenario_doc.py --check  (exit 1 when the doc is out of date; the test suite runs it)
"""

from __future__ import annotations

import sys
from pathlib import Path

from docgen import fill, main

from parasafe.experiments.scenario import keys_markdown, renames_markdown

DOC = Path(__file__).resolve().parents[1] / "docs" / "scenario.md"


def generated(text: str) -> str:
    """``text`` (the doc) with the key table and the renamed keys between their markers filled in."""
    return fill(DOC, fill(DOC, text, "scenario-keys", keys_markdown()), "scenario-renames", renames_markdown())


if __name__ == "__main__":
    sys.exit(main(DOC, generated, "scenario_doc.py", sys.argv[1:]))
