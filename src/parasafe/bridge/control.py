"""The controller process (``parasafe control``): the real-time loop (C++, its own thread) drives a
cycle through the UDP robot interface; this Python side opens the session, hands the cycle its
task, and drains the loop's per-cycle records and events into a flight recorder on disk while the
loop runs. No MuJoCo here (an import contract in pyproject.toml keeps it so).

The cycle is the compiled controller (``controller_cycle``: src/core/controller.cpp, no Python and no
GIL on the loop's thread); any ``_core.Cycle`` runs in the loop unchanged (docs/protocol.md, "Where
the controller plugs in"). ``stand_in_cycle`` (a joint PD in C++) is the loop alone, as the
allocation test runs it.
"""

from __future__ import annotations

import json
import logging
import os
import signal
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import urlsplit

import numpy as np

from .. import _core
from ..control.controller import Controller
from ..control.trajectory import PlannedTrajectory
from ..errors import InputError
from ..model.robot import Robot
from .settings import LoopSettings, PdSettings

log = logging.getLogger("parasafe.bridge")

# The flight recorder's per-cycle record (records.bin: these rows, appended as they are drained)
RECORD_DTYPE = np.dtype(
    [
        ("cycle", "<i8"),
        ("seq", "<i8"),
        ("t", "<f8"),
        ("start_ns", "<i8"),
        ("jitter_ns", "<i8"),
        ("compute_ns", "<i8"),
        ("fresh", "u1"),
        ("missed", "u1"),
        ("robot_braking", "u1"),
        ("mode", "i1"),
        ("fault", "i1"),
        ("tau", "<f8", (3,)),
        ("x", "<f8", (3,)),
        ("x_d", "<f8", (3,)),
        ("F_hat", "<f8", (3,)),
    ]
)
RECORDS_FILE, EVENTS_FILE, STATS_FILE = "records.bin", "events.jsonl", "control.json"


def parse_robot_url(url: str) -> tuple[str, int]:
    """(host, port) of ``udp://HOST:PORT``; InputError naming what is wrong."""
    parts = urlsplit(url)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme != "udp" or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise InputError(f"--robot {url}: expected udp://HOST:PORT, e.g. udp://127.0.0.1:5555")
    return parts.hostname, port


def check_cpu(cpu: int) -> int:
    n = _core.available_cpus()
    if isinstance(cpu, bool) or not isinstance(cpu, int) or not -1 <= cpu < n:
        raise InputError(f"--cpu {cpu}: this machine lets the process run on CPUs 0..{n - 1} (-1: any)")
    return cpu


def stand_in_cycle(robot: Robot, task: PlannedTrajectory, pd: PdSettings, dt: float) -> _core.PdCycle:
    """The cycle the loop drives until the compiled controller plugs in: a joint PD on ``task``
    (src/core/pd_cycle.hpp). The controller replaces this one function."""
    cfg = _core.PdConfig()
    cfg.kp, cfg.kd, cfg.max_stale_cycles, cfg.dt = pd.kp, pd.kd, pd.max_stale_cycles, dt
    cycle = _core.PdCycle(robot.core, cfg)
    cycle.set_task(task.core)
    return cycle


def controller_cycle(controller: Controller) -> _core.Controller:
    """``controller``'s compiled cycle: what the loop's thread runs, without Python
    (src/core/controller.cpp)."""
    return controller.core


def loop_config(settings: LoopSettings, period: float, lockstep: bool = False) -> _core.LoopConfig:
    """The C++ loop's config from the settings (same field names) and the robot's cycle."""
    cfg = _core.LoopConfig()
    for name in (
        "deadline",
        "read_timeout",
        "start_timeout",
        "silence_timeout",
        "priority",
        "cpu",
        "lock_memory",
        "record_capacity",
        "event_capacity",
    ):
        setattr(cfg, name, getattr(settings, name))
    cfg.period, cfg.lockstep = period, lockstep
    return cfg


def event_dict(event: tuple) -> dict:
    """A loop event (cycle, t, kind, code, value) as the flight recorder writes it."""
    cycle, t, kind, code, value = event
    d: dict = {"cycle": int(cycle), "t": float(t), "event": kind.name.lower()}
    if kind == _core.EventKind.MODE_CHANGE:
        d["mode"] = _core.Mode(code).name.lower()
    elif kind == _core.EventKind.FAULT:
        d["fault"] = _core.Fault(code).name.lower()
    elif kind == _core.EventKind.STARTED:
        d["sched_fifo"] = bool(code)
    elif kind == _core.EventKind.MEASUREMENTS_BACK:
        d["stale_cycles"] = int(value)
    elif kind == _core.EventKind.DEADLINE_MISSED:
        d["late_us"] = round(float(value), 1)
    elif kind == _core.EventKind.ROBOT_SILENT:
        d["silent_s"] = round(float(value), 3)
    return d


def as_rows(records: dict[str, np.ndarray]) -> np.ndarray:
    rows = np.empty(len(records["cycle"]), RECORD_DTYPE)
    for name in RECORD_DTYPE.names or ():
        rows[name] = records[name]
    return rows


def read_records(out: Path) -> np.ndarray:
    """The flight recorder's records (what was drained before the process ended, however it ended)."""
    path = Path(out) / RECORDS_FILE
    return np.fromfile(path, RECORD_DTYPE) if path.exists() else np.empty(0, RECORD_DTYPE)


def read_events(out: Path) -> list[dict]:
    path = Path(out) / EVENTS_FILE
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


@dataclass
class ControlRun:
    ended: str  # "closed" (the robot said goodbye) | "silent" | "stopped"
    stats: dict  # the loop's deadline statistics
    counters: dict
    link: dict  # the UDP interface's counts (measurements)
    realtime: dict
    welcome: dict


class FlightRecorder:
    """Appends the loop's records and events to files as they are drained (flushed each time:
    what was drained survives the process being killed)."""

    def __init__(self, out: Path):
        out.mkdir(parents=True, exist_ok=True)
        self.records = open(out / RECORDS_FILE, "wb")  # noqa: SIM115 (closed in close())
        self.events = open(out / EVENTS_FILE, "w")  # noqa: SIM115
        self.last_t = float("-inf")
        self.cycles = 0

    def drain(self, loop: _core.RealtimeLoop) -> list[dict]:
        records = loop.drain_records()
        if len(records["cycle"]):
            self.records.write(as_rows(records).tobytes())
            self.records.flush()
            self.last_t = float(records["t"][-1])
            self.cycles += len(records["cycle"])
        events = [event_dict(e) for e in loop.drain_events()]
        for e in events:
            self.events.write(json.dumps(e) + "\n")
        self.events.flush()
        return events

    def close(self) -> None:
        self.records.close()
        self.events.close()


def run_control(
    url: str,
    cycle: _core.Cycle,
    period: float,
    settings: LoopSettings,
    out: Path,
    die_at: float | None = None,
    on_event: Callable[[dict], object] | None = None,
) -> ControlRun:
    """Open a session with the robot at ``url`` (whose cycle must be ``period`` s, the cycle's),
    run the loop with ``cycle`` until the robot ends the session or falls silent, writing the
    flight recorder and control.json into ``out``. ``die_at``: kill this process (SIGKILL, no
    goodbye) once the records pass that robot time (s), the fault injection of a dying
    controller. InputError when the robot does not answer; the loop's one-line warning (no
    real-time scheduling) goes to the log."""
    host, port = parse_robot_url(url)
    check_cpu(settings.cpu)
    robot = _core.UdpRobot()
    ok, error = robot.open(host, port, period, settings.connect_timeout)
    if not ok:
        raise InputError(error)
    w = robot.welcome
    loop = _core.RealtimeLoop(robot, cycle, loop_config(settings, w.period_ns * 1e-9))
    recorder = FlightRecorder(out)
    ended = "stopped"
    warned = False

    def drain() -> None:
        nonlocal ended
        for e in recorder.drain(loop):
            if e["event"] in ("robot_closed", "robot_silent"):
                ended = e["event"][len("robot_") :]
            if on_event is not None:
                on_event(e)

    try:
        loop.start()
        while not loop.wait(0.05):
            if not warned and loop.running:
                warned = True
                if loop.realtime["warning"]:
                    log.warning("real-time loop: %s", loop.realtime["warning"])
            drain()
            if die_at is not None and recorder.last_t >= die_at:
                os.kill(os.getpid(), signal.SIGKILL)
        drain()
    finally:
        loop.stop()
        recorder.close()
        robot.close()
    result = ControlRun(
        ended=ended,
        stats=loop.stats(),
        counters=loop.counters(),
        link=robot.stats(),
        realtime=loop.realtime,
        welcome={
            "period_ns": w.period_ns,
            "watchdog_cycles": w.watchdog_cycles,
            "torque_limit": w.torque_limit,
            "has_imu": w.has_imu,
        },
    )
    (out / STATS_FILE).write_text(json.dumps(result.__dict__, indent=2) + "\n")
    return result
