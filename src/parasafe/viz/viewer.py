"""The interactive MuJoCo viewer with the controller running live: push the robot with the mouse.

``LiveRun`` is a scenario's twin and controller stepped at the wall clock's pace (the
loop body of ``parasafe view``, usable without a window). ``view`` opens
``mujoco.viewer.launch_passive`` on the twin's own ``MjModel``/``MjData`` and, at every
viewer frame, steps the 1 kHz loop up to the wall clock and calls ``handle.sync()``.

How a mouse push reaches the physics: double-click a body to select it, then
Ctrl + right-drag pulls it (Ctrl + left-drag twists it). In passive mode the viewer's
``sync()`` clears ``data.xfrc_applied`` and writes the perturbation spring's force
there (``mujoco.mjv_applyPerturbForce``, stiffness ``visual.map.stiffness``, see
sim.builder). The twin steps that same ``MjData`` with ``mj_step``, which applies
``xfrc_applied`` at every physics step until the next ``sync()``. The controller only
sees it through the motor currents and encoders, like a person's push on the bench.
"""

from __future__ import annotations

import os
import signal
import threading
import time

import numpy as np

from ..sim.runner import ClosedLoop
from .render import RenderError

KEY_BACKSPACE = 259  # GLFW key code: restart the scenario
MAX_CYCLES_PER_FRAME = 100  # at most 0.1 s of simulated time per viewer frame (slower than real time: it lags)
FRAME_S = 1.0 / 60.0


class LiveRun:
    """A scenario's closed loop (``experiments.build``), one 1 kHz cycle at a time, reporting mode changes."""

    def __init__(self, scenario, model_dir=None, report=print):
        from ..experiments.build import build
        from ..experiments.scenario import Scenario, load_scenario

        if not isinstance(scenario, Scenario):
            scenario = load_scenario(scenario)
        self.scenario = scenario
        self.model_dir = model_dir
        self.report = report or (lambda msg: None)
        self.setup = setup = build(scenario, model_dir=model_dir)
        self.twin, self.obstacle, self.channel = setup.twin, setup.obstacle, setup.channel
        self._new_loop(setup.controller)

    @property
    def controller(self):
        return self.loop.controller

    @property
    def cmd(self):
        return self.loop.cmd

    def _new_loop(self, controller) -> None:
        self.loop = ClosedLoop(self.twin, controller, self.channel)
        self.mode = controller.mode
        self._detected = False
        self._last_time = self.twin.time
        self.restarted = False

    def restart(self) -> None:
        """Back to the scenario's start: same MjModel/MjData (the viewer keeps them), a fresh controller."""
        controller = self.setup.controller_for(self.setup.task)
        self.twin.reset(self.scenario.start)
        self._new_loop(controller)
        self.restarted = True
        self.report(f"t = {self.twin.time:7.3f} s  restart: {self.scenario.name}")

    def step(self) -> None:
        """One control cycle (``ClosedLoop.step``), then a line for a detection or a mode change."""
        t = self.loop.meas.t  # the sample this cycle's command is computed from
        cmd = self.loop.step()
        ev = self.controller.events
        if not self._detected and ev.detection_s is not None:
            self._detected = True
            self.report(
                f"t = {ev.detection_s:7.3f} s  contact detected, |F_hat| = {np.linalg.norm(cmd.F_hat[:2]):.1f} N"
            )
        if cmd.mode != self.mode:
            what = f" ({ev.reaction})" if cmd.mode == "reaction" and ev.reaction else ""
            if ev.classification is not None and cmd.mode == "reaction":
                what += f", classified as {_describe(ev.classification)}"
            if cmd.fault:
                what += f", fault: {cmd.fault}"
            self.report(f"t = {t:7.3f} s  mode {self.mode} -> {cmd.mode}{what}")
            self.mode = cmd.mode
        self._last_time = self.twin.time

    def advance(self, sim_until: float, max_cycles: int = MAX_CYCLES_PER_FRAME) -> int:
        """Step until the twin's time reaches ``sim_until`` (at most ``max_cycles``); returns the cycles run."""
        if self.twin.time < self._last_time - 1e-9:  # someone reset the MjData (the viewer's Reset)
            self.restart()
            return 0
        n = 0
        while self.twin.time < sim_until - 1e-9 and n < max_cycles:
            self.step()
            n += 1
        return n

    def status(self) -> tuple[str, str]:
        """(labels, values) for the viewer's text overlay."""
        F = 0.0 if self.cmd is None else float(np.linalg.norm(self.cmd.F_hat[:2]))
        reading = self.twin.contact() if (self.twin.obstacles and self.twin.data.ncon) else None
        f_c = reading.max_force if reading is not None else 0.0
        ev = self.controller.events
        labels = "scenario\ntime\nmode\nobserver |F|\ncontact force\ndetected at"
        values = f"{self.scenario.name}\n{self.twin.time:.3f} s\n{self.mode}\n{F:.1f} N\n{f_c:.1f} N\n" + (
            "-" if ev.detection_s is None else f"{ev.detection_s:.3f} s"
        )
        return labels, values


def _describe(c) -> str:
    kind = "clamping" if getattr(c, "clamping", False) else "collision"
    chain = getattr(c, "chain", None)
    return kind + (f" (chain {chain})" if chain else "")


def display_problem() -> str | None:
    """Why no window can open here, or None."""
    if (
        os.name == "posix"
        and not os.environ.get("DISPLAY")
        and not os.environ.get("WAYLAND_DISPLAY")
        and os.uname().sysname != "Darwin"
    ):
        return (
            "parasafe view needs a display (DISPLAY is not set); on a headless machine use "
            "`parasafe render SCENARIO --out FILE.mp4` instead"
        )
    return None


def view(scenario, model_dir=None, realtime: float = 1.0, report=print) -> None:
    """Open the viewer on a live run of ``scenario``; returns when the window is closed."""
    problem = display_problem()
    if problem:
        raise RenderError(problem)
    if not (np.isfinite(realtime) and 0.01 <= realtime <= 10):
        raise RenderError(f"realtime factor must be in [0.01, 10], got {realtime!r}")
    import mujoco
    import mujoco.viewer

    # launch_passive initialises GLFW in its own thread and would wait forever if that failed
    if not mujoco.viewer.glfw.init():
        raise RenderError(
            "parasafe view could not open a window (GLFW failed to initialise on "
            f"DISPLAY={os.environ.get('DISPLAY', '')!r})"
        )
    live = LiveRun(scenario, model_dir, report)
    restart = {"requested": False}

    def on_key(key: int) -> None:
        if key == KEY_BACKSPACE:
            restart["requested"] = True

    # Ctrl+C in the terminal ends the loop between frames (a KeyboardInterrupt raised inside
    # the viewer's sync can leave its render thread hanging at exit)
    stop = {"requested": False}
    previous = None
    if threading.current_thread() is threading.main_thread():
        previous = signal.signal(signal.SIGINT, lambda *_: stop.update(requested=True))
    try:
        _view_loop(live, restart, stop, on_key, realtime, report)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def _view_loop(live: LiveRun, restart: dict, stop: dict, on_key, realtime: float, report) -> None:
    import mujoco
    import mujoco.viewer

    twin = live.twin
    report(f"{live.scenario.name}: {live.scenario.description or ''}".rstrip(": "))
    report(
        "double-click a body to select it, Ctrl + right-drag to push it; Backspace restarts; "
        "close the window (or Ctrl+C) to quit"
    )
    # no right-hand panel: its control sliders would fight the controller, which writes ctrl every cycle
    before = set(threading.enumerate())
    with mujoco.viewer.launch_passive(twin.model, twin.data, key_callback=on_key, show_right_ui=False) as handle:
        viewer_threads = [t for t in threading.enumerate() if t not in before]
        with handle.lock():
            cam = handle.cam
            cam.type = mujoco.mjtCamera.mjCAMERA_FREE
            cam.lookat[:] = [0.0, 0.0, 0.0]
            cam.distance = 2.3
            cam.elevation = -90.0
            cam.azimuth = 90.0  # x to the right, y up: as the "top" camera
            handle.opt.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] = True
            handle.opt.flags[mujoco.mjtVisFlag.mjVIS_PERTFORCE] = True
        wall0, sim0 = time.perf_counter(), twin.time
        lagging = False
        while handle.is_running() and not stop["requested"]:
            frame_start = time.perf_counter()
            with handle.lock():
                if restart["requested"]:
                    restart["requested"] = False
                    live.restart()
                if live.restarted:
                    live.restarted = False
                    wall0, sim0 = frame_start, twin.time
                target = sim0 + (frame_start - wall0) * realtime
                live.advance(target)  # restarts by itself if the viewer reset the MjData
                if target - twin.time > 0.2:  # slower than real time: resynchronise, say it once
                    if not lagging:
                        report("note: the twin runs slower than real time on this machine; the viewer slows down")
                        lagging = True
                    wall0, sim0 = frame_start, twin.time
            labels, values = live.status()
            handle.set_texts((None, mujoco.mjtGridPos.mjGRID_TOPLEFT, labels, values))
            handle.sync()
            rest = FRAME_S - (time.perf_counter() - frame_start)
            if rest > 0:
                time.sleep(rest)
    # Let the viewer's render thread finish and free its window before the interpreter exits:
    # GLFW's atexit terminate() racing a live render loop crashes or hangs the process.
    for t in viewer_threads:
        t.join(timeout=5.0)
