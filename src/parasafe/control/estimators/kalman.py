"""A Kalman filter on the generalized momentum, with the external wrench as a random walk.

Per platform axis j the momentum p = M_x xd obeys (eq. 4 with dM_x/dt = C_x + C_x^T, as in (9)-(10))

    dp/dt = u + F_ext,     u = F_m - beta,   beta = g_x + F_fr,x - C_x^T xd,

and the wrench is modelled as a random walk, dF_ext/dt = w with spectral density q (N^2/s). The
filter measures the momentum from the finite difference of the FK pose over one cycle,
y = M_x (x_k - x_{k-1}) / h, whose noise sigma_p = M_jj sigma_v comes from the encoders'
quantisation (it is not the controller's 30 Hz filtered velocity: that filter's 5 ms lag would be
the estimate's lag too). The gain is the steady-state Kalman gain (``steady_state``) of the
discretised model at the control rate.

In the continuous limit (omega h << 1) this is the Kalman-Bucy filter of a double integrator: the
estimate follows the wrench through

    F^'' + K1 F^' + K2 F^ = K2 F_ext,   K2 = omega^2,  K1 = sqrt(2) omega,  omega = (q / (sigma_p^2 h))^(1/4),

a second-order low-pass with damping 1/sqrt(2): a step is reached with ~4 % overshoot, a ramp is
followed with the lag K1 / K2 = sqrt(2) / omega. At the control rate the discrete filter's own
poles s = ln(z) / h give K1 and K2 (``K1``, ``K2``); the tests hold the twin to them.

This module is the filter's design (its gains and responses); the compiled core runs its cycle
(src/core/kalman.cpp), and tests/reference/estimators.py keeps the Python cycle as the reference.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InputError
from ..settings import KalmanSettings
from .steady_state import continuous_poles, integrator_chain, steady_state_gain, white_jerk_q


class MomentumKalman:
    """The design of the steady-state Kalman filter on (p, F_ext) per axis: its gains, error
    dynamics and responses (the cycle: src/core/kalman.cpp)."""

    name = "kalman"
    uses_imu = False

    def __init__(
        self,
        settings: KalmanSettings,
        dt: float,
        inertia: ArrayLike,
        friction: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
    ):
        """``inertia``: (3,) kg, kg, kg m^2, the diagonal of M_x at the pose the gains are designed
        for (the robot's home); the momentum noise is inertia * velocity_noise. ``friction``: the
        model's friction F_fr,x(J_qx, xd) (``Robot.friction_at``); given, the friction in beta is evaluated at the
        filter's own (finite-difference) velocity instead of the controller's 30 Hz filtered one."""
        self.friction = friction
        inertia = np.asarray(inertia, float)
        if inertia.shape != (3,) or not np.all(np.isfinite(inertia)) or np.any(inertia <= 0):
            raise InputError(f"kalman inertia must be 3 values > 0, got {inertia.tolist()}")
        self.settings = settings
        self.dt = float(dt)
        self.sigma_p = inertia * np.asarray(settings.velocity_noise)  # N s
        q = np.asarray(settings.wrench_rate_density) ** 2  # N^2/s
        A = integrator_chain(dt, 2)  # (p, F): dp = F dt
        C = np.array([[1.0, 0.0]])
        self.gain = np.zeros((3, 2))
        self.K1 = np.zeros(3)
        self.K2 = np.zeros(3)
        for j in range(3):
            K, _ = steady_state_gain(A, C, white_jerk_q(dt, q[j], 2), np.array([[self.sigma_p[j] ** 2]]))
            self.gain[j] = K[:, 0]
            s = continuous_poles(A, K, C, dt)
            self.K1[j] = float(-s.sum().real)  # s^2 + K1 s + K2 = (s - s1)(s - s2)
            self.K2[j] = float(np.prod(s).real)
        # the continuous-limit design values, for the record (see the module docstring)
        self.omega_design = (q / (self.sigma_p**2 * dt)) ** 0.25

    @property
    def omega(self) -> np.ndarray:
        """rad/s, natural frequency sqrt(K2) of the error dynamics at the control rate."""
        return np.sqrt(self.K2)

    @property
    def damping(self) -> np.ndarray:
        """Damping ratio K1 / (2 sqrt(K2)) of the error dynamics at the control rate."""
        return self.K1 / (2.0 * np.sqrt(self.K2))

    def _response(self, measured_share: float) -> list[tuple[np.ndarray, np.ndarray]]:
        """(b, a) in z^-1 per axis, from a wrench F_k (acting from t_k to t_k+1) to F^. With the
        momentum error e = p - p^ and the innovation i_k = e_(k-1) - h F^_(k-1) + c h F_(k-1),
        e_k = e_(k-1) + h F_(k-1) - h F^_(k-1) - k1 i_k and F^_k = F^_(k-1) + k2 i_k: a linear
        system (e, F^) driven by F. c is the share of the wrench's momentum the innovation sees
        in the cycle it acts: 1/2 for an external wrench (the finite-difference velocity is the mean
        over the cycle), 1 for an error of the model's wrench (it is missing from the prediction)."""
        h, c = self.dt, measured_share
        out = []
        for k1, k2 in self.gain:
            A = np.array([[1.0 - k1, -(1.0 - k1) * h], [k2, 1.0 - k2 * h]])
            B = np.array([h * (1.0 - k1 * c), k2 * h * c])
            # C (zI - A)^-1 B with C = [0, 1]: C adj(zI - A) B = z B1 + (A10 B0 - A00 B1)
            b = np.array([0.0, B[1], A[1, 0] * B[0] - A[0, 0] * B[1]])
            a = np.array([1.0, -np.trace(A), np.linalg.det(A)])
            out.append((b, a))
        return out

    def wrench_response(self, measured_share: float = 0.5) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, the discrete transfer function (b, a) in z^-1 from an external wrench F_k
        (acting from t_k to t_k+1) to the estimate: the closed form of the filter above.
        ``measured_share``: how much of the cycle's momentum gain the finite difference sees, 1/2 in
        continuous physics; a simulation integrating n semi-implicit Euler substeps per cycle
        moves the platform by h v + h^2 a (n + 1) / (2 n) in a cycle, a share of (n + 1) / (2 n)."""
        return self._response(measured_share)

    def model_error_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, (b, a) in z^-1 from an error of the model's wrench in cycle k to the estimate."""
        return self._response(1.0)
