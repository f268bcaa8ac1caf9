"""Generalized-momentum observer in operational space, eq. (9)-(10), discrete at the control rate.

    F_ext^ = K_o ( M_x xd - p_0 - int_0^t (F_m - beta + F_ext^) dt )
    beta   = g_x + F_fr,x - C_x^T xd

With a well identified model the estimate follows F_ext with the first-order
error dynamics K_o^-1 dF^/dt + F^ = F_ext (time constant 1/k_o per axis).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from ...errors import InputError
from ...model.robot import ModelState
from ..io import ImuSample
from ..settings import OBSERVER_GAIN_DEFAULT


class MomentumObserver:
    """Discrete momentum observer; call ``update`` once per cycle with the model state and F_m."""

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
        self.F_hat = np.zeros(3)
        self._integral: np.ndarray | None = None  # N s, int (F_m - beta + F^) dt since the start
        self._p0: np.ndarray | None = None  # N s, the momentum at the start

    def reset(self) -> None:
        self.F_hat = np.zeros(3)
        self._integral = None

    def wrench_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """Per axis, the discrete transfer function (b, a) in z^-1 from a wrench the model does not
        explain (external, or a model error) to the estimate: the update above gives
        F^_k = (1 - k_o h) F^_(k-1) + k_o h F_(k-1), the exact discretisation of the first-order lag.
        (The 30 Hz filter of the measured velocity is not in it: its lag is 5 ms against 50 ms.)"""
        return [(np.array([0.0, k * self.dt]), np.array([1.0, -(1.0 - k * self.dt)])) for k in self.K_o]

    def model_error_response(self) -> list[tuple[np.ndarray, np.ndarray]]:
        """An error of the model's wrench reaches the estimate like an external wrench (it enters
        the momentum balance at the same place): ``wrench_response``."""
        return self.wrench_response()

    def update(
        self,
        st: ModelState,
        F_m: np.ndarray,
        dt: float | None = None,
        imu: ImuSample | None = None,
        t: float | None = None,
    ) -> np.ndarray:
        """One step: st holds M_x, C_x, g_x, F_fr,x and xd of this cycle; F_m the motor wrench
        (from the measured motor torques, F_m = J_xqa^-T tau). ``dt``: time since the previous
        update when it is not the nominal cycle (lost frames); ``imu`` and ``t`` are not used.
        Returns the new estimate."""
        p = st.M @ st.xd
        if self._integral is None or self._p0 is None:  # start: no external wrench assumed
            self._p0 = p
            self._integral = np.zeros(3)
            return self.F_hat
        beta = st.g + st.F_fr - st.C.T @ st.xd
        self._integral += (F_m - beta + self.F_hat) * (self.dt if dt is None else dt)
        self.F_hat = self.K_o * (p - self._p0 - self._integral)
        return self.F_hat
