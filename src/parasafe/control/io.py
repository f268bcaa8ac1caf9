"""What crosses the boundary between the robot (or its twin) and the controller, once per cycle."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from .modes import MODE_LIST, Mode


@dataclass
class ImuSample:
    """One reading of a platform IMU (accelerometer + gyroscope), as delivered on the bus.

    The sensor frame is fixed to the platform (its mounting: ``EstimatorSettings.fusion``). The
    accelerometer reads the specific force, the acceleration minus gravity: a sensor at rest on
    the horizontal bench reads +9.81 m/s^2 along its z axis.
    """

    t: float  # s, the instant the sample was taken (sensor clock aligned to the bus clock)
    seq: int  # sample counter: a repeated value means no new sample arrived this cycle
    acc: np.ndarray  # (3,) m/s^2, specific force in the sensor frame
    gyro: np.ndarray  # (3,) rad/s, angular velocity in the sensor frame


@dataclass
class Measurement:
    """Raw sensor readings of one 1 kHz cycle, as the bench's EtherCAT bus delivers them.

    Velocities are not measured: the controller differentiates the encoders
    (control.filters.VelocityEstimator), as on the bench. ``imu`` is optional: a robot without a
    platform IMU leaves it None, which only an estimator that uses the IMU refuses (a supervisor trip).
    """

    t: float  # s, time stamp of the sample
    seq: int  # sample counter; a repeated value means no new data arrived
    qa: np.ndarray  # (3,) rad, active joint encoders
    qp: np.ndarray  # (3,) rad, passive elbow encoders
    tau: np.ndarray  # (3,) Nm, motor torque read back from the drive currents
    imu: ImuSample | None = None  # platform IMU, if the robot has one (only the fusion estimator needs it)


@dataclass
class Command:
    """The controller's output of one cycle, and what it knew when it computed it."""

    tau: np.ndarray  # (3,) Nm motor torques: always finite and within the motor limit
    mode: Mode  # control.modes.Mode: task | reaction | zero_g | safe_zero_g | safe_brake | safe_torque_off
    x: np.ndarray  # (3,) platform pose from the forward kinematics
    x_d: np.ndarray  # (3,) desired pose
    F_hat: np.ndarray  # (3,) estimated external wrench (environment on robot)
    fault: str | None = None  # supervisor reason code, once tripped


def core_measurement(m: Measurement, with_imu: bool = True) -> _core.Measurement:
    """``m`` as the compiled cycle (and the bridge's codec) takes it (``with_imu`` False: without its IMU sample)."""
    out = _core.Measurement()
    out.t, out.seq, out.qa, out.qp, out.tau = m.t, m.seq, m.qa, m.qp, m.tau
    if with_imu and m.imu is not None:
        imu = _core.ImuSample()
        imu.t, imu.seq, imu.acc, imu.gyro = m.imu.t, m.imu.seq, m.imu.acc, m.imu.gyro
        out.has_imu, out.imu = True, imu
    return out


def command_from_core(c: _core.Command) -> Command:
    """The compiled cycle's command as a ``Command``."""
    fault = None if c.fault == _core.Fault.NONE else c.fault.name.lower()
    tau, x, x_d, F_hat = c.rows()  # a fresh array: the views outlive the core's next cycle
    return Command(tau, MODE_LIST[int(c.mode)], x, x_d, F_hat, fault)
