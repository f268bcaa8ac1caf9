"""Controller.reset(): a tripped controller goes back to task only from rest, with its estimator,
planner and pose guess re-initialised; while the robot moves it refuses and says why."""

from __future__ import annotations

import numpy as np
import pytest

from parasafe.control.modes import Mode
from parasafe.experiments.build import build

# a fault of each safe state (control.supervisor.SAFE_STATE), tripped mid-motion at ~0.25 m/s
TRIPS = {
    Mode.SAFE_ZERO_G: "torque_limit",
    Mode.SAFE_BRAKE: "workspace_limit",
    Mode.SAFE_TORQUE_OFF: "measurement_range",
}


def speed(controller) -> float:
    return float(np.max(np.abs(controller.cycle.model.xd)))


@pytest.mark.slow
@pytest.mark.parametrize("state", list(TRIPS))
def test_reset_after_each_safe_state_only_from_rest(state):
    setup = build("free_motion_0.25", warn=False)
    loop, ctl = setup.loop(), setup.controller
    rest = ctl.settings.reaction.rest_speed
    for _ in range(500):  # mid-motion
        loop.step()
    assert speed(ctl) > 4 * rest  # 0.25 m/s
    ctl.supervisor.trip(TRIPS[state], loop.twin.time, "tripped by the test")
    loop.step()
    assert ctl.mode == state
    why = ctl.reset()
    assert why is not None and "moving" in why  # refused: nothing changes
    assert ctl.mode == state and ctl.supervisor.tripped
    for _ in range(3000):  # the safe state brings the robot to rest (every one within 3 s here)
        loop.step()
        if speed(ctl) < 0.2 * rest:
            break
    assert speed(ctl) < 0.2 * rest, f"{state} did not come to rest"
    x_rest, t_reset = ctl.cycle.model.x.copy(), loop.twin.time
    events_before = ctl.events
    assert ctl.reset() is None
    assert ctl.mode == Mode.TASK and not ctl.supervisor.tripped
    assert ctl.previous_events == [events_before] and ctl.events is not events_before
    assert ctl.events.detection_s is None
    for _ in range(500):  # holds where it rested, in task mode, with a fresh estimator
        cmd = loop.step()
    assert ctl.mode == Mode.TASK and cmd.fault is None and not ctl.supervisor.tripped
    np.testing.assert_allclose(cmd.x_d, x_rest, atol=1e-12)  # the hold the reset planned
    assert np.max(np.abs(loop.twin.true_x()[:2] - x_rest[:2])) < 2e-3  # m: it stays put
    assert loop.twin.time > t_reset + 0.4


def test_reset_refuses_without_a_model_of_the_last_sample():
    """Before any sample the controller has no model of the robot: no reset, and why."""
    ctl = build("free_motion_0.25", warn=False).controller
    why = ctl.reset()
    assert why is not None and "no model" in why
