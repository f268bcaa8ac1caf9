"""Velocity estimation as on the bench: finite difference of the encoders and a
first-order low-pass at 30 Hz (docs/design.md, "Test bench")."""

from __future__ import annotations

VELOCITY_CUTOFF_HZ = 30.0
