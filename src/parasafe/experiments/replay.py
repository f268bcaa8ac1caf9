"""Replays of a recorded run: the controller's step timed on the measurements of one closed-loop run.

``parasafe bench`` and the estimator study both time ``Controller.step`` this way; the recording
and the replay live here, below the studies, so that neither study imports the other.
"""

from __future__ import annotations

import time

from ..control.io import Measurement
from .build import build
from .scenario import Scenario


def recorded_measurements(sc: Scenario, warn: bool = True) -> list[Measurement]:
    """The measurements of one closed-loop run of ``sc`` on the twin, cycle by cycle;
    ``warn``: the scenario's warnings before running."""
    loop = build(sc, warn=warn).loop()
    meas = [loop.meas]
    for _ in range(int(sc.duration / loop.twin.control_dt)):
        loop.step()
        meas.append(loop.meas)
    return meas


def replay_step_times(sc: Scenario, meas: list[Measurement]) -> list[float]:
    """Wall times (s) of ``Controller.step`` of a fresh controller of ``sc`` replayed on the recorded
    ``meas`` (task, detection, reaction), without the first 10 cycles (warm-up)."""
    return replay_times(sc, meas)[0]


def replay_times(sc: Scenario, meas: list[Measurement]) -> tuple[list[float], list[float]]:
    """(wall times of ``Controller.step``, compute times the compiled cycle measured itself) in s of
    a fresh controller of ``sc`` replayed on the recorded ``meas``, without the first 10 cycles."""
    fresh = build(sc, warn=False).controller
    times, core = [], []
    for m in meas[:-1]:
        t0 = time.perf_counter()
        fresh.step(m)
        times.append(time.perf_counter() - t0)
        core.append(fresh.cycle.duration_s)
    return times[10:], core[10:]
