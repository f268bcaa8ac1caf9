"""The repo documents itself: code, docs and tests cite docs/, the paper or a public source, never a
file outside the repo, and the product never speaks of its own development (an issue number, a
person, a machine)."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
# a file outside the repo (the design notes it started from, a shared folder)
OUTSIDE = re.compile(r"DESIGN\.md|/shared\b")
# the development's own story: an issue number, an engineer
STORY = re.compile(r"[Ii]ssues? [0-9]+|\bengineers?\b")


def _tracked(*paths: str) -> list[Path]:
    out = subprocess.run(["git", "ls-files", "--", *paths], cwd=ROOT, capture_output=True, text=True, check=True)
    files = [ROOT / f for f in out.stdout.split()]
    return [f for f in files if f.is_file() and f.suffix not in (".png", ".gif", ".npz", ".mp4")]


def _hits(pattern: re.Pattern, files: list[Path]) -> list[str]:
    hits = []
    for f in files:
        for k, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            if pattern.search(line):
                hits.append(f"{f.relative_to(ROOT)}:{k}: {line.strip()}")
    return hits


STRAYS = [
    "see DESIGN.md",
    "read /work/shared/x",
    "issue 9's targets",
    "Issues 4 and 5",
    "engineer F's",
    "other engineers' jobs",
]


@pytest.mark.parametrize("text", STRAYS)
def test_the_patterns_catch_a_stray_reference(text):
    assert OUTSIDE.search(text) or STORY.search(text)


def test_nothing_cites_a_file_outside_the_repo():
    files = _tracked("src", "tests", "scripts", "docs", "README.md", "pyproject.toml", "Makefile")
    files = [f for f in files if f != Path(__file__).resolve()]
    assert not _hits(OUTSIDE, files)


def test_the_product_does_not_speak_of_its_development():
    assert not _hits(STORY, _tracked("src", "docs", "README.md"))


def test_the_package_builds_no_path_into_the_source_checkout():
    """An installed package has no tests/ or scripts/ beside it: what writes golden files is a script."""
    hits = _hits(re.compile(r"parents\[[2-9]\]|[\"']tests[\"']\s*/"), _tracked("src"))
    assert not hits
