"""The compiled core as a build artefact: its type stub is current."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_type_stub_is_the_built_modules():
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "core_stub.py"), "--check"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
