"""The Python examples of the README and docs/ run as written and print what the text says they
print: each file's ```python blocks run in order in one namespace (a later block may use what an
earlier one made); a block that prints is followed by a ```text block holding its output, and the
printed numbers must match it (to 2 % or one unit of the last printed digit, whichever is larger:
another machine's floating point), the words exactly. Examples may also assert."""

from __future__ import annotations

import contextlib
import io
import math
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ["README.md", "docs/controller_api.md", "docs/design.md", "docs/scenario.md"]
# a python block, and the text block right after it (a short line such as "prints:" may stand between)
BLOCK = re.compile(r"```python\n(.*?)```\n\n*(?:[^\n`]{1,80}\n)?\n*(?:```text\n(.*?)```)?", re.S)
NUMBER = re.compile(r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?")


def _same(printed: str, expected: str) -> list[str]:
    """Where the printed text differs from the expected one (empty: the same)."""
    words = lambda s: NUMBER.split(" ".join(s.split()))  # noqa: E731
    problems = []
    if words(printed) != words(expected):
        problems.append(f"printed {printed!r}, the doc says {expected!r}")
    for got, want in zip(NUMBER.findall(printed), NUMBER.findall(expected)):
        digits = len(want.split(".")[1].split("e")[0]) if "." in want else 0
        if not math.isclose(float(got), float(want), rel_tol=0.02, abs_tol=10.0**-digits):
            problems.append(f"{got} where the doc says {want}")
    return problems


@pytest.mark.parametrize(
    "printed, expected, same",
    [("1.0 15.1 17.0", "1.0 15.1 17.0", True), ("1.0 16.3 17.0", "1.0 15.1 17.0", False), ("a 1", "b 1", False)],
)
def test_the_comparison_fails_on_a_different_value(printed, expected, same):
    assert (not _same(printed, expected)) is same


@pytest.mark.slow
@pytest.mark.parametrize("name", DOCS)
def test_examples_run_and_print_what_the_doc_says(name, tmp_path, monkeypatch):
    blocks = BLOCK.findall((ROOT / name).read_text())
    assert blocks, f"{name} has no Python example"
    monkeypatch.chdir(tmp_path)  # an example that writes files writes them here
    namespace: dict = {"__name__": "__docs__"}
    for k, (code, expected) in enumerate(blocks):
        out = io.StringIO()
        with contextlib.redirect_stdout(out):
            exec(compile(code, f"{name} [python block {k + 1}]", "exec"), namespace)
        printed = out.getvalue().strip()
        if printed or expected:
            assert expected, f"{name} [python block {k + 1}] prints {printed!r}: add a ```text block after it"
            assert not _same(printed, expected.strip()), _same(printed, expected.strip())
