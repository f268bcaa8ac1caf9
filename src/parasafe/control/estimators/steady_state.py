"""Steady-state Kalman gains of linear time-invariant models, and their equivalent continuous poles.

A filter that runs at a fixed rate on a time-invariant model converges to a constant gain; using
that gain from the first cycle costs a few matrix products per cycle instead of a covariance
update, and makes the filter an LTI system whose response can be written down. The a-priori
covariance P solves the filter's discrete algebraic Riccati equation (DARE)

    P = A P A^T - A P C^T (C P C^T + R)^-1 C P A^T + Q,

which is the control DARE of ``scipy.linalg.solve_discrete_are`` with (A^T, C^T) in place of (A, B).
"""

from __future__ import annotations

from math import factorial

import numpy as np
from scipy.linalg import solve_discrete_are

from ... import _core
from ...errors import InputError


def white_jerk_q(h: float, q: float, order: int) -> np.ndarray:
    """Process noise of a chain of ``order`` integrators driven by white noise of spectral density
    ``q`` at its top, over one step ``h`` (exact discretisation): Q_ij = q h^(2n-1-i-j) / ((n-1-i)! (n-1-j)! (2n-1-i-j))
    with n = order, rows from the lowest derivative (position) to the highest."""
    n = order
    Q = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            a, b = n - 1 - i, n - 1 - j
            Q[i, j] = q * h ** (a + b + 1) / (factorial(a) * factorial(b) * (a + b + 1))
    return Q


def integrator_chain(h: float, order: int) -> np.ndarray:
    """Transition matrix of ``order`` integrators over one step h (position, velocity, ...):
    A_ij = h^(j-i) / (j-i)!, the core's (the estimators' per-cycle prediction uses the same one)."""
    return _core.integrator_chain(float(h), int(order))


def steady_state_gain(A: np.ndarray, C: np.ndarray, Q: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(K, P): the filter gain of the measurement update x+ = x- + K (y - C x-) and the a-priori
    covariance P, for x_{k+1} = A x_k + w (cov Q), y = C x + v (cov R)."""
    try:
        P = solve_discrete_are(A.T, C.T, Q, R)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise InputError(f"no steady-state Kalman gain for these noise parameters ({exc})") from None
    S = C @ P @ C.T + R
    K = np.linalg.solve(S.T, (P @ C.T).T).T
    if not np.all(np.isfinite(K)):
        raise InputError("no finite steady-state Kalman gain for these noise parameters")
    return K, P


def continuous_poles(A: np.ndarray, K: np.ndarray, C: np.ndarray, h: float) -> np.ndarray:
    """Poles s = ln(z) / h of the filter's error dynamics e+ = (I - K C) A e (1/s): the continuous
    system whose samples decay exactly like the filter's error."""
    z = np.linalg.eigvals((np.eye(A.shape[0]) - K @ C) @ A)
    return np.log(z.astype(complex)) / h
