"""The scenario's controller (its compiled cycle, src/core/controller.cpp) as the real-time loop's
cycle: in lock-step through the loop it is the lock-step run to the last bit (the loop and the
in-process robot add nothing), with the same detection and reactions. The wall-clock runs are
tests/test_bridge_processes.py's."""

from __future__ import annotations

import numpy as np
import pytest

from parasafe.bridge.control import controller_cycle
from parasafe.bridge.lockstep import run_lockstep
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario

pytestmark = pytest.mark.slow

CASES = ("platform_collision_0.25", "clamping_chain1_0.4")  # a collision and a clamping


@pytest.mark.parametrize("name", CASES)
def test_the_controller_through_the_loop_is_the_lock_step_run(name):
    """The controller's compiled cycle as the real-time loop's cycle, the twin behind the in-process robot:
    every pose, torque, contact force and estimate equal to the plain lock-step run, bit for bit,
    and the same detection and reactions."""
    sc = load_scenario(name)
    ref = build(sc, warn=False).run()
    setup = build(sc, warn=False)
    log, _, _ = run_lockstep(setup.twin, controller_cycle(setup.controller), sc.duration)
    for key in ("x", "tau", "f_contact", "x_est", "F_hat"):
        np.testing.assert_array_equal(log[key], ref.log[key], err_msg=key)
    assert setup.controller.events.detection_s == ref.metrics.detection_s
    assert setup.controller.events.reaction == ref.metrics.reaction
