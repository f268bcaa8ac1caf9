"""Contact detection: when does the estimated wrench say the robot is in contact.

Two paths run every cycle on the estimate F^ of ``control.estimators``:

- the *transient* path, the paper's: any |F^_j| >= eps_r,j (a reaction, Algorithm 1 line 4) or
  >= eps_g,j (zero-g, line 1). The thresholds follow the model error: a floor plus terms that
  grow with the commanded acceleration and velocity (where the model's error lives), see
  ``ThresholdSettings``; with both gains zero they are the paper's fixed thresholds.
- the *quasi-static* path (``control.squeeze``): a slow squeeze of a chain's elbow that stays
  below eps_r.

The floor holds at the noise it was fitted at (``ThresholdSettings.noise``). ``NoiseMonitor``
measures the estimate's noise online, 1 sigma of F^ about its short mean while no contact is
detected, and raises the floor by ``noise_gain`` x what exceeds the calibrated level; far above it
the detector warns once, with the detection delay the raise costs (``NoiseMonitor.warning``).

``exceeds`` is the one detection predicate: the planner, the data set generator and the metrics
use it, so "detected" means the same everywhere.
"""

from __future__ import annotations

import math

import numpy as np

from .. import _core
from .core_fill import fill
from .settings import DetectionSettings, ThresholdSettings

# the detector runs in the core (detection.hpp); here: its settings, the warning's text, calibration
__all__ = ["CONTACT_RAMP_PER_S", "DetectionSettings", "ThresholdSettings", "exceeds", "noise_level", "noise_warning"]


def eps_r_series(thresholds: ThresholdSettings, xd_d: np.ndarray, xdd_d: np.ndarray, dt: float) -> np.ndarray:
    """(n, 3) eps_r over a task's commanded velocities and accelerations (n, 3), sampled every ``dt``
    s, as the detector computes it while the robot follows the task (the motion terms held), without
    the online noise's raise."""
    held = _core.HeldThreshold(fill(_core.ThresholdConfig(), thresholds))
    return np.array([held.update(v, a, h=dt) for v, a in zip(np.asarray(xd_d, float), np.asarray(xdd_d, float))])


def eps_g(thresholds: ThresholdSettings, eps_r: np.ndarray) -> np.ndarray:
    """The zero-g thresholds that go with the reaction thresholds ``eps_r`` (3,)."""
    return np.asarray(_core.eps_g(fill(_core.ThresholdConfig(), thresholds), np.asarray(eps_r, float)))


def exceeds(F: np.ndarray, eps: np.ndarray) -> bool:
    """Algorithm 1's test: |F_j| >= eps_j on any axis j (the core's, as the cycle runs it)."""
    return bool(_core.exceeds(np.asarray(F, float), np.asarray(eps, float)))


# The slowest contact onset the delay a raised floor costs is stated for: a force ramping at 1 N/ms
# (the 1-4 N/ms of a contact, control.settings WRENCH_RATE_DENSITY_DEFAULT) on x, y, and that
# force at the platform radius (0.107 m) on phi.
CONTACT_RAMP_PER_S = np.array([1000.0, 1000.0, 107.0])  # N/s, N/s, Nm/s


def noise_warning(t: float, sigma: np.ndarray, noise: np.ndarray, raise_: np.ndarray) -> str:
    """The noise monitor's one warning at ``t`` (s): the estimate's noise ``sigma`` against the
    calibrated ``noise`` (N, N, Nm, 1 sigma) and the thresholds' ``raise_``, with the delay it costs."""
    ratio = np.max(sigma[noise > 0.0] / noise[noise > 0.0])
    delay_ms = 1e3 * raise_ / CONTACT_RAMP_PER_S
    return (
        f"t={t:.3f} s: the estimate's noise is {ratio:.1f} x its calibrated level (1 sigma "
        f"{np.round(sigma, 3).tolist()} against {np.round(noise, 3).tolist()} N, N, Nm): "
        f"detection thresholds raised by {np.round(raise_, 2).tolist()} N, N, Nm, a contact ramping "
        f"at 1 N/ms (0.107 Nm/ms on phi) is detected up to {delay_ms.max():.1f} ms later"
    )


def noise_level(F_hat: np.ndarray, dt: float, thresholds: ThresholdSettings = ThresholdSettings()) -> np.ndarray:
    """(3,) the largest 1 sigma ``NoiseMonitor`` (with ``thresholds``' time constants and gate)
    reaches on the free-motion estimates ``F_hat`` (n, 3), sampled every ``dt`` s, after its first
    noise_window_s: the calibrated level ``ThresholdSettings.noise`` of that estimator. The monitor
    starts from the variance of one sample's change, halved (white noise's per sample)."""
    F = np.asarray(F_hat, float)
    start = np.sqrt(np.maximum(0.5 * np.var(np.diff(F, axis=0), axis=0), 1e-12))
    monitor = _core.NoiseMonitor(fill(_core.ThresholdConfig(), thresholds, noise=np.asarray(start, float)), dt)
    skip = int(math.ceil(thresholds.noise_window_s / dt))
    worst = np.zeros(3)
    for k, f in enumerate(F):
        monitor.update(f, False)
        if k >= skip:
            worst = np.maximum(worst, monitor.sigma)
    return worst
