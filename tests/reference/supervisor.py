"""The safety supervisor as Python ran it before the core (src/core/supervisor.cpp) replaced it
(control/supervisor.py states the rules): the reference the core is compared with."""

from __future__ import annotations

import logging

import numpy as np

from parasafe.control.controller import _is_integer, _is_real
from parasafe.control.impedance import zero_g_force
from parasafe.control.io import Command, ImuSample, Measurement
from parasafe.control.modes import Mode
from parasafe.control.settings import SupervisorSettings
from parasafe.control.supervisor import RELEASE_MAX, SAFE_STATE, Fault, MeasurementCheck
from parasafe.errors import InputError
from parasafe.model.robot import ModelState, Robot
from parasafe.model.validation import as_number

log = logging.getLogger("parasafe.control")


class Supervisor:
    def __init__(self, robot: Robot, settings: SupervisorSettings = SupervisorSettings(), dt: float = 1e-3):
        """Checks for ``robot`` every cycle of ``dt`` (s) with the thresholds ``settings``."""
        if not isinstance(robot, Robot):
            raise InputError(f"robot must be a parasafe.Robot, got {robot!r}")
        if not isinstance(settings, SupervisorSettings):
            raise InputError(f"settings must be SupervisorSettings, got {settings!r}")
        self.robot = robot
        self.s = settings
        self.dt = as_number(dt, "dt (s)", low=0, low_open=True)
        self.lo, self.hi = robot.params.active_limits
        self.reset()

    def reset(self) -> None:
        self.reason: Fault | None = None
        self.safe_state: Mode | None = None
        self.trip_s: float | None = None
        self.message = ""
        self.overruns = 0
        self.stale = 0
        self._last_seq: int | None = None
        self._last_qa: np.ndarray | None = None
        self._imu_t: float | None = None  # s: the newest IMU sample's time stamp (the first sample's t before one)
        self.last_command: Command | None = None

    @property
    def tripped(self) -> bool:
        return self.reason is not None

    def trip(self, reason: Fault | str, t: float, message: str = "") -> Fault:
        if self.reason is None:
            reason = Fault(reason)
            self.reason, self.safe_state, self.trip_s, self.message = reason, SAFE_STATE[reason], t, message
            log.warning("supervisor trip at t=%.3f s: %s -> %s. %s", t, reason, self.safe_state, message)
        return self.reason

    # -------------------------------------------------------------- checks
    def _failed(self, reason: Fault | str, t: float, message: str) -> MeasurementCheck:
        self.trip(reason, t, message)
        return MeasurementCheck.FAULT

    def check_measurement(self, m: Measurement, imu_required: bool = False) -> MeasurementCheck:
        """Stale, non-finite, out-of-range or jumping sensor data; with ``imu_required`` (the
        estimator uses the platform IMU) also a missing, malformed, non-finite or stale IMU sample.
        Without it the IMU sample is not looked at."""
        s = self.s
        # time stamp and sequence number first: they decide what the sample is (a non-number
        # here must trip, not raise, and the trip is logged at a number or NaN)
        t = float(m.t) if _is_real(m.t) else float("nan")
        if not _is_integer(m.seq):
            return self._failed("measurement_range", t, f"sequence number must be an integer, got {m.seq!r}")
        if not _is_real(m.t):
            return self._failed("measurement_range", t, f"time stamp must be a number, got {m.t!r}")
        if self._last_seq is not None and m.seq == self._last_seq:
            self.stale += 1
            if self.stale > s.max_stale_cycles:
                return self._failed("stale_measurement", t, f"{self.stale} cycles without new data")
            return MeasurementCheck.STALE
        self.stale = 0
        self._last_seq = m.seq
        try:
            parts = [np.asarray(a) for a in (m.qa, m.qp, m.tau)]
            ok = all(p.shape == (3,) and p.dtype.kind in "iuf" for p in parts)
            v = np.concatenate(parts).astype(float) if ok else None
        except (TypeError, ValueError):
            v = None
        if v is None:
            return self._failed("measurement_range", t, "measurement arrays must be numbers of shape (3,)")
        if not (np.isfinite(t) and np.isfinite(v).all()):
            return self._failed("measurement_nonfinite", t, f"t={m.t}, qa={m.qa}, qp={m.qp}, tau={m.tau}")
        a = np.abs(v)
        if a[:6].max() > np.pi or a[6:].max() > s.torque_readback_factor * self.robot.params.torque_limit:
            return self._failed("measurement_range", t, f"qa={m.qa}, qp={m.qp}, tau={m.tau}")
        if self._last_qa is not None:
            jump = np.abs(v[:3] - self._last_qa).max()
            if jump > s.encoder_jump:
                return self._failed("encoder_jump", m.t, f"qa jumped by {np.rad2deg(jump):.2f} deg in one cycle")
        self._last_qa = v[:3]
        if imu_required and self.check_imu(getattr(m, "imu", None), t) is not None:
            return MeasurementCheck.FAULT
        return MeasurementCheck.NEW

    def check_imu(self, imu: ImuSample | None, t: float) -> Fault | None:
        """The platform IMU sample of the measurement at ``t``: numbers of shape (3,), finite, and
        taken at most ``imu_max_age_s`` before ``t``. A measurement without one is bridged (the
        fusion filters the cycle on the encoders alone) while the newest sample seen, or before
        any the first measurement, is at most ``imu_max_age_s`` old."""
        if imu is None:
            if self._imu_t is None:
                self._imu_t = t
            age = t - self._imu_t
            if not age <= self.s.imu_max_age_s:
                return self.trip(
                    "imu_missing", t, f"the estimator uses the platform IMU, but none for {age * 1e3:.1f} ms"
                )
            return None
        try:
            parts = [np.asarray(a) for a in (imu.acc, imu.gyro)]
            ok = all(p.shape == (3,) and p.dtype.kind in "iuf" for p in parts) and _is_real(imu.t)
        except (TypeError, ValueError, AttributeError):
            ok = False
        if not ok:
            return self.trip("imu_invalid", t, "IMU sample must have a time stamp and acc, gyro of shape (3,)")
        if not (np.isfinite(float(imu.t)) and all(np.isfinite(p).all() for p in parts)):
            return self.trip("imu_nonfinite", t, f"IMU t={imu.t}, acc={imu.acc}, gyro={imu.gyro}")
        age = t - float(imu.t)
        self._imu_t = float(imu.t) if self._imu_t is None else max(self._imu_t, float(imu.t))
        if age > self.s.imu_max_age_s:
            return self.trip("imu_stale", t, f"newest IMU sample is {age * 1e3:.1f} ms old")
        return None

    def check_state(self, st: ModelState, t: float) -> Fault | None:
        """Singularities, joint and workspace limits, distance between chains."""
        violation = self.state_violation(st)
        return None if violation is None else self.trip(violation[0], t, violation[1])

    def state_violation(self, st: ModelState) -> tuple[Fault, str] | None:
        """(reason, message) of the first limit ``st`` violates, or None; trips nothing (a planner
        checks a planned path with it before running)."""
        s = self.s
        if st.type1.min() < s.type1_min:
            return Fault.SINGULARITY_TYPE1, f"|sin qp| = {st.type1.min():.3f} < {s.type1_min}"
        if st.type2 < s.type2_min:
            return Fault.SINGULARITY_TYPE2, f"type-II measure {st.type2:.3f} < {s.type2_min}"
        qa = st.qa
        if np.any(qa < self.lo + s.joint_limit_margin) or np.any(qa > self.hi - s.joint_limit_margin):
            return Fault.JOINT_LIMIT, f"qa = {np.rad2deg(qa).round(2).tolist()} deg"
        if abs(st.x[0]) > s.workspace_xy or abs(st.x[1]) > s.workspace_xy or abs(st.x[2]) > s.workspace_phi:
            return Fault.WORKSPACE_LIMIT, (
                f"x = {st.x[0]:.4f} m, y = {st.x[1]:.4f} m, phi = {np.rad2deg(st.x[2]):.2f} deg beyond the "
                f"workspace |x|, |y| <= {s.workspace_xy} m, |phi| <= {np.rad2deg(s.workspace_phi):.1f} deg"
            )
        d = self.chain_distance(st)
        if d < s.chain_distance_min:
            return Fault.SELF_COLLISION, f"chains {d * 100:.1f} cm apart"
        return None

    def chain_distance(self, st: ModelState) -> float:
        """Smallest distance (m) between link axes of two different chains."""
        return self.robot.chain_distance(st)

    def check_torque(self, tau: np.ndarray, st: ModelState, t: float, qd_a: np.ndarray) -> np.ndarray:
        """The commanded torque, or the safe state's torque when it is non-finite or beyond the limit."""
        lim = self.robot.params.torque_limit
        if not np.all(np.isfinite(tau)):
            self.trip("torque_nonfinite", t, f"tau = {tau}")
        elif np.any(np.abs(tau) > lim):
            self.trip("torque_limit", t, f"tau = {np.round(tau, 2).tolist()} Nm beyond {lim} Nm")
        if self.tripped:
            return self.safe_torque(st, qd_a)
        return tau

    def check_overrun(self, duration_s: float, cmd: Command) -> None:
        self.last_command = cmd
        if duration_s > self.s.cycle_budget_s:
            self.overruns += 1
            if self.s.overrun == "trip":
                self.trip("overrun", float("nan"), f"cycle took {duration_s * 1e6:.0f} us")

    # ------------------------------------------------------------ actions
    def safe_torque(self, st: ModelState | None, qd_a: np.ndarray, release: np.ndarray | None = None) -> np.ndarray:
        """Torque of the current safe state; finite and within the motor limit by construction.

        ``release`` (safe_brake only): the estimated contact wrench F^ while the quasi-static path
        finds an elbow loaded (until its torque is back below the squeeze's onset). Braking then
        yields instead: a fifth of the damping (``release_damping``), and the motors add F^, so the
        robot gives way to the squeeze as if its drives had no friction; the push vanishes with the squeeze, whose
        stored energy is small (a 20 N squeeze of a hand held at 1 N/mm: 0.2 J). Measured: with the
        brake's damping the robot yields at a few cm/s and a held hand's 18 N squeeze is still 7 N
        1.6 s after the trip. Braking never holds a squeeze."""
        lim = self.robot.params.torque_limit
        tau = np.zeros(3)
        if self.safe_state not in (Mode.SAFE_ZERO_G, Mode.SAFE_BRAKE):
            return tau
        # the model, where its gravity and Jacobian can be used
        model = st if st is not None and np.all(np.isfinite(st.g)) and np.all(np.isfinite(st.J_xqa)) else None
        qd_ok = bool(np.all(np.isfinite(qd_a)))
        if model is None:  # no model: damp the measured motor velocities alone
            tau = -self.s.brake_damping * qd_a if qd_ok else tau
            return np.clip(np.where(np.isfinite(tau), tau, 0.0), -lim, lim)
        if self.safe_state == Mode.SAFE_ZERO_G:
            F = zero_g_force(model, self.s.zero_g_damping_s)
        else:
            F = model.g.copy()
        releasing = False
        if self.safe_state == Mode.SAFE_BRAKE and release is not None and np.all(np.isfinite(release)):
            releasing = True
            F = F + self.toward_inside(model.x, np.clip(release, -RELEASE_MAX, RELEASE_MAX))
        F_wall, tau_wall = self.wall(model, qd_a if qd_ok else np.zeros(3))
        tau = model.J_xqa.T @ (F + F_wall) + tau_wall
        if self.safe_state == Mode.SAFE_BRAKE and qd_ok:
            tau = tau - (self.s.release_damping if releasing else self.s.brake_damping) * qd_a
        tau = np.where(np.isfinite(tau), tau, 0.0)
        return np.clip(tau, -lim, lim)

    def _band(self, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(how deep x is in the wall's band, per axis x, y, phi (0 outside it), the outward sign)."""
        s = self.s
        limit = np.array([s.workspace_xy, s.workspace_xy, s.workspace_phi])
        band = np.array([s.wall_band_xy, s.wall_band_xy, s.wall_band_phi])
        depth = np.maximum(band - (limit - np.abs(x)), 0.0)
        return depth, np.where(x < 0.0, -1.0, 1.0)

    def toward_inside(self, x: np.ndarray, F: np.ndarray) -> np.ndarray:
        """``F`` without the components that push the platform outward where it is in the wall's band:
        a yielding brake never moves the robot towards a limit it is near."""
        depth, out = self._band(x)
        return np.where((depth > 0.0) & (F * out > 0.0), 0.0, F)

    def wall(self, st: ModelState, qd_a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The virtual wall: (the wrench on x, y, phi, the torques at the active joints) that push
        ``st`` back inside, a spring on how deep it is in the band (``wall_band_*``) and, while it
        moves outward, critical damping 2 sqrt(K M_jj) (at a joint: brake_damping on the measured
        ``qd_a``); zero away from the limits. The motor limit
        caps it (``safe_torque``'s clip): a motor-limited push back."""
        s = self.s
        depth, out = self._band(st.x)
        K = np.asarray(s.wall_stiffness)
        outward = (depth > 0.0) & (st.xd * out > 0.0)
        F = -K * depth * out - np.where(outward, 2.0 * np.sqrt(K * np.diag(st.M)), 0.0) * st.xd
        lo, hi = self.lo + s.joint_limit_margin + s.wall_band_joint, self.hi - s.joint_limit_margin - s.wall_band_joint
        qa, qd = st.qa, qd_a
        tau = s.wall_joint_stiffness * (np.maximum(lo - qa, 0.0) - np.maximum(qa - hi, 0.0))
        tau = tau - np.where(((qa < lo) & (qd < 0.0)) | ((qa > hi) & (qd > 0.0)), s.brake_damping, 0.0) * qd
        return F, tau
