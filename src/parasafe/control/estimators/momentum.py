"""Generalized-momentum observer in operational space, eq. (9)-(10), discrete at the control rate.

    F_ext^ = K_o ( M_x xd - p_0 - int_0^t (F_m - beta + F_ext^) dt )
    beta   = g_x + F_fr,x - C_x^T xd

With a well identified model the estimate follows F_ext with the first-order
error dynamics K_o^-1 dF^/dt + F^ = F_ext (time constant 1/k_o per axis).

This module is the observer's design (its gain and response); the compiled core runs its cycle
(src/core/momentum.cpp), and tests/reference/estimators.py keeps the Python cycle as the reference.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InputError
from ..settings import OBSERVER_GAIN_DEFAULT


class MomentumObserver:
    """The discrete momentum observer's design: its gain and its response (the cycle: src/core/momentum.cpp)."""

    name = "momentum"
    uses_imu = False

    def __init__(self, gain: ArrayLike = OBSERVER_GAIN_DEFAULT, dt: float = 1e-3):
        """``gain``: k_o (1/s), one value or one per axis (x, y, phi); ``dt``: the control cycle (s)."""
        gain = np.broadcast_to(np.asarray(gain, float), (3,)).copy()
        if not np.all(np.isfinite(gain)) or np.any(gain <= 0):
            raise InputError(f"observer gain must be > 0 per axis, got {gain.tolist()}")
        if gain.max() * dt >= 1.0:
            raise InputError(f"observer gain {gain.max()} 1/s is too high for dt = {dt} s (k_o dt must be < 1)")
        self.K_o = gain
        self.dt = dt

    def wrench_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, the discrete transfer function (b, a) in z^-1 from a wrench the model does not
        explain (external, or a model error) to the estimate: the discrete update of the module's
        equations gives F^_k = (1 - k_o h) F^_(k-1) + k_o h F_(k-1), the exact discretisation of
        the first-order lag. (The 30 Hz filter of the measured velocity is not in it: its lag is 5 ms against 50 ms.)"""
        return [(np.array([0.0, k * self.dt]), np.array([1.0, -(1.0 - k * self.dt)])) for k in self.K_o]

    def model_error_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """An error of the model's wrench reaches the estimate like an external wrench (it enters
        the momentum balance at the same place): ``wrench_response``."""
        return self.wrench_response()
