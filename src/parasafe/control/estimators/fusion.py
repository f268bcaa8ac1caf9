"""Fusion of a platform IMU with the encoders and the motor currents (after the authors' RA-L 2025 idea:
one IMU on the platform, a Kalman filter on the platform's kinematic states).

A kinematic Kalman filter per platform axis estimates pose, velocity and acceleration from
the FK pose of the encoders and the IMU:

- x and y (base frame): state (p, v, a, b) with b the accelerometer's offset seen in the base
  frame; measurements: the FK pose p, and the accelerometer a + b, rotated from the sensor frame
  by the measured angle phi + mount yaw, moved from the sensor's place to the platform origin
  (a_o = a_s - alpha x r + omega^2 r) and with gravity added back (it reads a - g);
- phi: state (phi, omega, alpha, b_g) with b_g the gyro's offset; measurements: the FK angle and
  the gyro omega + b_g.

The acceleration is a random walk driven by white jerk (its density sets how closely the
filter follows the accelerometer), the offsets are slow random walks. A constant offset in the
sensor frame turns in the base frame with the platform: the estimate (b_x, b_y) is turned by the
measured change of phi every cycle. The gains are the steady-state Kalman gains (``steady_state``),
one set for a cycle with an IMU sample and one for a cycle without (where F^ holds and the
acceleration follows the motors: docs/estimators.md, "Cycles without an IMU sample"). Then, eq. (4),

    F^_ext = M_x a^ + C_x xd + g_x + F_fr,x - F_m.

The IMU sample arrives a bus cycle or more after it was taken. Rather than pair an old
acceleration with new motor torques (an error M_x jerk x latency in every fast motion), the
filter runs on the encoder samples of the cycle each IMU sample belongs to, and the model terms and
F_m of that same cycle: F^ is consistent and late by the IMU's latency (1-2 ms). So on x and y the
estimate is, in closed form, the external wrench delayed by that latency,
F^(t) = F_ext(t - d) (plus the accelerometer's noise times M_x), and on phi the external moment
through the angular-acceleration filter of the phi axis (``wrench_response``).

Assumption: the robot is at rest when the filter starts (the accelerometer's first sample sets its
offset estimate), as the momentum observer assumes no external wrench at its start.

This module is the filter's design (its gains and responses); the compiled core runs its cycle
(src/core/fusion.cpp), and tests/reference/estimators.py keeps the Python cycle as the reference.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike
from scipy import signal

from ..settings import FusionSettings
from .steady_state import integrator_chain, steady_state_gain, white_jerk_q


def _axis_filter(
    dt: float, pose_sigma: float, rate_sigma: float, jerk_q: float, offset_q: float, imu_row: list[float]
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Gains (with an IMU sample, without) of one axis: state (p, v, a, offset), pose measured,
    and the IMU measuring ``imu_row`` @ state."""
    A = np.eye(4)
    A[:3, :3] = integrator_chain(dt, 3)
    Q = np.zeros((4, 4))
    Q[:3, :3] = white_jerk_q(dt, jerk_q, 3)
    Q[3, 3] = offset_q * dt
    C_full = np.array([[1.0, 0.0, 0.0, 0.0], imu_row])
    K_full, P = steady_state_gain(A, C_full, Q, np.diag([pose_sigma**2, rate_sigma**2]))
    # A cycle without an IMU sample (its frame lost, or between the samples of a slower part) comes
    # among cycles with one: its gain is the pose-only update of the aided filter's a-priori
    # covariance P, not a pose-only filter's own steady state, which differentiates the encoders
    # twice. The offset, unobservable from the pose, is held; so is F^ (docs/estimators.md).
    C_pose = C_full[:1]
    K_pose = P @ C_pose.T / (C_pose @ P @ C_pose.T + pose_sigma**2)
    K_pose[3] = 0.0
    return A, C_full, K_full, K_pose


class ImuFusion:
    """The design of the kinematic Kalman filter on the FK pose and a platform IMU: its gains and
    responses (the cycle: src/core/fusion.cpp)."""

    name = "fusion"
    uses_imu = True

    def __init__(
        self,
        settings: FusionSettings,
        dt: float,
        gravity: ArrayLike = (0.0, 0.0, -9.81),
        friction: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    ):
        """``gravity`` (3,) m/s^2 in the base frame (the robot file's): its in-plane part is what the
        accelerometer misses of the platform's acceleration. ``friction``: the model's
        friction F_fr,x(J_qx, xd) (``Robot.friction_at``); given, it is evaluated at the filter's own velocity
        (lag ~1 ms) instead of the controller's 30 Hz filtered one (lag ~5 ms)."""
        self.friction = friction
        self.settings = s = settings
        self.dt = float(dt)
        self.g_plane = np.asarray(gravity, float)[:2].copy()
        jq = np.asarray(s.jerk_density) ** 2
        self.A, self.C_xy, self.K_x, self.K_x_pose = _axis_filter(
            dt, s.pose_noise[0], s.accel_noise, jq[0], s.accel_offset_density**2, [0.0, 0.0, 1.0, 1.0]
        )
        _, _, self.K_y, self.K_y_pose = _axis_filter(
            dt, s.pose_noise[1], s.accel_noise, jq[1], s.accel_offset_density**2, [0.0, 0.0, 1.0, 1.0]
        )
        _, self.C_phi, self.K_phi, self.K_phi_pose = _axis_filter(
            dt, s.pose_noise[2], s.gyro_noise, jq[2], s.gyro_offset_density**2, [0.0, 1.0, 0.0, 1.0]
        )

    def model_error_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, the discrete transfer function (b, a) in z^-1 from an error of the model's
        wrench (friction, inertia) in cycle k to the estimate: it enters F^ directly, late by the
        IMU's latency (the estimate belongs to that earlier encoder cycle)."""
        L = self.settings.imu_latency_cycles
        return [(np.eye(L + 1)[L], np.array([1.0]))] * 3

    def wrench_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, the discrete transfer function (b, a) in z^-1 from an external wrench F_k
        (acting from t_k to t_k+1) to the estimate. F^ - F_ext = M_x (a^ - a): F^ follows the
        wrench as the acceleration estimate follows the acceleration. The encoder cycle k+1 is the
        first to see F_k, and its estimate comes out the IMU's latency later. With the true state s
        driven by acceleration steps w = (0, 0, da, 0) at the start of a cycle, s_k = A (s_(k-1) +
        w_(k-1)), and both sensors measuring it, the filter's error e = s - s^ obeys
        e_k = (I - K C) A (e_(k-1) + w_(k-1)): a^ / a = 1 - e_a / a."""
        out = []
        for K, C in ((self.K_x, self.C_xy), (self.K_y, self.C_xy), (self.K_phi, self.C_phi)):
            Phi = (np.eye(4) - K @ C) @ self.A
            # e_a(z) / da(z) = [(zI - Phi)^-1 Phi]_(a, a) with da(z) = (1 - z^-1) a(z), counted from
            # the encoder cycle that first sees it (ss2tf: C (zI - Phi)^-1 B + D in powers of z)
            num, den = signal.ss2tf(Phi, (Phi @ Phi)[:, 2:3], np.eye(4)[2:3], Phi[2:3, 2:3])
            e = np.polymul(num[0], [1.0, -1.0])  # times (1 - z^-1), in powers of z (degree + 1)
            den_z = np.polymul(den, [1.0, 0.0])
            b = np.polysub(den_z, e)  # 1 - e_a / a
            b = np.concatenate([np.zeros(1 + self.settings.imu_latency_cycles), b])  # the first cycle after, + latency
            out.append((b / den_z[0], den_z / den_z[0]))
        return out
