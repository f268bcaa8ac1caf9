"""The real-time loop allocates nothing while it runs (src/core/tests/test_bridge_allocations.cpp,
built with CMake against the core's sources, run here): 10,000 cycles through the in-process
robot and 10,000 through the UDP robot, every operator new of the process counted."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BUILD = ROOT / "build" / "cpp-tests"

pytestmark = pytest.mark.slow


def test_the_real_time_loop_allocates_nothing():
    subprocess.run(
        ["cmake", "-G", "Ninja", "-S", str(ROOT), "-B", str(BUILD), "-DPARASAFE_CPP_TESTS=ON",
         "-DPARASAFE_PYTHON_MODULE=OFF", f"-DPython_EXECUTABLE={sys.executable}", "-DCMAKE_BUILD_TYPE=Release"],
        check=True, capture_output=True,
    )  # fmt: skip
    subprocess.run(
        ["cmake", "--build", str(BUILD), "--target", "test_bridge_allocations"], check=True, capture_output=True
    )
    res = subprocess.run([str(BUILD / "test_bridge_allocations")], capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.strip() == "allocations during 10000 cycles: in-process loop 0, UDP loop 0"
