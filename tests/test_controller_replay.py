"""The controller's behaviour, pinned: every shipped scenario, variants that reach every strategy,
estimator and safe state, and a short soak, replayed against the commands recorded in
``tests/golden/controller_replay.npz`` (``python scripts/record_controller_replay.py`` writes it).

Each case runs as the package runs it, but every command the twin receives is the recorded one:
the twin and the soak's orchestration replay the recorded run exactly and hand the controller
under test the recorded measurements (a CRC of each says so). The controller must compute the
same torques within TAU_TOL, the same mode and fault in every cycle, and the same detection,
decisions and releases."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import numpy as np
import pytest

from parasafe.control.io import Command
from parasafe.control.modes import MODE_LIST

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parents[1]
# Nm: the same arithmetic up to the order of floating-point operations (1e-14 relative in the model).
# High-gain estimators carry such differences to the reaction's target, and a reaction trajectory
# planned from a state a few ulps off switches its jerk phases ~1e-13 s earlier or later: in the one
# cycle that straddles a switch the commanded acceleration differs by j_max dt (1e5 m/s^3 x 1e-13 s),
# which M_x (3.9 kg) and J_xqa^T turn into up to ~1e-8 Nm (measured 2.5e-9 Nm with the Kalman
# filter); every other cycle agrees within 1e-10 Nm.
TAU_TOL = 1e-8

_spec = importlib.util.spec_from_file_location("recorder", ROOT / "scripts" / "record_controller_replay.py")
assert _spec is not None and _spec.loader is not None
recorder = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(recorder)

GOLDEN = np.load(recorder.OUT)
INDEX = json.loads(str(GOLDEN["index"]))
CASES = recorder.cases()


@pytest.mark.parametrize("case", range(len(CASES)), ids=[label for label, _ in CASES])
def test_the_controller_commands_what_was_recorded(case):
    runs = [r for r in INDEX if r["case"] == case]
    assert runs, "no recording of this case: run scripts/record_controller_replay.py"
    controllers: list = []
    cycle: dict[int, int] = {}
    worst = 0.0

    def hook(step, ctl, meas):
        nonlocal worst
        if id(ctl) not in cycle:
            controllers.append(ctl)
            cycle[id(ctl)] = 0
        j, k = len(controllers) - 1, cycle[id(ctl)]
        cycle[id(ctl)] += 1
        key = runs[j]["key"]
        assert recorder.measurement_crc(meas) == GOLDEN[f"{key}/crc"][k], (
            f"{runs[j]['label']}: the measurement of cycle {k} differs from the recorded one: the twin "
            "changed (MuJoCo, sensors, the soak), not the controller; record again"
        )
        cmd = step(ctl, meas)
        tau, mode, fault = GOLDEN[f"{key}/tau"][k], MODE_LIST[GOLDEN[f"{key}/mode"][k]], str(GOLDEN[f"{key}/fault"][k])
        where = f"{runs[j]['label']}, cycle {k} (t = {meas.t:.3f} s)"
        same = cmd.mode == mode and (cmd.fault or "") == fault
        assert same, f"{where}: {cmd.mode}/{cmd.fault}, recorded {mode}/{fault}"
        err = float(np.abs(cmd.tau - tau).max())
        assert err <= TAU_TOL, f"{where}: tau {cmd.tau} differs from the recorded {tau} by {err:.2e} Nm"
        worst = max(worst, err)
        return Command(tau.copy(), mode, cmd.x, cmd.x_d, cmd.F_hat, fault or None)

    with recorder.stepping(hook):
        recorder.run_case(CASES[case][1])
    assert len(controllers) == len(runs)
    for ctl, run in zip(controllers, runs):
        assert cycle[id(ctl)] == len(GOLDEN[f"{run['key']}/tau"])
        assert recorder.events(ctl) == run["events"], run["label"]
