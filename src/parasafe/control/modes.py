"""The controller's modes: Algorithm 1's (task, reaction, zero-g) and the supervisor's safe states.

A ``StrEnum``: a mode compares equal to its name (``Mode.TASK == "task"``), prints as it, and
goes into JSON and logs as plain text. Logs store the index into ``list(Mode)``.
"""

from __future__ import annotations

from enum import StrEnum


class Mode(StrEnum):
    TASK = "task"  # following the preplanned task trajectory (Algorithm 1, line 23)
    REACTION = "reaction"  # following a reaction trajectory (lines 4-21)
    ZERO_G = "zero_g"  # F_m = g_x (lines 1-3), latched
    SAFE_ZERO_G = "safe_zero_g"  # supervisor: the robot yields to any force, the model is still valid
    SAFE_BRAKE = "safe_brake"  # supervisor: damped braking to standstill
    SAFE_TORQUE_OFF = "safe_torque_off"  # supervisor: no torque, the sensors cannot be trusted

    @property
    def is_safe_state(self) -> bool:
        return self in SAFE_STATES

    # A property that hides the str method index() (a Liskov violation mypy rightly reports); kept
    # under this name because learn/dataset.py reads Mode.TASK.index.
    @property
    def index(self) -> int:  # type: ignore[override]
        """Position in ``list(Mode)``: what log.npz's ``mode`` array holds."""
        return MODE_LIST.index(self)


MODE_LIST = list(Mode)
SAFE_STATES = (Mode.SAFE_ZERO_G, Mode.SAFE_BRAKE, Mode.SAFE_TORQUE_OFF)
