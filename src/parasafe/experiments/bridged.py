"""A scenario across the bridge (docs/protocol.md): the twin server of a scenario, the controller
process of a scenario, and ``parasafe run --bridge``, which runs both at wall-clock time and writes
the usual run directory (metrics.json, log.npz, contact.png) plus bridge.json."""

from __future__ import annotations

import dataclasses
import json
import pickle
import shutil
import tempfile
from collections.abc import Callable
from pathlib import Path

import numpy as np

from ..bridge.control import controller_cycle, read_events, read_records, run_control, stand_in_cycle
from ..bridge.faults import BridgeFaults, parse_faults
from ..bridge.launch import READY, launch
from ..bridge.merge import bridge_summary, merge_logs
from ..bridge.settings import DriveSettings, LoopSettings, PdSettings
from ..bridge.twin_server import TwinServer
from ..config import json_default
from ..control.planner import PlannerEvents
from ..errors import InputError
from ..model.robot import Robot
from .build import Outcome, RunResult, build, controller_settings, make_controller, plan_task, robot_models, thresholds
from .run import write
from .scenario import Scenario, load_scenario

TWIN_LOG, TWIN_JSON = "twin.npz", "twin.json"
OUTCOME = "outcome.pkl"  # the controller process's Outcome (experiments.build), for the parent's metrics


def serve(
    scenario: Scenario,
    port: int,
    out: Path,
    faults: BridgeFaults = BridgeFaults(),
    drive: DriveSettings = DriveSettings(),
    host: str = "127.0.0.1",
    announce: Callable[[str], object] = print,
    duration: float | None = None,
) -> dict:
    """Serve the scenario's twin on ``host:port`` (0: any free port) for ``duration`` s (default:
    the scenario's) once a controller has said hello; writes twin.npz and twin.json into ``out``."""
    setup = build(scenario, warn=True)
    server = TwinServer(setup.twin, port, drive, faults, host)
    try:
        announce(f"{READY}{server.address[0]}:{server.port}")
        server.wait_for_controller()
        result = server.run(scenario.duration if duration is None else duration)
    finally:
        server.close()
    out.mkdir(parents=True, exist_ok=True)
    arrays: dict = result.log  # of arrays (typed for savez_compressed's **kwds)
    np.savez_compressed(out / TWIN_LOG, **arrays)
    summary = result.summary()
    (out / TWIN_JSON).write_text(json.dumps(summary, indent=2, default=json_default) + "\n")
    return summary


def control(
    scenario: Scenario,
    url: str,
    out: Path,
    loop: LoopSettings = LoopSettings(),
    pd: PdSettings = PdSettings(),
    die_at: float | None = None,
    stand_in: bool = False,
) -> dict:
    """The controller process of the scenario against the robot at ``url``: the scenario's
    controller (made as the lock-step run makes it, without the twin) through the real-time loop,
    or with ``stand_in`` the joint-PD stand-in cycle on its task; writes the flight recorder,
    control.json and (the controller) outcome.pkl into ``out``."""
    _, nominal = robot_models(scenario)
    robot, settings = Robot(nominal), controller_settings(scenario)
    task, _ = plan_task(scenario, robot)
    if stand_in:
        return run_control(url, stand_in_cycle(robot, task, pd, settings.dt), settings.dt, loop, out, die_at).__dict__
    controller = make_controller(scenario, robot, task, settings=settings)
    result = run_control(url, controller_cycle(controller), settings.dt, loop, out, die_at=die_at).__dict__
    controller.report()  # the loop's thread drove the compiled cycle: its trip and warnings to the log
    (out / OUTCOME).write_bytes(pickle.dumps(Outcome.of(controller)))
    return result


def run_bridged(
    scenario: Scenario | str | Path,
    out: Path,
    faults: BridgeFaults = BridgeFaults(),
    cpu: int = -1,
    keep_parts: bool = False,
    duration: float | None = None,
    stand_in: bool = False,
) -> tuple[RunResult, dict]:
    """Run the scenario with the twin server and the controller as two processes on this machine
    at wall-clock time, for ``duration`` s (default: the scenario's; longer: the robot holds at
    the goal); write metrics.json, log.npz, contact.png and bridge.json into ``out``
    (``keep_parts``: also the two processes' own outputs, in out/twin and out/control).
    ``stand_in``: the joint-PD stand-in cycle instead of the scenario's controller."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    out = Path(out)
    work = out if keep_parts else Path(tempfile.mkdtemp(prefix="parasafe-bridge-"))
    try:
        if not Path(scenario.source).is_file():
            raise InputError(f"--bridge runs a scenario from its file (both processes read it), got {scenario.source}")
        run_s = scenario.duration if duration is None else duration
        launched = launch(str(scenario.source), work, faults, run_s, cpu, stand_in=stand_in)
        twin_log = dict(np.load(launched.twin_dir / TWIN_LOG))
        twin = json.loads((launched.twin_dir / TWIN_JSON).read_text())
        control_json = launched.control_dir / "control.json"
        control_run = json.loads(control_json.read_text()) if control_json.exists() else None
        records = read_records(launched.control_dir)
        events = read_events(launched.control_dir)
        outcome_file = launched.control_dir / OUTCOME
        outcome: Outcome | None = pickle.loads(outcome_file.read_bytes()) if outcome_file.exists() else None
    finally:
        if not keep_parts:
            shutil.rmtree(work, ignore_errors=True)
    log = merge_logs(twin_log, records)
    if outcome is None:  # the stand-in (it detects nothing), or a controller killed before it wrote
        fault = next((e for e in events if e["event"] == "fault"), None)
        reason, trip_s = (None, None) if fault is None else (fault["fault"], fault["t"])
        outcome = Outcome(PlannerEvents(), reason, trip_s, 0, thresholds(scenario))
    result = build(scenario, warn=False).measure(log, outcome)
    controller = (
        "stand-in joint PD (src/core/pd_cycle.hpp)" if stand_in else "the compiled cycle (src/core/controller.cpp)"
    )
    result.metrics = dataclasses.replace(result.metrics, bridge=True, controller=controller)
    bridge = bridge_summary(control_run, twin, log, faults.as_dict())
    bridge["controller_events"] = events
    write(result, out)
    (out / "bridge.json").write_text(json.dumps(bridge, indent=2, default=json_default) + "\n")
    return result, bridge


def faults_from(specs: list[str], seed: int = 0) -> BridgeFaults:
    return parse_faults(specs, seed)
