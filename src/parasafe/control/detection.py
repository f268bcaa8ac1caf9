"""Contact detection: when does the estimated wrench say the robot is in contact.

Two paths run every cycle on the estimate F^ of ``control.estimators``:

- the *transient* path, the paper's: any |F^_j| >= eps_r,j (a reaction, Algorithm 1 line 4) or
  >= eps_g,j (zero-g, line 1). The thresholds follow the model error: a floor plus terms that
  grow with the commanded acceleration and velocity (where the model's error lives), see
  ``ThresholdSettings``; with both gains zero they are the paper's fixed thresholds.
- the *quasi-static* path (``control.squeeze``): a slow squeeze of a chain's elbow that stays
  below eps_r.

``exceeds`` is the one detection predicate: the planner, the data set generator and the metrics
use it, so "detected" means the same everywhere.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.robot import ModelState
from .settings import DetectionSettings, ThresholdSettings
from .squeeze import QuasiStaticPath, SqueezeReading

__all__ = ["Detection", "DetectionSettings", "Detector", "ThresholdSettings", "exceeds"]  # settings: control.settings


def exceeds(F: np.ndarray, eps: np.ndarray) -> bool:
    """Algorithm 1's test: |F_j| >= eps_j on any axis j."""
    return bool(np.any(np.abs(F) >= eps))


@dataclass
class Detection:
    """What the detector says in one cycle."""

    transient: bool  # any |F^_j| >= eps_r,j: a reaction (Algorithm 1 line 4)
    gross: bool  # any |F^_j| >= eps_g,j: zero-g (line 1)
    quasi_static: bool  # a chain's elbow is loaded (the squeeze path)
    eps_r: np.ndarray  # (3,) this cycle's reaction thresholds
    eps_g: np.ndarray  # (3,) this cycle's zero-g thresholds
    chain: int | None = None  # 1..3: the chain whose elbow the quasi-static path found loaded
    squeeze: SqueezeReading | None = None  # the quasi-static path's full reading

    @property
    def detected(self) -> bool:
        return self.transient or self.quasi_static


class Detector:
    """Both detection paths; ``update`` once per cycle after the estimator."""

    def __init__(self, settings: DetectionSettings = DetectionSettings(), dt: float = 1e-3):
        self.settings = settings
        self.thresholds = settings.thresholds if settings.thresholds is not None else ThresholdSettings()
        self.squeeze = QuasiStaticPath(settings.quasi_static, dt)
        self.last: Detection | None = None

    def reset(self) -> None:
        self.last = None
        self.squeeze.reset()

    def update(self, t: float, F_hat: np.ndarray, st: ModelState, xd_d: np.ndarray, xdd_d: np.ndarray) -> Detection:
        th = self.thresholds
        eps_r = th.eps_r(xd_d, xdd_d)
        eps_g = th.eps_g(eps_r)
        sq = self.squeeze.update(F_hat, st, xdd_d)
        self.last = Detection(exceeds(F_hat, eps_r), exceeds(F_hat, eps_g), sq.loaded, eps_r, eps_g, sq.chain, sq)
        return self.last
