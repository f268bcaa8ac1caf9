"""Estimators of the external wrench on the platform coordinates: their design, behind one interface.

Every estimator's design is an object with ``name``, ``uses_imu``, its gains and its responses
(``wrench_response``, ``model_error_response``: per axis the discrete transfer function from a
wrench to the estimate, which calibration and the soak use). The compiled core runs the estimator
once per control cycle (src/core/momentum.cpp, kalman.cpp, fusion.cpp; ``control.Controller``
steps it) on the model state of the cycle (M_x, C_x, g_x, F_fr,x, the measured pose and velocity),
the motor wrench ``F_m = J_xqa^-T tau`` from the measured motor torques, the time since the
previous cycle (more than one cycle after lost frames), the platform IMU sample and the
measurement's time stamp; ``control.core_config.estimator_gains`` fills its config from the design.
The controller and the planner do not know which estimator runs: ``make_estimator`` builds the
design the settings name.

- ``momentum``: the paper's generalized-momentum observer, eq. (9)-(10); first-order error
  dynamics, time constant 1/k_o per axis.
- ``kalman``: a steady-state Kalman filter on the generalized momentum with the wrench as a random
  walk; second-order error dynamics F^'' + K1 F^' + K2 F^ = K2 F_ext.
- ``fusion``: a kinematic Kalman filter on the FK pose and a platform IMU (accelerometer, gyro);
  F^ = M_x a^ + C_x xd + g_x + F_fr,x - F_m, late by the IMU's latency.

Each comes with the detection thresholds it was tuned for (``default_thresholds``): the noise floor
of its estimate in free motion and the model error that grows with the commanded motion. The
settings and those thresholds are declared in ``control.settings`` (re-exported here).
"""

from __future__ import annotations

import dataclasses
from typing import Protocol

import numpy as np

from ...errors import InputError
from ...model.robot import Robot
from ..settings import (
    DEFAULT_ESTIMATOR,
    DEFAULT_THRESHOLDS,
    ESTIMATORS,
    KINDS,
    EstimatorSettings,
    FusionSettings,
    ImuMount,
    KalmanSettings,
    default_thresholds,
    resolve_kind,
)
from .fusion import ImuFusion
from .kalman import MomentumKalman
from .momentum import MomentumObserver


class Estimator(Protocol):
    """An estimator's design (its per-cycle update is the compiled core's)."""

    name: str
    uses_imu: bool

    def wrench_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis (x, y, phi), the discrete transfer function (b, a) in z^-1 from an external wrench
        to the estimate."""
        ...

    def model_error_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, (b, a) in z^-1 from an error of the model's wrench to the estimate."""
        ...


def make_estimator(
    settings: EstimatorSettings, dt: float, robot: Robot | None = None, has_imu: bool = False
) -> Estimator:
    """The design of the estimator ``settings`` name, for a control cycle of ``dt`` s, on a robot with or without
    a platform IMU (``has_imu``: what "auto" resolves by). ``robot`` (the controller's model) gives
    the kalman filter its design inertia (M_x at home) and the fusion its gravity."""
    settings = dataclasses.replace(settings, kind=resolve_kind(settings.kind, has_imu))
    if settings.kind == "momentum":
        return MomentumObserver(settings.gain, dt)
    if robot is None:
        raise InputError(f"the {settings.kind} estimator needs the robot model (make_estimator(..., robot))")
    if settings.kind == "kalman":
        inertia = np.diag(robot.mass_matrix(robot.home_q, robot.home_x))
        return MomentumKalman(settings.kalman, dt, inertia, robot.friction_at)
    if settings.kind == "fusion":
        return ImuFusion(settings.fusion, dt, robot.params.gravity, robot.friction_at)
    raise InputError(f"unknown estimator {settings.kind!r}")  # unreachable: EstimatorSettings checks


__all__ = [
    "DEFAULT_ESTIMATOR",
    "DEFAULT_THRESHOLDS",
    "KINDS",
    "resolve_kind",
    "ESTIMATORS",
    "Estimator",
    "EstimatorSettings",
    "FusionSettings",
    "ImuFusion",
    "ImuMount",
    "KalmanSettings",
    "MomentumKalman",
    "MomentumObserver",
    "default_thresholds",
    "make_estimator",
]
