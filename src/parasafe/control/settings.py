"""Every parameter of the controller, declared once: the settings dataclasses, in SI units.

Each field is declared with ``config.param`` (a key of a scenario's ``[controller]`` table and its
sub-tables, of the same name: its doc, the unit a file writes it in, the bounds a file value
keeps), ``config.table`` (a sub-table) or ``config.fixed`` (not a file key). The scenario reader,
docs/scenario.md and ``parasafe scenarios --keys`` are generated from these fields; the logic
modules (controller, estimators, detection, squeeze, planner, supervisor, trajectory) import
their settings from here. A new parameter is one line here. Files write angles in degrees and
stiffnesses in N/mm (``config.UNITS``); here they are rad and N/m.

``__post_init__`` checks what the Python API must refuse (InputError), whatever the source.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from enum import StrEnum

import numpy as np
from numpy.typing import ArrayLike

from ..config import fixed, param, table
from ..contact.elbow_opening import LEVERS, Margins
from ..errors import InputError
from ..model.validation import as_number

Vec3 = tuple[float, float, float]
AXES = ("x", "y", "phi")


def positive3(name: str, value: ArrayLike) -> np.ndarray:
    """``value`` (one number or 3) as a (3,) array of finite values > 0, else InputError naming ``name``."""
    a = np.broadcast_to(np.asarray(value, float), (3,)).copy()
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError(f"controller {name} must be 3 finite values > 0, got {np.asarray(value).tolist()}")
    return a


def _vec3(what: str, name: str, value: ArrayLike, positive: bool = True) -> Vec3:
    a = np.broadcast_to(np.asarray(value, float), (3,))
    ok = np.all(np.isfinite(a)) and (np.all(a > 0) if positive else np.all(a >= 0))
    if not ok:
        rule = "> 0" if positive else ">= 0"
        raise InputError(f"{what} {name} must be 3 finite values {rule} (x, y, phi), got {np.asarray(value).tolist()}")
    return (float(a[0]), float(a[1]), float(a[2]))


# ------------------------------------------------------------------------- task and reaction limits
@dataclass(frozen=True)
class MotionLimits:
    """Per-axis limits ``(x, y, phi)`` of a jerk-limited trajectory. Every entry must be finite and
    > 0. Stored as tuples of floats (the object is immutable)."""

    velocity: Vec3 = param(doc="velocity limits", unit="m/s, m/s, rad/s", positive=True)
    acceleration: Vec3 = param(doc="acceleration limits", unit="m/s^2, m/s^2, rad/s^2", positive=True)
    jerk: Vec3 = param(doc="jerk limits", unit="m/s^3, m/s^3, rad/s^3", positive=True)

    def __post_init__(self) -> None:
        for field in ("velocity", "acceleration", "jerk"):
            raw = getattr(self, field)
            try:
                entries = [float(e) for e in np.asarray(raw, dtype=float).reshape(-1)]
                shape = np.shape(raw)
            except (TypeError, ValueError):
                raise InputError(f"MotionLimits.{field} = {raw!r}: must be 3 finite numbers > 0") from None
            if shape != (3,):
                raise InputError(
                    f"MotionLimits.{field} = {raw!r}: must hold 3 per-axis limits (x, y, phi), got shape {shape}"
                )
            for axis, e in zip(AXES, entries):
                if not (math.isfinite(e) and e > 0.0):
                    raise InputError(f"MotionLimits.{field} = {raw!r}: the {axis} entry {e!r} must be finite and > 0")
            object.__setattr__(self, field, tuple(entries))


# The preplanned task's default limits (a scenario's [motion] table can change each one); the
# translational speed is given per plan (plan_point_to_point's `speed`), the 1.5 m/s below is the
# upper end of the speeds the authors' later work tested on this bench (T-RO, SafePR) and only
# documents it. The phi velocity (3 rad/s) is the default rotational speed limit of a task.
# Acceleration and jerk are chosen so that a rest-to-rest task reaches 1.5 m/s within 0.15 m of
# path: speeding up to v takes v/2 (v/a + a/j) of path, 0.133 m for 12 m/s^2 and 200 m/s^3.
# The torque that costs: J_xqa^T (M_x a + C_x xd) of the bench's model at 12 m/s^2 and 1.5 m/s is
# at most 21 Nm over |x|, |y| <= 0.15 m, |phi| <= 20 deg and every direction (M_x ~ 3.9 kg at
# home; tests/test_trajectory.py computes it), below half of the 50 Nm motors, which keeps the rest
# for the impedance law and a reaction. The jerk is held low because a jerk is where the
# observer's model error shows (the filtered velocity lags): in the shipped 0.42 m/s free motions
# max |F^| is 3.2 N (max_abs_F_hat of `parasafe run free_motion_0.42`), below half of eps_r.
TASK_LIMITS_DEFAULT = MotionLimits(
    velocity=(1.5, 1.5, 3.0),
    acceleration=(12.0, 12.0, 20.0),
    jerk=(200.0, 200.0, 400.0),
)

# The reaction trajectory. The paper gives no limits: these are a choice, about
# what the bench's gearless direct drives can follow. A reaction should be much
# quicker than the task: with these, a 50 mm retraction takes 0.16 s from rest
# and 0.19 s when it reverses a 0.25 m/s motion. Harder limits move away from a
# contact sooner but ask more of the impedance controller; the README shows the
# trade-off.
REACTION_LIMITS_DEFAULT = MotionLimits(
    velocity=(0.5, 0.5, 3.0),
    acceleration=(100.0, 100.0, 60.0),
    jerk=(1e5, 1e5, 6000.0),
)


# ------------------------------------------------------------------------- estimators
OBSERVER_GAIN_DEFAULT = 20.0  # 1/s, k_o = 1 / (50 ms) as on the bench (paper Sec. IV-A)

# The encoders' quantisation seen as a velocity: 1 sigma of (x_k - x_{k-1}) / 1 ms on the twin with
# 2^20-count active encoders, measured in free motion (0.8-1.0 mm/s, 6.7 mrad/s).
VELOCITY_NOISE_DEFAULT = (1.0e-3, 1.0e-3, 7.0e-3)  # m/s, m/s, rad/s
# Random-walk density of the wrench, chosen for omega ~ 2 pi 75 Hz on x, y and ~ 2 pi 60 Hz on phi
# with the bench's home inertia (3.9 kg, 0.052 kg m^2): a contact's force ramps at 1-4 N/ms, so the
# filter must follow a ramp with a lag of ~3 ms (x, y); phi, with 7x the velocity noise, is slower.
WRENCH_RATE_DENSITY_DEFAULT = (2.8e1, 2.8e1, 1.6)  # N/sqrt(s), N/sqrt(s), Nm/sqrt(s)

G0 = 9.80665  # m/s^2, standard gravity (the data sheet's g)
# Bosch BMI088 data sheet (BST-BMI088-DS001, rev. 1.9), typical values: accelerometer output noise
# density 160 ug/sqrt(Hz) (x, y) at +-3 g, zero-g offset +-20 mg; gyroscope rate noise density
# 0.014 deg/s/sqrt(Hz), zero-rate offset +-1 deg/s. sim.imu models the part with these numbers.
BMI088_ACCEL_NOISE_DENSITY = 160e-6 * G0  # m/s^2/sqrt(Hz)
BMI088_ACCEL_OFFSET = 20e-3 * G0  # m/s^2
BMI088_GYRO_NOISE_DENSITY = float(np.deg2rad(0.014))  # rad/s/sqrt(Hz)
BMI088_GYRO_OFFSET = float(np.deg2rad(1.0))  # rad/s
IMU_ODR_DEFAULT = 1000.0  # Hz, one sample per bus cycle


def sample_sigma(noise_density: float, odr_hz: float) -> float:
    """1 sigma of one sample of a sensor of ``noise_density`` read at ``odr_hz``, its noise
    bandwidth taken as ODR / 2 (the most a sample can carry)."""
    return float(noise_density * np.sqrt(0.5 * odr_hz))


@dataclass(frozen=True)
class KalmanSettings:
    """The momentum Kalman filter's noise model, per axis (x, y, phi)."""

    velocity_noise: Vec3 = param(
        VELOCITY_NOISE_DEFAULT,
        "1 sigma of one cycle's finite-difference velocity of the FK pose",
        unit="m/s, m/s, rad/s",
        positive=True,
        per_axis=True,
    )
    wrench_rate_density: Vec3 = param(
        WRENCH_RATE_DENSITY_DEFAULT,
        "sqrt(q), the spectral density of the wrench's random walk; higher follows faster and passes more noise",
        unit="N/sqrt(s), N/sqrt(s), Nm/sqrt(s)",
        positive=True,
        per_axis=True,
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "velocity_noise", _vec3("kalman", "velocity_noise", self.velocity_noise))
        object.__setattr__(
            self, "wrench_rate_density", _vec3("kalman", "wrench_rate_density", self.wrench_rate_density)
        )


@dataclass(frozen=True)
class ImuMount:
    """Where the IMU sits on the platform; its z axis is the plane's normal."""

    position: tuple[float, float] = param((0.0, 0.0), "of the sensor in the platform frame", unit="m, m")
    yaw: float = param(0.0, "of the sensor's x axis from the platform's x axis", unit="deg", low=-180.0, high=180.0)

    def __post_init__(self) -> None:
        p = np.asarray(self.position, float)
        if p.shape != (2,) or not np.all(np.isfinite(p)) or not np.isfinite(self.yaw):
            raise InputError(
                f"IMU mount must be a finite position (2,) m and yaw rad, got {self.position!r}, {self.yaw!r}"
            )
        object.__setattr__(self, "position", (float(p[0]), float(p[1])))
        object.__setattr__(self, "yaw", float(self.yaw))


IMU_MOUNT_DEFAULT = ImuMount()  # at the platform's origin, axes along the platform's


def _positive(name: str, value: ArrayLike, n: int) -> tuple[float, ...]:
    a = np.broadcast_to(np.asarray(value, float), (n,))
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise InputError(f"fusion {name} must be {n} finite values > 0, got {np.asarray(value).tolist()}")
    return tuple(float(v) for v in a)


@dataclass(frozen=True)
class FusionSettings:
    """The IMU-fusion filter. Noise values are the filter's design, not the twin's truth."""

    mount: ImuMount = table(IMU_MOUNT_DEFAULT, "the IMU's place on the platform (must match the robot's)")
    pose_noise: Vec3 = param(
        (1.0e-6, 1.0e-6, 6.0e-6),
        "1 sigma of the FK pose: the encoders' quantisation on the bench",
        unit="m, m, rad",
        positive=True,
        per_axis=True,
    )
    accel_noise: float = param(
        sample_sigma(BMI088_ACCEL_NOISE_DENSITY, IMU_ODR_DEFAULT),
        "1 sigma of one accelerometer sample (the BMI088 data sheet)",
        unit="m/s^2",
        positive=True,
    )
    gyro_noise: float = param(
        sample_sigma(BMI088_GYRO_NOISE_DENSITY, IMU_ODR_DEFAULT),
        "1 sigma of one gyro sample (the BMI088 data sheet)",
        unit="rad/s",
        positive=True,
    )
    jerk_density: Vec3 = param(
        (5.0, 5.0, 30.0),
        "white jerk driving the acceleration: how fast the filter lets it change; high on x, y (follow "
        "the accelerometer), lower on phi (the angular acceleration only comes from differentiating the gyro)",
        unit="m/s^2.5, m/s^2.5, rad/s^2.5",
        positive=True,
        per_axis=True,
    )
    accel_offset_density: float = param(0.01, "random walk of the accelerometer offset", unit="m/s^2.5", positive=True)
    gyro_offset_density: float = param(1e-3, "random walk of the gyro offset", unit="rad/s^1.5", positive=True)
    max_wait_cycles: int = param(
        5, "cycles an encoder sample waits for its IMU sample before it is filtered without", low=1, high=100
    )
    imu_latency_cycles: int = param(
        1,
        "the IMU latency the stated responses (wrench_response) assume; the filter pairs each IMU sample "
        "with its encoder cycle by time stamp, whatever the latency",
        low=0,
        high=100,
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "pose_noise", _positive("pose_noise", self.pose_noise, 3))
        object.__setattr__(self, "jerk_density", _positive("jerk_density", self.jerk_density, 3))
        for name in ("accel_noise", "gyro_noise", "accel_offset_density", "gyro_offset_density"):
            _positive(name, getattr(self, name), 1)
        for name in ("max_wait_cycles", "imu_latency_cycles"):
            w = getattr(self, name)
            if isinstance(w, bool) or not isinstance(w, int) or w < (1 if name == "max_wait_cycles" else 0):
                raise InputError(f"fusion {name} must be an integer >= 1, got {w!r}")


ESTIMATORS = ("momentum", "kalman", "fusion")
# "auto": the best estimator the robot's declared sensors allow (resolve_kind): the IMU fusion when
# it has a platform IMU (EstimatorSettings.platform_imu), else the Kalman filter on the momentum.
KINDS = (*ESTIMATORS, "auto")
# The default estimator of the controller and of a scenario: the best the robot's sensors allow
# (the comparison of studies.estimators, docs/estimators.md): "fusion" with a platform IMU
# (<= 5 ms on every 0.4 m/s collision; the twin has the IMU), "kalman" with the paper's sensors
# alone (5x faster detection than the paper's observer, no false alarm). `parasafe reproduce` runs
# the paper's observer.
DEFAULT_ESTIMATOR = "auto"


def resolve_kind(kind: str, has_imu: bool) -> str:
    """The estimator ``kind`` stands for on a robot with (``has_imu``) or without a platform IMU:
    "auto" is the fusion with an IMU and the momentum Kalman filter without. Any other kind is itself."""
    if kind == "auto":
        return "fusion" if has_imu else "kalman"
    return kind


@dataclass(frozen=True)
class EstimatorSettings:
    """Which estimator runs (control.estimators), and its parameters."""

    kind: str = param(
        "momentum",
        "momentum (the paper's observer, eq. 9-10), kalman (Kalman filter on the momentum), fusion (platform "
        "IMU + encoders; the twin has the IMU) or auto (fusion with an IMU, kalman without, decided at "
        "construction by platform_imu), docs/estimators.md",
        choices=KINDS,
    )
    platform_imu: bool = param(
        False,
        "the robot has a platform IMU whose samples come with the measurements (the declared sensors auto "
        "resolves by, never the first frame; a scenario's twin has one)",
    )
    gain: Vec3 = param(
        (OBSERVER_GAIN_DEFAULT,) * 3,
        "k_o of eq. (9), per axis (the bench: 1 / 50 ms)",
        unit="1/s",
        positive=True,
        high=500.0,
        per_axis=True,
    )
    kalman: KalmanSettings = table(KalmanSettings(), "the kalman estimator")
    fusion: FusionSettings = table(FusionSettings(), "the fusion estimator")

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"estimator must be one of {', '.join(KINDS)}, got {self.kind!r}")
        object.__setattr__(self, "gain", _vec3("estimator", "gain", self.gain))


# ------------------------------------------------------------------------- detection
EPS_R_DEFAULT = (10.0, 10.0, 1.0)  # N, N, Nm: the paper's reaction thresholds (Sec. IV-C)
EPS_G_FACTOR_DEFAULT = 4.0  # eps_g = 4 eps_r (Sec. IV-C)
# eps_g never drops below the paper's 4 x [10 N, 10 N, 1 Nm]: zero-g means "the reaction is
# disadvantageous" (Algorithm 1, lines 1-3), a statement about a large wrench; a detection floor
# lowered to see contacts sooner must not drag it down, or every real contact ends in zero-g.
EPS_G_MIN_DEFAULT = (
    EPS_G_FACTOR_DEFAULT * EPS_R_DEFAULT[0],
    EPS_G_FACTOR_DEFAULT * EPS_R_DEFAULT[1],
    EPS_G_FACTOR_DEFAULT * EPS_R_DEFAULT[2],
)


@dataclass(frozen=True)
class ThresholdSettings:
    """eps_r(t) = floor + accel_gain * |xdd_d(t)| + velocity_gain * |xd_d(t)|, per axis, with xd_d,
    xdd_d the commanded velocity and acceleration of the trajectory being followed, the motion terms
    held at their peak in a task (``motion_hold_s``); eps_g(t) = max(eps_g_factor * eps_r(t),
    eps_g_min). The core computes them (control.detection.eps_r_series, eps_g)."""

    floor: Vec3 = param(EPS_R_DEFAULT, "eps_r's floor: the reaction thresholds at rest", unit="N, N, Nm", positive=True)
    accel_gain: Vec3 = param(
        (0.0, 0.0, 0.0),
        "eps_r grows by this times the size of the commanded acceleration",
        unit="N/(m/s^2), N/(m/s^2), Nm/(rad/s^2)",
        low=0.0,
    )
    velocity_gain: Vec3 = param(
        (0.0, 0.0, 0.0),
        "eps_r grows by this times the size of the commanded velocity",
        unit="N/(m/s), N/(m/s), Nm/(rad/s)",
        low=0.0,
    )
    eps_g_factor: float = param(
        EPS_G_FACTOR_DEFAULT, "eps_g = eps_g_factor * eps_r (zero-g, Algorithm 1 line 1)", low=1.0001, high=100.0
    )
    eps_g_min: Vec3 = param(
        EPS_G_MIN_DEFAULT, "eps_g never drops below this (the paper's 4 x eps_r)", unit="N, N, Nm", low=0.0
    )
    # The floor follows the noise the estimate shows online (control.detection.NoiseMonitor): the
    # fit above holds at the noise it was fitted at (``noise``); noisier sensors raise the floor.
    noise: Vec3 = param(
        (0.0, 0.0, 0.0),
        "the calibrated noise the floor tolerates: the fit's margin x the largest 1 sigma of F^ about its "
        "noise_mean_s mean the online estimate reached in the free motions it was fitted on; 0: that axis's "
        "floor is not raised",
        unit="N, N, Nm",
        low=0.0,
    )
    noise_gain: float = param(
        6.0,
        "the floor grows by this x the online noise above the calibrated level (the fit's 1.5 margin on a "
        "4 sigma peak)",
        low=0.0,
        high=100.0,
    )
    # A floor fitted at 1x keeps only a few sigmas of margin once the noise nears the calibrated level
    # (phi at 2x noise: 0.46 Nm against sigma 0.094 Nm, 4.9 sigma, one false detection in the 10-minute
    # soak); six sigmas: 2e-9 of a normal sample per axis beyond, against the soak's 1.8e6 samples.
    noise_sigmas: float = param(
        6.0,
        "the floor plus its raise is never below this x the online noise (1 sigma), on a calibrated axis",
        low=0.0,
        high=100.0,
    )
    noise_mean_s: float = param(
        0.01, "the online noise is F^ about its low-pass of this time constant", unit="s", positive=True, high=1.0
    )
    noise_window_s: float = param(
        0.2, "the online noise's variance averages over this time constant", unit="s", positive=True, high=100.0
    )
    noise_gate: float = param(
        4.0,
        "a sample farther than this x sigma from the mean is left out of the variance (a contact's onset)",
        positive=True,
        high=100.0,
    )
    noise_warn_ratio: float = param(
        3.0,
        "one warning once the online noise stays above this x the calibrated level for noise_window_s",
        positive=True,
        high=1000.0,
    )
    # The estimator starts from one sample (the fusion takes its first IMU sample as the offsets),
    # and the floor raised by the noise needs samples of it (docs/estimators.md, "The detector's
    # start"). From rest a task has barely moved the robot in these cycles, and Controller.reset
    # is allowed from rest only.
    arm_after_s: float = param(
        0.01, "the transient path arms this long after the detector's start (or reset)", unit="s", low=0.0, high=1.0
    )
    # The robot follows a drop of the commanded acceleration with the task impedance's lag, and the
    # model error with it, so while it follows its task the motion terms are held at their peak and
    # decay. phi: the impedance's 1 / omega = sqrt(M_x,phiphi / K_phi) at the home pose; x, y: not
    # held, their floors hold the lag's error, and a hold there detects later (docs/estimators.md,
    # "The threshold's hold"; tests/test_threshold_hold.py derives it).
    motion_hold_s: Vec3 = param(
        (0.0, 0.0, 0.025),
        "in a task, eps_r's motion terms are held at their peak and decay with this (0: not held)",
        unit="s, s, s",
        low=0.0,
        high=1.0,
    )

    def __post_init__(self) -> None:
        object.__setattr__(self, "floor", _vec3("detection", "floor (eps_r)", self.floor, positive=True))
        object.__setattr__(self, "accel_gain", _vec3("detection", "accel_gain", self.accel_gain, positive=False))
        object.__setattr__(
            self, "velocity_gain", _vec3("detection", "velocity_gain", self.velocity_gain, positive=False)
        )
        object.__setattr__(self, "eps_g_min", _vec3("detection", "eps_g_min", self.eps_g_min, positive=False))
        object.__setattr__(self, "noise", _vec3("detection", "noise", self.noise, positive=False))
        object.__setattr__(
            self, "motion_hold_s", _vec3("detection", "motion_hold_s", self.motion_hold_s, positive=False)
        )
        for name in ("noise_gain", "noise_sigmas", "noise_mean_s", "noise_window_s", "noise_gate", "noise_warn_ratio"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0 and (v > 0 or name in ("noise_gain", "noise_sigmas"))):
                raise InputError(f"detection {name} must be finite and > 0, got {v!r}")
        if not (np.isfinite(self.eps_g_factor) and self.eps_g_factor > 1.0):
            raise InputError(f"eps_g_factor must be > 1 (eps_r < eps_g), got {self.eps_g_factor!r}")


# Thresholds each estimator was tuned for on the twin (floor N, N, Nm; accel_gain N per m/s^2 and
# Nm per rad/s^2; velocity_gain N per m/s and Nm per rad/s): `parasafe estimators` (studies.estimators,
# seed 0) calibrates them on 60 random free motions at 0.05-1.5 m/s (log-uniform) with the default
# model error, 1.5x above the worst estimate (its thresholds.json, rounded up). The momentum observer
# keeps the paper's fixed thresholds (Sec. IV-C) for reproduction.
# Their calibrated noise (``noise``): the floors' margin 1.5 times the largest online noise estimate
# (control.detection.NoiseMonitor) on the 6 shipped and 6 random free motions of
# studies.failures.free_motions (seed 0) at 1x sensor noise, rounded up (docs/estimators.md): the
# noise the floor already tolerates; the paper's observer keeps its fixed thresholds (0: not raised).
DEFAULT_THRESHOLDS = {
    "momentum": ThresholdSettings(),
    "kalman": ThresholdSettings(floor=(5.63, 5.86, 0.62), accel_gain=(1.896, 1.989, 0.0), noise=(1.41, 1.40, 0.086)),
    "fusion": ThresholdSettings(floor=(4.02, 4.56, 0.46), accel_gain=(2.261, 1.672, 0.291), noise=(0.55, 0.55, 0.097)),
}


def default_thresholds(kind: str) -> ThresholdSettings:
    """The detection thresholds estimator ``kind`` was tuned for (see DEFAULT_THRESHOLDS)."""
    if kind not in DEFAULT_THRESHOLDS:
        raise InputError(f"estimator must be one of {', '.join(ESTIMATORS)}, got {kind!r}")
    return DEFAULT_THRESHOLDS[kind]


# m from the elbow: the far end of the stretch of link 2 where an object touches (the elbow opening's levers)
REST_LEVER_M: float = float(max(LEVERS))


@dataclass(frozen=True)
class QuasiStaticSettings:
    """The quasi-static (squeeze) path (control.squeeze; its docstring says where the numbers come from)."""

    enabled: bool = param(True, "the squeeze detection path runs")
    squeeze_N: float = param(
        15.0,
        "the squeeze at lever_m from the elbow that counts as loaded: the threshold",
        unit="N",
        positive=True,
        high=500.0,
    )
    lever_m: float = param(
        0.07,
        "where along link 2 from the elbow the squeeze is read (threshold torque = squeeze_N x lever_m)",
        unit="m",
        positive=True,
        high=0.6,
    )
    time_constant_s: float = param(
        0.02, "first-order low-pass of the torque and the residual", unit="s", low=0.0, high=1.0
    )
    residual_floor_Nm: float = param(
        0.05, "a residual below this is consistent with any chain", unit="Nm", positive=True, high=10.0
    )
    max_distance_m: float = param(
        0.03, "consistent when the line of action passes this close to C_i", unit="m", positive=True, high=0.5
    )
    release_fraction: float = param(
        0.7, "hysteresis: loaded until the torque falls below this x threshold", positive=True, high=1.0
    )
    dwell_s: float = param(
        0.01, "how long the condition must hold before the chain counts as loaded", unit="s", low=0.0, high=1.0
    )
    onset_fraction: float = param(
        0.3, "the squeeze's onset: the last cycle the torque was below this x threshold", positive=True, high=1.0
    )
    # The threshold grows with the commanded acceleration, where the model's error lives (like the
    # transient path's): + accel_gain x a, a = |xdd_d,t| + rotation_lever |xdd_d,phi| held at its
    # peak and decaying with accel_hold_s (the observer passes an acceleration's model error on with
    # its own 50 ms lag). How close free motions come: docs/clamping.md, "The quasi-static path".
    accel_gain_Nm: float = param(
        0.1, "the threshold grows by this per m/s^2 of commanded acceleration", unit="Nm/(m/s^2)", low=0.0, high=10.0
    )
    rotation_lever_m: float = param(
        0.107, "a platform rotation counted as the coupling joints' motion", unit="m", low=0.0, high=1.0
    )
    accel_hold_s: float = param(0.1, "the acceleration's peak decays with this", unit="s", low=0.0, high=10.0)
    # The model's inertia is known only so well: masses and inertias off by a share e put
    # e M_x xdd into F^ while the robot accelerates, which a chain's elbow reads as opening torque.
    # The threshold allows, per chain, the opening torque of e M_x xdd_d where that is more than the
    # term above, forgotten at the rate the low-pass forgets the error (time_constant_s). With the
    # retrace's 25 m/s^2 and masses 20 % heavier than the model, chain 1 read 4.65 Nm where the
    # term above allowed 2.5 (docs/clamping.md).
    inertia_error: float = param(
        0.2,
        "the share by which the model's masses and inertias may be off: the threshold allows the opening "
        "torque of this share of M_x xdd_d",
        low=0.0,
        high=1.0,
    )
    # At rest (control.planner: the task or a reaction has ended, or zero-g, below rest_speed) an elbow
    # is released above a floor, not the threshold: the floor torque is rest_squeeze_N x REST_LEVER_M
    # (the far end of the stretch where an object touches link 2, contact.elbow_opening.LEVERS), so a
    # squeeze of rest_squeeze_N anywhere on that stretch reads at most this far below it, and 3x it
    # at the near end (5 cm). The floor is below the free motions' friction-held estimate at rest
    # (up to 0.39 Nm at 1x noise, scripts/measure_rest_floor.py): after a task an elbow above it
    # alone is probed before it opens (ReactionSettings.rest_probe_angle), so the floor can be as low
    # as the slowest squeeze it must free: 3 N settled at 9.2 cm reads 0.28 Nm at the task's end and
    # less while the drives' friction holds part of it (docs/clamping.md, "The floor at rest").
    rest_squeeze_N: float = param(
        1.0,
        "at rest: the squeeze at 15 cm from the elbow (the far end of where an object touches) above which "
        "an elbow is released (the floor torque rest_squeeze_N x 0.15 m: 3 N at 5 cm)",
        unit="N",
        positive=True,
        high=100.0,
    )
    rest_distance_m: float = param(
        0.01,
        "at rest: the line of action must pass this close to C_i (no residual floor: a squeeze's passes through it)",
        unit="m",
        positive=True,
        high=0.5,
    )
    # a squeeze at rest stays; the friction-held estimate at rest flickers through the floor test
    # for moments (docs/clamping.md, "The quasi-static path")
    rest_dwell_s: float = param(
        0.1,
        "at rest: how long the floor condition must hold before the elbow counts as loaded",
        unit="s",
        low=0.0,
        high=1.0,
    )

    def __post_init__(self) -> None:
        for name in ("accel_gain_Nm", "rotation_lever_m", "accel_hold_s", "dwell_s", "rest_dwell_s"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InputError(f"quasi-static {name} must be finite and >= 0, got {v!r}")
        for name in (
            "squeeze_N",
            "lever_m",
            "residual_floor_Nm",
            "max_distance_m",
            "rest_squeeze_N",
            "rest_distance_m",
        ):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"quasi-static {name} must be finite and > 0, got {v!r}")
        if not (np.isfinite(self.time_constant_s) and self.time_constant_s >= 0):
            raise InputError(f"quasi-static time_constant_s must be finite and >= 0, got {self.time_constant_s!r}")
        for name in ("release_fraction", "onset_fraction"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 < v <= 1):
                raise InputError(f"quasi-static {name} must be in (0, 1], got {v!r}")

    @property
    def elbow_torque_Nm(self) -> float:
        """Nm at the elbow joint: the threshold on the opening torque."""
        return self.squeeze_N * self.lever_m

    @property
    def rest_torque_Nm(self) -> float:
        """Nm at the elbow joint: the floor on the opening torque at rest."""
        return self.rest_squeeze_N * REST_LEVER_M


@dataclass(frozen=True)
class DetectionSettings:
    """Both detection paths (control.detection)."""

    thresholds: ThresholdSettings | None = table(
        None,
        "the transient path's thresholds; None (a key not written): those the estimator was tuned for "
        "(DEFAULT_THRESHOLDS, filled in by ControllerSettings)",
        defaults="the estimator's tuned value",
    )
    quasi_static: QuasiStaticSettings = table(QuasiStaticSettings(), "the quasi-static (squeeze) path")


# ------------------------------------------------------------------------- the reaction (Algorithm 1)
class Strategy(StrEnum):
    """The reactions of Algorithm 1 (control.reactions): what a scenario's strategy names, and what
    the planner records as executed (``PlannerEvents.reactions``)."""

    NONE = "none"  # detection only
    ZERO_G = "zero_g"
    RETRACTION = "retraction"
    STRUCTURE_OPENING = "structure_opening"
    RETRACTION_STRUCTURE_OPENING = "retraction+structure_opening"
    ELBOW_OPENING = "elbow_opening"
    AUTO = "auto"  # Algorithm 1 with the classifiers
    HOLD = (
        "hold"  # executed only: a structure opening without a chain, or a reaction that pressed harder, holds the pose
    )
    BRAKE_BACK = "brake_back"  # executed only: back on the line of the motion to the detection pose (brake_back)
    RETRACE = "retrace"  # executed only: back along the line of the motion (nothing detected after the brake back)


EXECUTED_ONLY = (Strategy.HOLD, Strategy.BRAKE_BACK, Strategy.RETRACE)
STRATEGY_CHOICES = tuple(s.value for s in Strategy if s not in EXECUTED_ONLY)  # what a setting may name
START_FROM = ("desired", "actual")


@dataclass(frozen=True)
class ReactionSettings:
    """Algorithm 1's reaction (control.planner, control.reactions)."""

    strategy: Strategy = param(
        Strategy.AUTO,
        "none, zero_g, retraction, structure_opening, retraction+structure_opening, elbow_opening, or auto "
        "(Algorithm 1 with the classifiers)",
        choices=STRATEGY_CHOICES,
    )
    stiffness: float = param(2000.0, "translational stiffness after detection", unit="N/mm", low=0.0, high=100.0)
    distance: float = param(0.05, "d_react of eq. (15)", unit="m", low=0.0, high=0.5)
    opening_angle: float = param(
        float(np.deg2rad(5.0)), "abs(gamma) of eq. (20), structure opening", unit="deg", low=0.0, high=45.0
    )
    start_from: str = param(
        "actual",
        "the reaction trajectory starts at the desired state (the paper) or the measured one",
        choices=START_FROM,
    )
    limits: MotionLimits = table(REACTION_LIMITS_DEFAULT, "the reaction trajectory's limits")
    persist_s: float = param(
        0.15, "zero-g if a contact is still detected this long after the reaction's end", unit="s", low=0.0, high=10.0
    )
    # 20 ms: a motor-limited retraction has turned a 0.4 m/s motion around (0.4 / 25 m/s^2 = 16 ms)
    eps_g_grace_s: float = param(
        0.02,
        "eps_g switches to zero-g only once a reaction has run this long and stopped the robot moving into "
        "the contact (0: the paper, at once; control.planner: eps_g once the reaction has acted)",
        unit="s",
        low=0.0,
        high=1.0,
    )
    # Zero-g settles (our addition; the paper's zero-g is F_m = g_x alone): once no contact is
    # detected any more, the damping M_x / zero_g_settle_s brings the robot to rest, instead of
    # letting it coast on into a workspace limit (where the supervisor would brake it) after a
    # contact pushed it away. While a contact is detected the robot yields as in the paper.
    # 0.1 s: a platform pushed off at 0.5 m/s stops within 5 cm. 0 = the paper's zero-g (the
    # default until the quasi-static path sees a squeeze the transient path misses: settling then
    # would hold a hand that only the squeeze path can tell is still clamped).
    zero_g_settle_s: float = param(
        0.1,
        "zero-g comes to rest with this velocity time constant once no contact is detected (0: the paper's "
        "zero-g, F_m = g_x)",
        unit="s",
        low=0.0,
        high=10.0,
    )
    # The reaction's translational acceleration is capped at what the motors can give at detection,
    # with this share of the torque limit (the rest is room for the impedance terms), see
    # control.reactions.motor_limited. 1.0 would let the supervisor trip on the torque limit.
    torque_margin: float = param(
        0.6, "share of the motors' torque limit the reaction's acceleration may use", low=0.05, high=1.0
    )
    # After the stop the robot moves away from a contact that no longer approaches (the brake back's
    # return, the retrace): it needs no full braking, and the impedance terms need the room. A
    # measurement 3 ms late adds ~10 Nm to them at the retrace's start (docs/clamping.md, "The brake back").
    return_share: float = param(
        0.5,
        "share of torque_margin the moves away after a stop may use: the brake back's return to the "
        "detection pose, and the retrace",
        low=0.05,
        high=1.0,
    )
    elbow_opening_angle: float = param(
        float(np.deg2rad(3.0)),
        "elbow opening: how far beyond the squeeze's onset it opens the clamping angle",
        unit="deg",
        positive=True,
        high=45.0,
    )
    elbow_opening_max: float = param(
        float(np.deg2rad(15.0)), "the most an elbow opening opens in one reaction", unit="deg", positive=True, high=89.0
    )
    # The elbow opening's step is bounded (contact.elbow_opening, docs/clamping.md): a step that would
    # move the platform further or turn it more is cut to the bounds on its straight path (it opens
    # the elbow less); where no step fits the limits the release yields to the squeeze instead
    # (control.planner). Measured on the shipped clampings (docs/clamping.md): the unbounded step is
    # 115-131 mm and 31-32 deg (up to 197 mm and 41 deg elsewhere in the workspace); cut to 120 mm /
    # 35 deg every one is released; cut shorter, a held hand met at 0.4 m/s swings back onto link 2
    # after a retraction and stays there (100 mm / 30 deg: 1.2 N; 80 mm / 25 deg: 3.4 N).
    elbow_opening_step_max: float = param(
        0.12, "elbow opening: the platform's translation in one step at most", unit="m", positive=True, high=0.5
    )
    elbow_opening_rotation_max: float = param(
        float(np.deg2rad(35.0)),
        "elbow opening: the platform's rotation in one step at most",
        unit="deg",
        positive=True,
        high=90.0,
    )
    rest_speed: float = param(
        0.05, "at rest, where a loaded elbow is released", unit="m/s (rad/s for phi)", low=0.0, high=1.0
    )
    clearance: float = param(
        0.008,
        "elbow opening: how far both links' faces near the elbow move off the object",
        unit="m",
        low=0.0,
        high=0.1,
    )
    release_settle_s: float = param(
        0.1, "after a reaction's end, how long before a loaded elbow is released again", unit="s", low=0.0, high=10.0
    )
    max_releases: int = param(3, "elbow openings after a reaction while a squeeze stays loaded", low=0, high=20)
    # An elbow above the at-rest floor alone, after a task (nothing detected), may be the drives'
    # static friction: at rest the motors' currents cannot tell a held squeeze from a held error of
    # the impedance (docs/clamping.md, "The probe at rest"). The planner first turns the platform
    # about that chain's coupling joint, which leaves the chain's links still and makes the other
    # drives slide; the elbow counts as loaded if its reading stays up meanwhile.
    rest_probe_angle: float = param(
        float(np.deg2rad(2.0)),
        "at rest, before an elbow above the floor alone is released: the platform turns this far about "
        "the chain's coupling joint (0: released at once)",
        unit="deg",
        low=0.0,
        high=10.0,
    )
    # gentle: the reaction's own 60 rad/s^2 put the turn's model error above the transient threshold
    # (a false detection where the probe should have cleared one)
    rest_probe_speed: float = param(0.3, "the probe's turn at most this fast", unit="rad/s", positive=True, high=3.0)
    rest_probe_acceleration: float = param(
        6.0, "the probe's turn accelerates at most this much", unit="rad/s^2", positive=True, high=60.0
    )
    rest_probe_share: float = param(
        0.5,
        "the elbow counts as loaded if its mean opening torque over the turn's second half is at least "
        "this share of the at-rest floor",
        positive=True,
        high=1.0,
    )
    # A reaction never presses harder (control.planner, ReactivePlanner._pressing_harder): what the
    # controller sees of the force on the person may rise to press_factor x its value at the
    # reaction's start + press_allowance_N (the impedance's own spring, the estimate's noise and the
    # approach braking leaves: a contact point met at a few cm/s on a 75 N/mm hand) + eps_r's growth
    # since the start (the model error while the reaction accelerates); beyond it, while the robot
    # moves into the contact, the reaction stops and then yields. The pressed-harder metric judges the true
    # forces with its own 1.5 x + 5 N (experiments.metrics); these are the controller's, on estimates.
    press_factor: float = param(
        1.5,
        "a reaction stops once the seen force exceeds this times its value at the reaction's start ... "
        "(0: never watched, the paper's Algorithm 1)",
        low=0.0,
        high=10.0,
    )
    press_allowance_N: float = param(
        5.0, "... plus this (control.planner: a reaction never presses harder)", unit="N", low=0.0, high=100.0
    )
    # F^ follows a change of the model error with the estimator's lag (the fusion's IMU latency,
    # 1-2 ms; the Kalman filter's rise, ~2 ms): where the commanded acceleration drops, eps_r drops in
    # one cycle while the estimate still carries the error of the cycle before. The watch's share of
    # eps_r's growth is held at its peak and decays with this (docs/clamping.md, "The watch").
    press_hold_s: float = param(
        0.005, "... and eps_r's growth held at its peak, decaying with this", unit="s", low=0.0, high=1.0
    )
    # The brake back (our addition, control.planner, docs/clamping.md): a reaction detected while the
    # robot moves first returns on the line of its motion to the pose of the detection, and the
    # strategy then plans from rest. A reaction planned from the moving state to a target off that
    # line accelerates the platform across its motion, and on a parallel robot that swings a link
    # into a clamped hand (clamping_chain1_0.4_fixed: 12.7 N at the detection, 67.8 N with the
    # elbow opening, 107 N with the retraction).
    brake_back: bool = param(
        True,
        "a reaction detected while the robot moves first brakes on the line of its motion back to the "
        "pose of the detection, then plans from rest (false: the paper's, from the moving state)",
    )

    def __post_init__(self) -> None:
        if self.strategy not in STRATEGY_CHOICES:
            raise InputError(f"reaction strategy must be one of {', '.join(STRATEGY_CHOICES)}, got {self.strategy!r}")
        object.__setattr__(self, "strategy", Strategy(self.strategy))
        if self.start_from not in START_FROM:
            raise InputError(f"start_from must be one of {', '.join(START_FROM)}, got {self.start_from!r}")
        for name in (
            "distance",
            "opening_angle",
            "persist_s",
            "stiffness",
            "zero_g_settle_s",
            "eps_g_grace_s",
            "clearance",
            "release_settle_s",
            "rest_speed",
            "press_allowance_N",
        ):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InputError(f"reaction {name} must be finite and >= 0, got {v!r}")
        for name in ("elbow_opening_step_max", "elbow_opening_rotation_max"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise InputError(f"reaction {name} must be finite and > 0, got {v!r}")
        if not (np.isfinite(self.press_factor) and (self.press_factor == 0 or self.press_factor >= 1)):
            raise InputError(f"reaction press_factor must be 0 (off) or finite and >= 1, got {self.press_factor!r}")
        if not (np.isfinite(self.torque_margin) and 0 < self.torque_margin <= 1):
            raise InputError(f"reaction torque_margin must be in (0, 1], got {self.torque_margin!r}")
        for name in ("elbow_opening_angle", "elbow_opening_max"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 < v < np.pi / 2):
                raise InputError(f"reaction {name} must be in (0, pi/2) rad, got {v!r}")
        if isinstance(self.max_releases, bool) or not isinstance(self.max_releases, int) or self.max_releases < 0:
            raise InputError(f"reaction max_releases must be an integer >= 0, got {self.max_releases!r}")


# ------------------------------------------------------------------------- the supervisor
@dataclass(frozen=True)
class SupervisorSettings:
    """The supervisor's trip values (control.supervisor). The bench has such limits on its
    constraint Jacobians; the values here are ours."""

    type1_min: float = param(
        0.2,
        "type-I singularity: |sin qp_i| below this (qp within 11.5 deg of stretched/folded); the workspace "
        "used here stays above 0.4",
        low=0.0,
        high=1.0,
    )
    type2_min: float = param(
        0.05,
        "type-II singularity: the normalised |det| of the reduced constraint Jacobian (model.Robot."
        "type2_measure; about phi = 48 deg at the centre, 1 deg before the singularity at 49 deg; >= 0.2 "
        "in the workspace used here)",
        low=0.0,
        high=1.0,
    )
    joint_limit_margin: float = param(
        float(np.deg2rad(2.0)), "trip this far before the active joints' limits", unit="deg", low=0.0, high=30.0
    )
    workspace_xy: float = param(0.25, "the workspace: |x|, |y| at most this", unit="m", positive=True, high=1.0)
    workspace_phi: float = param(
        float(np.deg2rad(40.0)), "the workspace: |phi| at most this", unit="deg", positive=True, high=90.0
    )
    chain_distance_min: float = param(
        0.05, "self-collision: links of different chains closer than this", unit="m", low=0.0, high=0.5
    )
    encoder_jump: float = param(
        0.05,
        "an active encoder moving more than this in one cycle (0.05 rad: 50 rad/s, beyond any physical "
        "joint speed here)",
        unit="rad",
        positive=True,
        high=3.0,
    )
    max_stale_cycles: int = param(
        3,
        "cycles without new data bridged by repeating the last command (EtherCAT loses single frames); one more trips",
        low=0,
        high=100,
    )
    torque_readback_factor: float = param(
        1.5, "a torque read-back beyond this x the motor limit is out of range", positive=True, high=10.0
    )
    brake_damping: float = param(5.0, "safe_brake's damping per active joint", unit="Nm s/rad", low=0.0, high=100.0)
    release_damping: float = param(
        1.0, "the damping while braking yields to a squeeze", unit="Nm s/rad", low=0.0, high=100.0
    )
    # Every safe state with a model keeps the robot inside the limits above (control.supervisor,
    # docs/controller_api.md "Safe states"): zero-g is damped, and a virtual wall pushes back near a limit.
    zero_g_damping_s: float = param(
        0.1,
        "safe_zero_g's damping M_x / this: a free platform's velocity decays with this time constant, so "
        "it stops within its speed x this",
        unit="s",
        positive=True,
        high=10.0,
    )
    wall_band_xy: float = param(
        0.02, "the virtual wall acts this far inside the workspace's |x|, |y| limit", unit="m", positive=True, high=0.5
    )
    wall_band_phi: float = param(
        float(np.deg2rad(3.0)),
        "the virtual wall acts this far inside the workspace's |phi| limit",
        unit="deg",
        positive=True,
        high=45.0,
    )
    wall_band_joint: float = param(
        float(np.deg2rad(3.0)),
        "the virtual wall acts this far inside the active joints' trip values",
        unit="deg",
        positive=True,
        high=45.0,
    )
    wall_stiffness: Vec3 = param(
        (2.0e4, 2.0e4, 300.0),
        "the virtual wall's spring on x, y, phi (critically damped on M_x's diagonal while moving outward)",
        unit="N/m, N/m, Nm/rad",
        positive=True,
    )
    wall_joint_stiffness: float = param(
        300.0, "the virtual wall's spring at an active joint", unit="Nm/rad", positive=True, high=1e5
    )
    cycle_budget_s: float = param(1e-3, "a cycle longer than this is an overrun", unit="s", positive=True, high=1.0)
    overrun: str = param(
        "count",
        "trip on an overrun (a real-time target) or count it (simulation, where a cycle's wall time on a "
        "shared machine says nothing about the robot)",
        choices=("trip", "count"),
    )
    imu_max_age_s: float = param(
        0.01,
        "an estimator that uses the platform IMU trips when its newest sample is older than this (ten bus "
        "cycles; the IMU's own latency is 1-2 ms)",
        unit="s",
        positive=True,
        high=1.0,
    )

    def __post_init__(self) -> None:
        n = lambda name, **bounds: as_number(getattr(self, name), f"SupervisorSettings.{name}", **bounds)  # noqa: E731
        n("type1_min", low=0, high=1)
        n("type2_min", low=0, high=1)
        n("joint_limit_margin", low=0)
        n("workspace_xy", low=0, low_open=True)
        n("workspace_phi", low=0, low_open=True)
        n("chain_distance_min", low=0)
        n("encoder_jump", low=0, low_open=True)
        n("max_stale_cycles", low=0, integer=True)
        n("torque_readback_factor", low=0, low_open=True)
        n("brake_damping", low=0)
        for name in ("zero_g_damping_s", "wall_band_xy", "wall_band_phi", "wall_band_joint", "wall_joint_stiffness"):
            n(name, low=0, low_open=True)
        object.__setattr__(self, "wall_stiffness", _vec3("supervisor", "wall_stiffness", self.wall_stiffness))
        n("cycle_budget_s", low=0, low_open=True)
        if self.overrun not in ("trip", "count"):
            raise InputError(f"SupervisorSettings.overrun must be 'trip' or 'count', got {self.overrun!r}")

    def margins(self) -> Margins:
        """The limits a reaction must stay inside (contact.elbow_opening): the trip values above."""
        return Margins(
            type1_min=self.type1_min,
            type2_min=self.type2_min,
            joint_limit_margin=self.joint_limit_margin,
            workspace_xy=self.workspace_xy,
            workspace_phi=self.workspace_phi,
            chain_distance_min=self.chain_distance_min,
        )


# ------------------------------------------------------------------------- the controller
STIFFNESS_DEFAULT = (2000.0, 2000.0, 85.0)  # N/m, N/m, Nm/rad: the bench (paper Sec. IV-A)


@dataclass(frozen=True)
class ControllerSettings:
    """Everything the controller is configured with. The estimator defaults to DEFAULT_ESTIMATOR
    ("auto": the IMU fusion when the robot declares a platform IMU, ``EstimatorSettings.platform_imu``,
    else the momentum Kalman filter); detection thresholds left at None become those the estimator
    was tuned for (``default_thresholds``), for "auto" when the controller resolves it."""

    stiffness: Vec3 = param(
        STIFFNESS_DEFAULT, "K_d of eq. (6), the task's impedance", unit="N/mm, N/mm, Nm/rad", positive=True
    )
    damping_ratio: Vec3 = param((1.0, 1.0, 1.0), "D_xi of eq. (7), per axis", positive=True, high=10.0, per_axis=True)
    dt: float = fixed(1e-3, "s, the control cycle: the twin's (sim.twin.CONTROL_DT)")
    estimator: EstimatorSettings = table(EstimatorSettings(kind=DEFAULT_ESTIMATOR), "the external-wrench estimator")
    detection: DetectionSettings = table(DetectionSettings(), "contact detection")
    reaction: ReactionSettings = table(ReactionSettings(), "the reaction (Algorithm 1)")
    supervisor: SupervisorSettings = table(SupervisorSettings(), "the safety supervisor's trip values")

    def __post_init__(self) -> None:
        positive3("stiffness", self.stiffness)
        positive3("damping_ratio", self.damping_ratio)
        as_number(self.dt, "controller dt", low=0, low_open=True)
        if self.detection.thresholds is None and self.estimator.kind != "auto":
            th = default_thresholds(self.estimator.kind)
            object.__setattr__(self, "detection", dataclasses.replace(self.detection, thresholds=th))
