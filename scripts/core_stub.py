"""Write the type stub of the compiled core, src/parasafe/_core.pyi, from the built module
(nanobind's stubgen), so that mypy checks the Python side's calls into it.

    python scripts/core_stub.py           # rewrite the stub
    python scripts/core_stub.py --check   # exit 1 when the stub is not the built module's
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
import tempfile
from pathlib import Path

STUB = Path(__file__).resolve().parents[1] / "src" / "parasafe" / "_core.pyi"


def generate() -> str:
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "_core.pyi"
        subprocess.run(
            [sys.executable, "-m", "nanobind.stubgen", "-q", "-m", "parasafe._core", "-o", str(out)], check=True
        )
        text = out.read_text()
    # the compiler's version is the building machine's, not part of the interface
    return re.sub(r"^compiler: str = .*$", "compiler: str", text, flags=re.M)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--check", action="store_true")
    args = ap.parse_args()
    text = generate()
    if args.check:
        if STUB.read_text() != text:
            print(f"{STUB} is not the built module's stub: run python scripts/core_stub.py", file=sys.stderr)
            return 1
        return 0
    STUB.write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
