"""Sensor models of the bench: quantised encoders and a noisy torque read-back."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.io import Measurement


@dataclass(frozen=True)
class SensorSettings:
    """Seeded sensor imperfections. Defaults are assumptions, not bench data sheets:

    - active encoders 2^20 counts/rev (6 urad): absolute encoders of direct drives;
    - passive encoders 2^14 counts/rev (0.022 deg): used only to seed the forward kinematics;
    - torque read-back noise 0.05 Nm (1 sigma, 0.1 % of the 50 Nm peak): current measurement noise.
    """

    active_counts: int = 2**20
    passive_counts: int = 2**14
    torque_noise: float = 0.05     # Nm, standard deviation
    noise_scale: float = 1.0       # multiplies every noise source (robustness sweeps: x1, x3, x10)
    seed: int = 0

    def __post_init__(self):
        for name in ("active_counts", "passive_counts"):
            v = getattr(self, name)
            if not (isinstance(v, int) and v > 0):
                raise ValueError(f"SensorSettings.{name} must be a positive integer, got {v!r}")
        for name in ("torque_noise", "noise_scale"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"SensorSettings.{name} must be finite and >= 0, got {v!r}")


def quantize(angle: np.ndarray, counts: int) -> np.ndarray:
    """Encoder reading: the angle rounded to the encoder's resolution 2 pi / counts."""
    step = 2.0 * np.pi / counts
    return np.round(np.asarray(angle) / step) * step


class Sensors:
    """Turns the twin's true joint state into what the bench's sensors report."""

    def __init__(self, settings: SensorSettings):
        self.settings = settings
        self.rng = np.random.default_rng(settings.seed)
        self.seq = 0
        s = settings
        # Quantisation error grows with the noise scale: coarser encoders by the same factor.
        scale = max(s.noise_scale, 1e-12)
        self._active_counts = max(1, int(round(s.active_counts / max(scale, 1.0))))
        self._passive_counts = max(1, int(round(s.passive_counts / max(scale, 1.0))))
        self._tau_sigma = s.torque_noise * s.noise_scale

    def read(self, t: float, qa: np.ndarray, qp: np.ndarray, tau_applied: np.ndarray) -> Measurement:
        self.seq += 1
        return Measurement(
            t=t, seq=self.seq,
            qa=quantize(qa, self._active_counts),
            qp=quantize(qp, self._passive_counts),
            tau=np.asarray(tau_applied, float) + self.rng.normal(0.0, self._tau_sigma, 3) if self._tau_sigma > 0
            else np.array(tau_applied, float))
