"""Closed loop twin <-> controller at 1 kHz, with the measurement channel between them, logged.

``ClosedLoop.step()`` is the one control cycle every caller runs: ``parasafe run`` (through
``experiments.build.Setup.run``), the offscreen renderer, the live viewer, the soak and the bench.
"""

from __future__ import annotations

from collections import deque
from collections.abc import Callable

import numpy as np

from ..contact.impact import reflected_mass
from ..control.controller import Controller
from ..control.io import Command, Measurement
from ..control.modes import MODE_LIST
from ..model.robot import Robot
from .settings import Channel
from .twin import BODIES, ContactReading, Twin

MODES = tuple(str(m) for m in MODE_LIST)  # log["mode"] holds indices into this

# A contact is "on" while the sensor reads more than this. MuJoCo reports contacts of a few
# micro-newtons while two surfaces separate; the bench's force-torque sensor has a noise floor
# well above 0.05 N.
CONTACT_EPS_N = 0.05


class MeasurementChannel:
    def __init__(self, channel: Channel):
        self.c = channel
        self.queue: deque = deque()
        self.rng = np.random.default_rng(channel.seed + 7919)
        self.last: Measurement | None = None

    def pass_on(self, m: Measurement) -> Measurement:
        self.queue.append(m)
        if len(self.queue) > self.c.delay_cycles + 1:
            self.queue.popleft()
        out = self.queue[0]
        if self.last is not None and self.c.drop_rate > 0 and self.rng.random() < self.c.drop_rate:
            return self.last  # lost: the controller sees the old sample again
        self.last = out
        return out


def point_jacobian(robot: Robot, x: np.ndarray, body: str, point: np.ndarray) -> np.ndarray:
    """(2, 3) Jacobian of the robot point ``point`` (world, m) on ``body`` ("platform" or
    "chain{i}_link{k}") with respect to the platform velocity, at pose x (the robot's own IK):
    the platform point Jacobian for the platform, the link's contact Jacobian (eq. 3b) at the
    point's fraction s along the link axis otherwise."""
    x = np.asarray(x, float)
    if body == "platform":
        c, s = np.cos(x[2]), np.sin(x[2])
        d = np.asarray(point, float) - x[:2]
        r_local = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
        return robot.platform_point_jacobian(x, r_local)
    chain, link = int(body[5]), int(body[-1])
    q = robot.inverse_kinematics(x)
    a = robot.base_joints()[chain - 1] if link == 1 else robot.elbows(q)[chain - 1]
    b = robot.elbows(q)[chain - 1] if link == 1 else robot.coupling_joints(q)[chain - 1]
    ab = b - a
    s_along = float(np.clip((np.asarray(point, float) - a) @ ab / (ab @ ab), 0.0, 1.0))
    return robot.contact_jacobian(q, x, chain, link, s_along)


def first_contact_record(twin: Twin, reading: ContactReading) -> dict[str, np.ndarray]:
    """The touched point at the first contact: body, point (m), normal (unit, the force's direction
    on the obstacle), the point's velocity (m/s) and the robot's reflected mass along the normal (kg,
    contact.impact.reflected_mass with the twin's true parameters)."""
    k = int(np.argmax(np.linalg.norm(reading.forces, axis=1)))
    body, point, f = reading.bodies[k], reading.points[k], reading.forces[k]
    x, xd = twin.true_x(), twin.true_xd()
    J_c = point_jacobian(twin.robot, x, body, point)
    n = f / np.linalg.norm(f)
    M_x = twin.robot.mass_matrix(twin.robot.inverse_kinematics(x), x)
    return {
        "contact_body": np.array(body),
        "contact_point": np.array(point, float),
        "contact_normal": n,
        "contact_point_velocity": J_c @ xd,
        "contact_reflected_mass": np.array(reflected_mass(M_x, J_c, n)),
    }


def no_contact_record() -> dict[str, np.ndarray]:
    """``first_contact_record``'s arrays for a run without contact: NaN, and no body."""
    return {
        "contact_body": np.array(""),
        "contact_point": np.full(2, np.nan),
        "contact_normal": np.full(2, np.nan),
        "contact_point_velocity": np.full(2, np.nan),
        "contact_reflected_mass": np.array(np.nan),
    }


class ClosedLoop:
    """A twin, a controller and the measurement channel between them. ``step()`` is one 1 kHz
    cycle: the controller on the channel's latest sample, then the twin for one cycle under the
    command. ``controller`` may be swapped between cycles (the soak runs a new controller per
    episode on one twin); the channel keeps its state."""

    def __init__(self, twin: Twin, controller: Controller, channel: Channel = Channel()):
        self.twin = twin
        self.controller = controller
        self.bus = MeasurementChannel(channel)
        self.meas: Measurement = self.bus.pass_on(twin.last_measurement)
        self.cmd: Command | None = None

    def step(self) -> Command:
        cmd = self.controller.step(self.meas)
        self.meas = self.bus.pass_on(self.twin.step(cmd.tau))
        self.cmd = cmd
        return cmd

    def run(
        self,
        duration: float,
        progress: Callable[[int, int], object] | None = None,
        on_step: Callable[[int, Twin, Command], object] | None = None,
    ) -> dict[str, np.ndarray]:
        """Run for ``duration`` s of simulated time; returns the time series (one row per cycle).

        Logged: t, x and xd (true pose and velocity), x_est and q_est (controller's FK), x_d,
        F_hat, eps_r_t (the detector's reaction thresholds of the cycle: they follow the commanded
        motion; NaN where no detection ran: in a safe state, or before the detector armed), F_true
        (true external wrench on the platform coordinates), f_contact (per obstacle:
        the force sensor's reading), squeeze (per clamped object), f_body (per obstacle and robot body
        of ``bodies``: the force that body exerts on it), tau, mode (index into MODES),
        closure (loop-closure error, m), the bodies touched and when, and the first contact's
        point record (``first_contact_record``; NaN without a contact). The twin's part of it is
        ``GroundTruthLog``'s.

        ``on_step(k, twin, cmd)``, if given, is called at the end of every cycle: the twin has
        applied ``cmd`` (computed from the sample at t_k) and stands at t_k + dt (viz.render
        draws its frames from it). It must not step the twin.
        """
        twin, controller = self.twin, self.controller
        n = int(round(duration / twin.control_dt))
        truth = GroundTruthLog(twin, n)
        log = truth.log
        for key in ("x_est", "xd_est", "x_d", "F_hat"):
            log[key] = np.zeros((n, 3))
        log["eps_r_t"] = np.full((n, 3), np.nan)
        log["q_est"] = np.zeros((n, 9))
        log["mode"] = np.zeros(n, dtype=np.int8)
        for k in range(n):
            controller = self.controller
            # one row = the state at the sample time t_k and the command computed from that sample
            truth.record(k)
            cmd = self.step()
            log["x_est"][k] = cmd.x
            st = controller.cycle.model
            if st is not None:
                log["q_est"][k] = st.q
                log["xd_est"][k] = st.xd
            log["x_d"][k] = cmd.x_d
            log["F_hat"][k] = cmd.F_hat
            det = controller.cycle.detection
            if det is not None and det.armed and not cmd.mode.is_safe_state:
                log["eps_r_t"][k] = det.eps_r
            log["mode"][k] = cmd.mode.index
            log["tau"][k] = twin.tau_applied
            if on_step is not None:
                on_step(k, twin, cmd)
            if progress is not None and k % 100 == 0:
                progress(k, n)
        return truth.finish()


class GroundTruthLog:
    """What the twin knows at each sample of a run of ``n`` cycles, as ``ClosedLoop.run`` logs it
    (the same rows for the lock-step run and the bridge's twin server): t, x, xd, closure,
    f_contact, squeeze, f_body, F_true (``record``), tau (the torque applied from that sample on: set by
    the caller once applied), the bodies touched and when, and the first contact's point record
    (``finish``)."""

    def __init__(self, twin: Twin, n: int):
        self.twin = twin
        n_ob = len(twin.obstacles)
        self.log: dict[str, np.ndarray] = {k: np.zeros((n, 3)) for k in ("x", "xd", "F_true", "tau")}
        self.log["t"] = np.zeros(n)
        self.log["f_contact"] = np.zeros((n, n_ob))
        self.log["squeeze"] = np.zeros((n, n_ob))
        self.log["f_body"] = np.zeros((n, n_ob, len(BODIES)))
        self.log["closure"] = np.zeros(n)
        self.touched: dict[str, float] = {}
        self.first: dict[str, np.ndarray] | None = None

    def record(self, k: int) -> None:
        """Row k: the twin's state now (at the sample t_k)."""
        twin, log = self.twin, self.log
        log["t"][k] = twin.time
        log["x"][k] = twin.true_x()
        log["xd"][k] = twin.true_xd()
        log["closure"][k] = twin.loop_closure_error()
        if twin.obstacles and twin.data.ncon:
            c = twin.contact()
            log["f_contact"][k] = c.force
            log["squeeze"][k] = c.squeeze
            log["f_body"][k] = c.body_force
            log["F_true"][k] = c.wrench_x
            for b in c.bodies:
                self.touched.setdefault(b, twin.time)
            if self.first is None and c.max_force > CONTACT_EPS_N:
                self.first = first_contact_record(twin, c)

    def finish(self) -> dict[str, np.ndarray]:
        """The log with the touched bodies (in the order they were first touched) and the first contact."""
        log, touched = self.log, self.touched
        bodies = sorted(touched, key=touched.__getitem__)
        log["bodies"] = np.array(BODIES)
        log["touched_bodies"] = np.array(bodies)
        log["touched_times"] = np.array([touched[b] for b in bodies])
        log.update(self.first if self.first is not None else no_contact_record())
        return log
