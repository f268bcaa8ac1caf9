"""The real-time loop allocates nothing while it runs (src/core/tests/test_bridge_allocations.cpp,
built with CMake against the core's sources, run here): 10,000 cycles through the in-process
robot and 10,000 through the UDP robot, every operator new of the process counted."""

from __future__ import annotations

import pytest

from helpers import run_cpp_test

pytestmark = pytest.mark.slow


def test_the_real_time_loop_allocates_nothing():
    res = run_cpp_test("test_bridge_allocations")
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.strip() == "allocations during 10000 cycles: in-process loop 0, UDP loop 0"
