"""The scenario's compiled controller (src/core/controller.cpp) as the real-time loop's cycle: in
lock-step through the loop it is the lock-step run of the same compiled cycle to the last bit (the
loop and the in-process robot add nothing). That the compiled cycle commands what the Python
controller recorded is tests/test_core_controller.py's."""

from __future__ import annotations

from contextlib import contextmanager

import numpy as np
import pytest

from parasafe import _core
from parasafe.bridge.control import controller_cycle
from parasafe.bridge.lockstep import run_lockstep
from parasafe.control.controller import Controller
from parasafe.control.core_config import compiled_events
from parasafe.control.io import command_from_core, core_measurement
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario

pytestmark = pytest.mark.slow

CASES = ("platform_collision_0.25", "clamping_chain1_0.4")  # a collision and a clamping


@contextmanager
def compiled_steps():
    """Every ``Controller.step`` of a lock-step run computed by its compiled cycle (made on the first
    step, as the bridge makes it); yields controller -> compiled cycle."""
    cores: dict[int, _core.Controller] = {}
    original = Controller.step

    def step(ctl, meas):
        core = cores.setdefault(id(ctl), controller_cycle(ctl))
        return command_from_core(core.step(core_measurement(meas)))

    Controller.step = step  # type: ignore[method-assign]
    try:
        yield cores
    finally:
        Controller.step = original  # type: ignore[method-assign]


@pytest.mark.parametrize("name", CASES)
def test_the_controller_through_the_loop_is_the_lock_step_run(name):
    """The compiled controller as the real-time loop's cycle, the twin behind the in-process robot:
    every pose, torque, contact force and estimate equal to the lock-step run of the same compiled
    cycle, bit for bit, and the same detection and reactions."""
    sc = load_scenario(name)
    with compiled_steps() as cores:
        ref_setup = build(sc, warn=False)
        ref = ref_setup.run()
    ref_events = compiled_events(cores[id(ref_setup.controller)], ref_setup.controller.classifier)
    setup = build(sc, warn=False)
    cycle = controller_cycle(setup.controller)
    log, _, _ = run_lockstep(setup.twin, cycle, sc.duration)
    for key in ("x", "tau", "f_contact", "x_est", "F_hat"):
        np.testing.assert_array_equal(log[key], ref.log[key], err_msg=key)
    events = compiled_events(cycle, setup.controller.classifier)
    assert events.detection_s == ref_events.detection_s is not None
    assert events.reaction == ref_events.reaction is not None
