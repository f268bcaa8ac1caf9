"""The compiled cycle (``parasafe._core.Controller``, src/core/controller.cpp) commands what was
recorded in ``tests/golden/controller_replay.npz``: every shipped scenario, the variants that reach
every strategy, estimator and safe state, and a short soak. Each case runs as the package runs it;
beside every controller the run makes, a compiled controller built from the same robot, task,
settings and classifier (``control.core_config.compiled_controller``) is stepped with the same
measurement, and must compute the recorded torques within the replay's TAU_TOL, the recorded mode
and fault in every cycle, and at the end the recorded detection, decisions, releases and trip."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from parasafe import _core
from parasafe.control.core_config import compiled_controller, compiled_events
from parasafe.control.io import Command, core_measurement
from parasafe.control.modes import MODE_LIST
from parasafe.control.supervisor import Fault

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
TAU_TOL = 1e-8  # Nm: tests/test_controller_replay.py states why (jerk-switch timing)

_spec = importlib.util.spec_from_file_location("recorder", ROOT / "scripts" / "record_controller_replay.py")
assert _spec is not None and _spec.loader is not None
recorder = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(recorder)

GOLDEN = np.load(recorder.OUT)
INDEX = json.loads(str(GOLDEN["index"]))
CASES = recorder.cases()


def events_of(core: _core.Controller, classifier) -> dict:
    """The recorder's event summary (scripts/record_controller_replay.py ``events``) of a compiled controller."""
    ev = compiled_events(core, classifier)
    cls = ev.classification
    sup = core.supervisor
    fault = None if sup.fault == _core.Fault.NONE else str(Fault[sup.fault.name])
    trip_t = sup.trip_record.t if sup.tripped else None
    return {
        "detection_s": ev.detection_s,
        "detection_path": ev.detection_path,
        "reaction_start_s": ev.reaction_start_s,
        "reaction": ev.reaction,
        "decided_as": ev.decided_as,
        "decided_chain": ev.decided_chain,
        "classified_as": None if cls is None else ("clamping" if cls.clamping else "collision"),
        "classified_chain": None if cls is None else cls.chain,
        "zero_g_s": ev.zero_g_s,
        "releases": ev.releases,
        "release_s": ev.release_s,
        "fault": fault,
        "fault_s": None if trip_t is None or np.isnan(trip_t) else float(trip_t),
    }


@pytest.mark.parametrize("case", range(len(CASES)), ids=[label for label, _ in CASES])
def test_the_compiled_cycle_commands_what_was_recorded(case):
    runs = [r for r in INDEX if r["case"] == case]
    assert runs, "no recording of this case: run scripts/record_controller_replay.py"
    controllers: list = []
    compiled: dict[int, _core.Controller] = {}
    cycle: dict[int, int] = {}
    worst = 0.0

    def hook(step, ctl, meas):
        nonlocal worst
        if id(ctl) not in cycle:
            controllers.append(ctl)
            cycle[id(ctl)] = 0
            compiled[id(ctl)] = compiled_controller(ctl.robot, ctl.planner.task, ctl.settings, ctl.classifier)
        j, k = len(controllers) - 1, cycle[id(ctl)]
        cycle[id(ctl)] += 1
        key = runs[j]["key"]
        assert recorder.measurement_crc(meas) == GOLDEN[f"{key}/crc"][k], f"{runs[j]['label']}: the twin changed"
        step(ctl, meas)  # the run's own controller keeps the orchestration's view (the soak reads it)
        cmd = compiled[id(ctl)].step(core_measurement(meas))
        tau, mode, fault = GOLDEN[f"{key}/tau"][k], MODE_LIST[GOLDEN[f"{key}/mode"][k]], str(GOLDEN[f"{key}/fault"][k])
        where = f"{runs[j]['label']}, cycle {k} (t = {meas.t:.3f} s)"
        got_mode = MODE_LIST[int(cmd.mode)]
        got_fault = "" if cmd.fault == _core.Fault.NONE else str(Fault[cmd.fault.name])
        assert got_mode == mode and got_fault == fault, f"{where}: {got_mode}/{got_fault}, recorded {mode}/{fault}"
        err = float(np.abs(np.asarray(cmd.tau) - tau).max())
        assert err <= TAU_TOL, f"{where}: tau {cmd.tau} differs from the recorded {tau} by {err:.2e} Nm"
        worst = max(worst, err)
        return Command(tau.copy(), mode, np.asarray(cmd.x), np.asarray(cmd.x_d), np.asarray(cmd.F_hat), fault or None)

    with recorder.stepping(hook):
        recorder.run_case(CASES[case][1])
    assert len(controllers) == len(runs)
    for ctl, run in zip(controllers, runs):
        assert cycle[id(ctl)] == len(GOLDEN[f"{run['key']}/tau"])
        assert events_of(compiled[id(ctl)], ctl.classifier) == run["events"], run["label"]
