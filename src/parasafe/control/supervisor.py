"""Safety supervisor: every fault leads to a defined safe state and a reason code, never a bad torque.
It runs in the core (src/core/supervisor.cpp); here are its rules, reason codes and safe states.

Safe states (docs/controller_api.md, "Safe states"); the controller updates the model from every
new measurement in each of them, so they act on the robot as it moves now:
- ``safe_zero_g``: F_m = g_x - M_x xd / zero_g_damping_s: the robot yields to any force, and a free
  platform's velocity decays with that time constant (it stops within speed x zero_g_damping_s);
- ``safe_brake``: joint-space damping to standstill, tau = g + (-D_brake qd_a); used where
  zero-g is unsafe because the robot would coast on into a singularity, a limit or
  another chain. While braking, an elbow the quasi-static path finds loaded is released: the
  brake yields instead and adds the estimated contact wrench, never towards a
  limit the robot is near;
- ``safe_torque_off``: tau = 0, when the sensors themselves cannot be trusted (a brake
  would act on garbage). On the horizontal bench this equals zero-g without damping.

In zero-g and the brake a virtual wall pushes back, motor-limited, within a band
inside the workspace and the active joints' trip values; the type-II singularity (about phi = 48
deg) lies beyond the |phi| limit it holds. Without a model (the forward kinematics failed) both
damp the measured motor velocities alone, tau = -D_brake qd_a (the controller logs it).

A trip latches until ``Controller.reset``. Reason codes are the members of ``Fault``.
"""

from __future__ import annotations

from enum import StrEnum

import numpy as np

from .. import _core
from ..model.robot import update_error
from .modes import Mode
from .settings import SupervisorSettings

__all__ = ["SAFE_STATE", "Fault", "MeasurementCheck", "SupervisorSettings", "core_trip_message"]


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
    """What the supervisor's measurement check found in one sample (the core's ``_core.MeasurementCheck``)."""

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
