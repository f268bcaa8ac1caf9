"""Shared fixtures. This directory is put on sys.path so test modules can
``from helpers import ...`` without any pytest configuration."""

from __future__ import annotations

import sys
from pathlib import Path

_HERE = str(Path(__file__).resolve().parent)
if _HERE not in sys.path:
    sys.path.insert(0, _HERE)

import pytest  # noqa: E402

import parasafe  # noqa: E402
from helpers import random_poses  # noqa: E402


@pytest.fixture(scope="session")
def robot() -> parasafe.Robot:
    """The shipped test bench."""
    return parasafe.load_robot()


@pytest.fixture(scope="session")
def poses(robot):
    """200 well-conditioned workspace poses (x, q), fixed seed."""
    return random_poses(robot, 200, seed=12345)
