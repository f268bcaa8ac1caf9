"""Estimators of the external wrench on the platform coordinates, behind one interface.

Every estimator is an object with ``name``, ``uses_imu``, ``F_hat`` (the last estimate, (3,): the
wrench the environment exerts on the robot, at the platform origin, [N, N, Nm]), ``reset()`` and

    update(st, F_m, h, imu, t) -> F_hat

called once per control cycle with the model state ``st`` of this cycle (M_x, C_x, g_x, F_fr,x,
the measured pose and velocity), the motor wrench ``F_m = J_xqa^-T tau`` from the measured motor
torques, the time ``h`` since the previous cycle (s; more than one cycle after lost frames), the
platform IMU sample ``imu`` (``control.io.ImuSample``, or None when there is none) and the
measurement's time stamp ``t`` (s). The controller and the planner do not know which estimator
runs: ``make_estimator`` builds the one the settings name.

- ``momentum``: the paper's generalized-momentum observer, eq. (9)-(10); first-order error
  dynamics, time constant 1/k_o per axis.
- ``kalman``: a steady-state Kalman filter on the generalized momentum with the wrench as a random
  walk; second-order error dynamics F^'' + K1 F^' + K2 F^ = K2 F_ext.
- ``fusion``: a kinematic Kalman filter on the FK pose and a platform IMU (accelerometer, gyro);
  F^ = M_x a^ + C_x xd + g_x + F_fr,x - F_m, late by the IMU's latency.

Each comes with the detection thresholds it was tuned for (``default_thresholds``): the noise floor
of its estimate in free motion and the model error that grows with the commanded motion.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InputError
from ...model.robot import ModelState, Robot
from ..detection import ThresholdSettings
from ..io import ImuSample
from .fusion import FusionSettings, ImuFusion, ImuMount
from .kalman import KalmanSettings, MomentumKalman
from .momentum import OBSERVER_GAIN_DEFAULT, MomentumObserver

ESTIMATORS = ("momentum", "kalman", "fusion")
# "auto": the best estimator the robot's sensors allow (resolve_kind): the IMU fusion when the
# measurements carry a platform IMU sample, else the Kalman filter on the momentum.
KINDS = (*ESTIMATORS, "auto")


class Estimator(Protocol):
    name: str
    uses_imu: bool
    F_hat: np.ndarray

    def reset(self) -> None: ...

    def update(
        self, st: ModelState, F_m: np.ndarray, h: float, imu: ImuSample | None = None, t: float | None = None
    ) -> np.ndarray: ...

    def wrench_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis (x, y, phi), the discrete transfer function (b, a) in z^-1 from an external wrench
        to the estimate."""
        ...

    def model_error_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, (b, a) in z^-1 from an error of the model's wrench to the estimate."""
        ...


def _per_axis(name: str, value: ArrayLike) -> tuple[float, float, float]:
    a = np.broadcast_to(np.asarray(value, float), (3,))
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError(f"estimator {name} must be 3 finite values > 0 (x, y, phi), got {np.asarray(value).tolist()}")
    return (float(a[0]), float(a[1]), float(a[2]))


@dataclass(frozen=True)
class EstimatorSettings:
    """Which estimator runs, and its parameters (SI units).

    kind: "momentum" (eq. (9)-(10)), "kalman" or "fusion" (module docstring), or "auto": fusion on a
    robot with a platform IMU, kalman without (decided by the first measurement, ``resolve_kind``).
    gain: 1/s per axis, k_o of the momentum observer (the bench: 1 / 50 ms).
    kalman, fusion: the parameters of the other two.
    """

    kind: str = "momentum"
    gain: tuple[float, float, float] = (OBSERVER_GAIN_DEFAULT,) * 3
    kalman: KalmanSettings = field(default_factory=KalmanSettings)
    fusion: FusionSettings = field(default_factory=FusionSettings)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"estimator must be one of {', '.join(KINDS)}, got {self.kind!r}")
        object.__setattr__(self, "gain", _per_axis("gain", self.gain))


# Thresholds each estimator was tuned for on the twin (floor N, N, Nm; accel_gain N per m/s^2 and
# Nm per rad/s^2; velocity_gain N per m/s and Nm per rad/s): `parasafe estimators` (studies.estimators,
# seed 0) calibrates them on 60 random free motions at 0.05-1.5 m/s (log-uniform) with the default
# model error, 1.5x above the worst estimate (its thresholds.json, rounded up). The momentum observer
# keeps the paper's fixed thresholds (Sec. IV-C) for reproduction.
DEFAULT_THRESHOLDS = {
    "momentum": ThresholdSettings(),
    "kalman": ThresholdSettings(floor=(5.63, 5.86, 0.62), accel_gain=(1.896, 1.989, 0.0)),
    "fusion": ThresholdSettings(floor=(4.02, 4.56, 0.46), accel_gain=(2.261, 1.672, 0.291)),
}
# The default estimator of the controller and of a scenario (one default: experiments.build maps the
# scenario onto ControllerSettings): the best the robot's sensors allow (the comparison of
# studies.estimators, docs/estimators.md): "fusion" with a platform IMU (<= 5 ms on every 0.4 m/s
# collision; the twin has the IMU), "kalman" with the paper's sensors alone (5x faster detection
# than the paper's observer, no false alarm). `parasafe reproduce` runs the paper's observer.
DEFAULT_ESTIMATOR = "auto"


def resolve_kind(kind: str, has_imu: bool) -> str:
    """The estimator ``kind`` stands for on a robot with (``has_imu``) or without a platform IMU:
    "auto" is the fusion with an IMU and the momentum Kalman filter without. Any other kind is itself."""
    if kind == "auto":
        return "fusion" if has_imu else "kalman"
    return kind


def default_thresholds(kind: str) -> ThresholdSettings:
    """The detection thresholds estimator ``kind`` was tuned for (see DEFAULT_THRESHOLDS)."""
    if kind not in DEFAULT_THRESHOLDS:
        raise InputError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {kind!r}")
    return DEFAULT_THRESHOLDS[kind]


def make_estimator(
    settings: EstimatorSettings, dt: float, robot: Robot | None = None, has_imu: bool = False
) -> Estimator:
    """The estimator ``settings`` name, for a control cycle of ``dt`` s, on a robot with or without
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
