"""Sensor models of the bench: quantised encoders and a noisy torque read-back."""

from __future__ import annotations

import numpy as np

from ..control.io import Measurement
from .settings import SensorSettings

__all__ = ["SensorSettings", "Sensors"]  # SensorSettings: declared in sim.settings


class Sensors:
    """Turns the twin's true joint state into what the bench's sensors report."""

    NOISE_BLOCK = 1024  # cycles of torque noise drawn at once (the stream is the same as drawn per cycle)

    def __init__(self, settings: SensorSettings):
        self.settings = settings
        self.rng = np.random.default_rng(settings.seed)
        self.seq = 0
        s = settings
        # Quantisation error grows with the noise scale: coarser encoders by the same factor.
        scale = max(s.noise_scale, 1e-12)
        self._active_counts = max(1, int(round(s.active_counts / max(scale, 1.0))))
        self._passive_counts = max(1, int(round(s.passive_counts / max(scale, 1.0))))
        self._step = np.repeat(2.0 * np.pi / np.array([self._active_counts, self._passive_counts]), 3)
        self._tau_sigma = s.torque_noise * s.noise_scale
        self._noise = np.zeros((0, 3))
        self._k = 0

    def _torque_noise(self) -> np.ndarray:
        if self._k >= len(self._noise):
            self._noise = self.rng.normal(0.0, self._tau_sigma, (self.NOISE_BLOCK, 3))
            self._k = 0
        self._k += 1
        return self._noise[self._k - 1]

    def read(self, t: float, qa: np.ndarray, qp: np.ndarray, tau_applied: np.ndarray) -> Measurement:
        """The sensors' sample at time t (s) of the true joint angles qa, qp (3,) (rad) and the applied
        torques (3,) (Nm): each angle rounded to its encoder's resolution 2 pi / counts, the torques
        with their read-back noise."""
        return self.read_joints(t, np.concatenate((qa, qp), dtype=float), tau_applied)

    def read_joints(self, t: float, q: np.ndarray, tau_applied: np.ndarray) -> Measurement:
        """``read`` with both encoders' angles in one fresh float array ``q`` (6,), qa then qp, which
        the sample takes over (rounded in place: the twin's cycle makes no copy of it)."""
        self.seq += 1
        step = self._step
        np.divide(q, step, out=q)  # np.round's rounding to a multiple of the step, in place
        np.rint(q, out=q)
        np.multiply(q, step, out=q)
        tau = np.add(tau_applied, self._torque_noise()) if self._tau_sigma > 0 else np.array(tau_applied, float)
        return Measurement(t=t, seq=self.seq, qa=q[:3], qp=q[3:], tau=tau)
