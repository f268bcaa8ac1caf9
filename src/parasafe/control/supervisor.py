"""Safety supervisor: every fault leads to a defined safe state and a reason code, never a bad torque.

Safe states (docs/controller_api.md, "Safe states"); the controller updates the model from every
new measurement in each of them, so they act on the robot as it moves now:
- ``safe_zero_g``: F_m = g_x - M_x xd / zero_g_damping_s: the robot yields to any force, and a free
  platform's velocity decays with that time constant (it stops within speed x zero_g_damping_s);
- ``safe_brake``: joint-space damping to standstill, tau = g + (-D_brake qd_a); used where
  zero-g is unsafe because the robot would coast on into a singularity, a limit or
  another chain. While braking, an elbow the quasi-static path finds loaded is released: the
  brake yields instead and adds the estimated contact wrench (``safe_torque``), never towards a
  limit the robot is near;
- ``safe_torque_off``: tau = 0, when the sensors themselves cannot be trusted (a brake
  would act on garbage). On the horizontal bench this equals zero-g without damping.

In zero-g and the brake a virtual wall (``wall_torque``) pushes back, motor-limited, within a band
inside the workspace and the active joints' trip values; the type-II singularity (about phi = 48
deg) lies beyond the |phi| limit it holds. Without a model (the forward kinematics failed) both
damp the measured motor velocities alone, tau = -D_brake qd_a (the controller logs it).

A trip latches until ``reset``. Reason codes are the members of ``Fault``.
"""

from __future__ import annotations

import logging
from enum import StrEnum

import numpy as np

from .. import _core
from ..errors import InputError
from ..model.robot import ModelState, Robot, update_error
from ..model.validation import as_number
from .impedance import zero_g_force
from .io import Command, ImuSample, Measurement
from .modes import Mode
from .settings import SupervisorSettings

log = logging.getLogger("parasafe.supervisor")


class Fault(StrEnum):
    """Reason codes of a trip (``Command.fault``, metrics.json ``fault``)."""

    MEASUREMENT_NONFINITE = "measurement_nonfinite"
    MEASUREMENT_RANGE = "measurement_range"
    ENCODER_JUMP = "encoder_jump"
    STALE_MEASUREMENT = "stale_measurement"
    FK_FAILED = "fk_failed"
    SINGULARITY = "singularity"
    SINGULARITY_TYPE1 = "singularity_type1"
    SINGULARITY_TYPE2 = "singularity_type2"
    JOINT_LIMIT = "joint_limit"
    WORKSPACE_LIMIT = "workspace_limit"
    SELF_COLLISION = "self_collision"
    TORQUE_LIMIT = "torque_limit"
    TORQUE_NONFINITE = "torque_nonfinite"
    OVERRUN = "overrun"
    IMU_MISSING = "imu_missing"
    IMU_INVALID = "imu_invalid"
    IMU_NONFINITE = "imu_nonfinite"
    IMU_STALE = "imu_stale"


class MeasurementCheck(StrEnum):
    """What ``Supervisor.check_measurement`` found in one sample (the core's ``_core.MeasurementCheck``)."""

    NEW = "new"  # a new sample that passed every check
    STALE = "stale"  # no new sample (the same sequence number): the last command is repeated
    FAULT = "fault"  # the supervisor has tripped, on this sample or before (``Supervisor.reason``)


_SENSORS = (Fault.MEASUREMENT_NONFINITE, Fault.MEASUREMENT_RANGE, Fault.ENCODER_JUMP, Fault.STALE_MEASUREMENT)
_LIMITS = (
    Fault.FK_FAILED,
    Fault.SINGULARITY,
    Fault.SINGULARITY_TYPE1,
    Fault.SINGULARITY_TYPE2,
    Fault.JOINT_LIMIT,
    Fault.WORKSPACE_LIMIT,
    Fault.SELF_COLLISION,
)
# An IMU fault blinds the estimator that uses it, while encoders and model still hold: stop the
# motion (brake to standstill), as for a limit.
_IMU = (Fault.IMU_MISSING, Fault.IMU_INVALID, Fault.IMU_NONFINITE, Fault.IMU_STALE)
SAFE_STATE: dict[Fault, Mode] = {
    **{f: Mode.SAFE_TORQUE_OFF for f in _SENSORS},
    **{f: Mode.SAFE_BRAKE for f in _LIMITS + _IMU},
    **{f: Mode.SAFE_ZERO_G for f in (Fault.TORQUE_LIMIT, Fault.TORQUE_NONFINITE, Fault.OVERRUN)},
}


# N, N, Nm: the most of the estimated contact wrench the brake adds to release a squeeze (the
# estimate of a 60 N squeeze is 15-25 N on the bench's poses; a larger one is not a squeeze)
RELEASE_MAX = np.array([20.0, 20.0, 2.0])


def _is_real(x: object) -> bool:
    """A real scalar (Python or NumPy number, not bool)."""
    return not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, float, np.integer, np.floating))


def _is_integer(x: object) -> bool:
    return not isinstance(x, (bool, np.bool_)) and isinstance(x, (int, np.integer))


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


def core_trip_message(trip: _core.Trip) -> str:
    """The message of a trip of the compiled supervisor (parasafe._core.Supervisor.trip_record, which
    holds the fault and the numbers), in the text this module's Supervisor gives it. Non-numbers in
    a measurement (its imu_invalid, and the type errors it reports as measurement_range) never
    reach the typed core measurement, so they have no core message."""
    f, d = Fault[trip.fault.name], trip
    if f in (Fault.MEASUREMENT_NONFINITE, Fault.MEASUREMENT_RANGE):
        arrays = f"qa={d.qa}, qp={d.qp}, tau={d.tau}"
        return arrays if f == Fault.MEASUREMENT_RANGE else f"t={d.t}, {arrays}"
    if f == Fault.ENCODER_JUMP:
        return f"qa jumped by {np.rad2deg(d.value):.2f} deg in one cycle"
    if f == Fault.STALE_MEASUREMENT:
        return f"{int(d.value)} cycles without new data"
    if f in (Fault.SINGULARITY, Fault.FK_FAILED):  # the failed model's own error (Controller.step)
        q = np.zeros(9)
        q[0::3], q[1::3] = d.qa, d.qp
        return str(update_error(d.status, d.qa, d.x, q, d.fk_step, d.value, d.value))
    if f == Fault.SINGULARITY_TYPE1:
        return f"|sin qp| = {d.value:.3f} < {d.limit}"
    if f == Fault.SINGULARITY_TYPE2:
        return f"type-II measure {d.value:.3f} < {d.limit}"
    if f == Fault.JOINT_LIMIT:
        return f"qa = {np.rad2deg(d.qa).round(2).tolist()} deg"
    if f == Fault.WORKSPACE_LIMIT:
        x, xy, phi = d.x, d.x_limit[0], d.x_limit[2]
        return (
            f"x = {x[0]:.4f} m, y = {x[1]:.4f} m, phi = {np.rad2deg(x[2]):.2f} deg beyond the "
            f"workspace |x|, |y| <= {xy} m, |phi| <= {np.rad2deg(phi):.1f} deg"
        )
    if f == Fault.SELF_COLLISION:
        return f"chains {d.value * 100:.1f} cm apart"
    if f == Fault.TORQUE_NONFINITE:
        return f"tau = {d.tau}"
    if f == Fault.TORQUE_LIMIT:
        return f"tau = {np.round(d.tau, 2).tolist()} Nm beyond {d.limit} Nm"
    if f == Fault.OVERRUN:
        return f"cycle took {d.value * 1e6:.0f} us"
    if f == Fault.IMU_MISSING:
        return f"the estimator uses the platform IMU, but none for {d.value * 1e3:.1f} ms"
    if f == Fault.IMU_NONFINITE:
        return f"IMU t={d.imu.t}, acc={d.imu.acc}, gyro={d.imu.gyro}"
    if f == Fault.IMU_STALE:
        return f"newest IMU sample is {d.value * 1e3:.1f} ms old"
    return ""
