"""Contact detection as Python ran it before the core (src/core/detection.cpp) replaced it
(control/detection.py states the rules): the reference the core is compared with."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from parasafe.control.detection import noise_warning
from parasafe.control.settings import DetectionSettings, ThresholdSettings
from parasafe.model.robot import ModelState
from reference.squeeze import QuasiStaticPath, SqueezeReading


def eps_r(th: ThresholdSettings, xd_d: np.ndarray, xdd_d: np.ndarray) -> np.ndarray:
    """floor + accel_gain |xdd_d| + velocity_gain |xd_d|, the motion term not held."""
    return np.asarray(th.floor) + motion_term(th, xd_d, xdd_d)


def motion_term(th: ThresholdSettings, xd_d: np.ndarray, xdd_d: np.ndarray) -> np.ndarray:
    return np.asarray(th.accel_gain) * np.abs(xdd_d) + np.asarray(th.velocity_gain) * np.abs(xd_d)


def exceeds(F: np.ndarray, eps: np.ndarray) -> bool:
    """Algorithm 1's test: |F_j| >= eps_j on any axis j."""
    return bool(np.any(np.abs(F) >= eps))


def eps_g(th: ThresholdSettings, eps_r: np.ndarray) -> np.ndarray:
    """max(eps_g_factor eps_r, eps_g_min), NaN-propagating."""
    return np.maximum(th.eps_g_factor * eps_r, np.asarray(th.eps_g_min))


class HeldThreshold:
    """eps_r with its motion term held in a task: held <- max(m, held exp(-h / motion_hold_s)), h the
    s since the last update."""

    def __init__(self, th: ThresholdSettings):
        self.th = th
        self.held = np.zeros(3)

    def update(self, xd_d: np.ndarray, xdd_d: np.ndarray, hold: bool, h: float) -> np.ndarray:
        m = motion_term(self.th, xd_d, xdd_d)
        decay = [math.exp(-h / tau) if tau > 0.0 else 0.0 for tau in self.th.motion_hold_s]
        self.held = np.maximum(m, self.held * np.array(decay)) if hold else m
        return np.asarray(self.th.floor) + self.held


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
    armed: bool = True  # the transient path runs (ThresholdSettings.arm_after_s after the start)

    @property
    def detected(self) -> bool:
        return self.transient or self.quasi_static


class NoiseMonitor:
    """The estimate's noise, online: per axis, m <- m + a_m (F^ - m) (time constant noise_mean_s)
    and, while no contact is detected, var <- var + a_v ((F^ - m)^2 - var) (noise_window_s) for the
    samples within noise_gate sigma of m (a contact's onset is left out; every sample until the
    detector arms), a running mean until a window's worth is learned. The variance starts at the
    calibrated level; ``raise_`` = max(noise_gain x max(sigma - noise, 0), noise_sigmas x sigma -
    floor, 0), zero on an axis whose
    calibrated noise is 0."""

    def __init__(self, thresholds: ThresholdSettings, dt: float):
        th = self.thresholds = thresholds
        self.dt = dt
        self.noise = np.asarray(th.noise, float)
        self.a_mean = 1.0 - math.exp(-dt / th.noise_mean_s)
        self.a_var = 1.0 - math.exp(-dt / th.noise_window_s)
        self.reset()

    def reset(self) -> None:
        self.mean: np.ndarray | None = None
        self.var = self.noise**2
        self.learned = np.zeros(3)  # samples learned per axis
        self.raise_ = np.zeros(3)
        self.above = 0  # cycles in a row with sigma above noise_warn_ratio x noise
        self.warning: str | None = None  # the one warning, once given

    @property
    def sigma(self) -> np.ndarray:
        return np.sqrt(self.var)

    def update(self, t: float, F_hat: np.ndarray, detected: bool, gated: bool = True) -> None:
        th = self.thresholds
        if self.mean is None:
            self.mean = np.array(F_hat, float)
            return
        d = F_hat - self.mean
        self.mean = self.mean + self.a_mean * d
        if not detected:
            ok = (self.noise > 0.0) & ((not gated) | (d * d <= th.noise_gate * th.noise_gate * self.var))
            # until a window's worth is learned, the running mean of the samples so far (the
            # calibrated level counting as one): the floor follows within cycles, not a window
            a = np.maximum(self.a_var, 1.0 / (self.learned + 2.0))
            self.var = np.where(ok, self.var + a * (d * d - self.var), self.var)
            self.learned = np.where(ok, self.learned + 1.0, self.learned)
        sigma = np.sqrt(self.var)
        to_sigmas = np.where(self.noise > 0.0, th.noise_sigmas * sigma - np.asarray(th.floor), 0.0)
        self.raise_ = np.maximum(np.maximum(th.noise_gain * np.maximum(sigma - self.noise, 0.0), to_sigmas), 0.0)
        self._watch(t)

    def _watch(self, t: float) -> None:
        """The warning: once sigma has stayed above noise_warn_ratio x the calibrated level (on a
        calibrated axis) for noise_window_s."""
        th = self.thresholds
        sigma = np.sqrt(self.var)
        above = bool(np.any((self.noise > 0.0) & (sigma > th.noise_warn_ratio * self.noise)))
        self.above = self.above + 1 if above else 0
        if self.warning is None and self.above * self.dt >= th.noise_window_s:
            self.warning = noise_warning(t, sigma, self.noise, self.raise_)


class Detector:
    """Both detection paths; ``update`` once per cycle after the estimator."""

    def __init__(self, settings: DetectionSettings = DetectionSettings(), dt: float = 1e-3):
        self.settings = settings
        self.thresholds = settings.thresholds if settings.thresholds is not None else ThresholdSettings()
        self.squeeze = QuasiStaticPath(settings.quasi_static, dt)
        self.noise = NoiseMonitor(self.thresholds, dt)
        self.held = HeldThreshold(self.thresholds)
        self.dt = dt
        self.last: Detection | None = None
        self.since_start_s = 0.0

    def reset(self) -> None:
        self.last = None
        self.held.held = np.zeros(3)
        self.squeeze.reset()
        self.noise.reset()
        self.since_start_s = 0.0

    def update(
        self,
        t: float,
        F_hat: np.ndarray,
        st: ModelState,
        xd_d: np.ndarray,
        xdd_d: np.ndarray,
        suspected: bool = False,
        task: bool = True,
        h: float | None = None,
    ) -> Detection:
        """One new sample, ``h`` s after the last (default: dt). ``suspected``: the caller already
        suspects a contact (the robot reacts to one, or is in a safe state): the noise monitor then
        learns nothing, as while a contact is detected. ``task``: the robot follows its task (the
        motion term is held)."""
        th = self.thresholds
        h = self.dt if h is None else h
        eps_r = self.held.update(xd_d, xdd_d, task, h) + self.noise.raise_  # the floor raised by the online noise
        eps_g_ = eps_g(th, eps_r)
        sq = self.squeeze.update(F_hat, st, xdd_d, h)
        armed = self.since_start_s >= th.arm_after_s - 1e-12  # the estimator's start (arm_after_s)
        self.since_start_s += h
        transient, gross = armed and exceeds(F_hat, eps_r), armed and exceeds(F_hat, eps_g_)
        det = Detection(transient, gross, sq.loaded, eps_r, eps_g_, sq.chain, sq, armed)
        self.noise.update(t, np.asarray(F_hat, float), det.detected or suspected, gated=armed)
        self.last = det
        return det
