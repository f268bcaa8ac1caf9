"""A cycle in the real-time loop, in lock-step with the twin in this process: the in-process robot
interface between them (two slots), the same loop and the same cycle as across UDP, no wall clock.
The reference a bridged run is compared with: with no packet lost or late, the bridge's twin
applies every command over the same interval as here, so both logs agree to the last bit."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..control.io import core_measurement
from ..errors import InputError
from ..sim.runner import GroundTruthLog
from ..sim.twin import Twin
from .control import loop_config
from .settings import LoopSettings

COMMAND_TIMEOUT_S = 5.0  # a cycle that does not answer within this is a bug, not a slow machine


def run_lockstep(
    twin: Twin, cycle: _core.Cycle, duration: float, settings: LoopSettings = LoopSettings()
) -> tuple[dict[str, np.ndarray], list[tuple], dict]:
    """Run ``cycle`` on ``twin`` for ``duration`` s of simulated time through the real-time loop
    (normal priority); returns (the log: GroundTruthLog's keys plus the commands' x, x_d, F_hat
    and mode per row, the loop's events, the loop's counters)."""
    n = int(round(duration / twin.control_dt))
    robot = _core.InProcessRobot()
    cfg = loop_config(settings, twin.control_dt, lockstep=True)
    cfg.priority, cfg.lock_memory = 0, False
    loop = _core.RealtimeLoop(robot, cycle, cfg)
    truth = GroundTruthLog(twin, n)
    lg = truth.log
    for key in ("x_est", "x_d", "F_hat"):
        lg[key] = np.zeros((n, 3))
    lg["mode"] = np.zeros(n, np.int8)
    events: list[tuple] = []
    loop.start()
    try:
        for k in range(n):
            truth.record(k)
            robot.put(core_measurement(twin.last_measurement))
            slot = robot.take(COMMAND_TIMEOUT_S)
            if slot is None:
                raise InputError(f"the cycle did not answer sample {k} within {COMMAND_TIMEOUT_S} s")
            c = slot.command
            twin.step(c.tau)
            lg["tau"][k] = twin.tau_applied
            lg["x_est"][k], lg["x_d"][k], lg["F_hat"][k] = c.x, c.x_d, c.F_hat
            lg["mode"][k] = int(c.mode)
            if k % 1000 == 999:
                events += loop.drain_events()
                loop.drain_records()
    finally:
        robot.close()
        loop.stop()
    events += loop.drain_events()
    return truth.finish(), events, loop.counters()
