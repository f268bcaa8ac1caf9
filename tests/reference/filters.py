"""The encoder velocity filter as Python ran it before the core (src/core/filters.cpp) replaced it."""

from __future__ import annotations

import math

import numpy as np

from parasafe.control.filters import VELOCITY_CUTOFF_HZ
from parasafe.model.validation import as_number


class VelocityEstimator:
    """Backward difference followed by a discrete first-order low-pass.

    The low-pass is the exact (zero-order-hold) discretisation of
    1 / (1 + s / (2 pi f_c)): y += alpha (u - y), alpha = 1 - exp(-2 pi f_c dt).
    """

    def __init__(self, n: int, dt: float = 1e-3, cutoff_hz: float = VELOCITY_CUTOFF_HZ):
        """``n`` signals sampled every ``dt`` (s), low-passed at ``cutoff_hz`` (Hz)."""
        self.n = int(as_number(n, "n", low=1, integer=True))
        self.dt = as_number(dt, "dt", low=0, low_open=True)
        self.cutoff_hz = as_number(cutoff_hz, "cutoff_hz", low=0, low_open=True)
        self.alpha = 1.0 - math.exp(-2.0 * math.pi * self.cutoff_hz * self.dt)
        self.reset()

    def reset(self, q: np.ndarray | None = None) -> None:
        self._last = None if q is None else np.array(q, dtype=float)
        self.value = np.zeros(self.n)

    def update(self, q: np.ndarray, dt: float | None = None) -> np.ndarray:
        """New encoder sample -> filtered velocity (the first sample gives zero).

        ``dt``: time since the previous sample when it is not the nominal cycle (a lost
        frame in between makes it 2 dt); the difference quotient and the filter use it."""
        q = np.asarray(q, dtype=float)
        if self._last is not None:
            h = self.dt if dt is None else dt
            raw = (q - self._last) / h
            alpha = self.alpha if h == self.dt else 1.0 - math.exp(-2.0 * math.pi * self.cutoff_hz * h)
            self.value = self.value + alpha * (raw - self.value)
        self._last = q.copy()
        return self.value
