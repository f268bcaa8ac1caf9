"""The blended stiffness change as Python ran it before the core (src/core/stiffness_schedule.cpp)
replaced it."""

from __future__ import annotations

import numpy as np

from parasafe.control.impedance import STIFFNESS_BLEND_S


class StiffnessSchedule:
    """Diagonal stiffness K(t) that moves to a new value by a linear blend (see STIFFNESS_BLEND_S)."""

    def __init__(self, K: np.ndarray, blend: float = STIFFNESS_BLEND_S):
        self._from = np.array(K, float)
        self._to = np.array(K, float)
        self._t0 = -np.inf
        self.blend = blend

    def set(self, K_new: np.ndarray, t: float) -> None:
        self._from = self.at(t)
        self._to = np.array(K_new, float)
        self._t0 = t

    def at(self, t: float) -> np.ndarray:
        if self.blend <= 0:
            return self._to.copy()
        s = min(max((t - self._t0) / self.blend, 0.0), 1.0)
        return self._from + s * (self._to - self._from)

    @property
    def target(self) -> np.ndarray:
        return self._to.copy()
