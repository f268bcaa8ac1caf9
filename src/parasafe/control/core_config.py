"""The compiled cycle's configuration (``parasafe._core.ControllerConfig``) from the controller's
settings: each core config struct is filled field by field, by name, from its settings dataclass,
so both sides name a parameter the same and declare it once (docs/core.md)."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np

from .. import _core
from ..contact.classify import Classifier
from ..model.robot import Robot
from .core_fill import fill, fill_some
from .detection import noise_warning
from .estimators import Estimator, ImuFusion, MomentumKalman, MomentumObserver, make_estimator
from .events import from_core as events_from_core
from .filters import VELOCITY_CUTOFF_HZ
from .impedance import STIFFNESS_BLEND_S
from .planner import PlannerEvents
from .settings import (
    ControllerSettings,
    DetectionSettings,
    ReactionSettings,
    SupervisorSettings,
    default_thresholds,
    resolve_kind,
)
from .supervisor import RELEASE_MAX
from .trajectory import core_limits

# the brake's release of a squeeze (brake_release.hpp): the low-pass of the added wrench (the paper
# observer's own time constant, with which the release was first measured to work) and the level
# below which it ends
RELEASE_FILTER_S = 0.05  # s
RELEASE_DONE_N = 0.05  # N (Nm)


def detection_config(settings: DetectionSettings, kind: str) -> _core.DetectionConfig:
    """The detector's config; thresholds None: those tuned for the estimator ``kind``."""
    c = _core.DetectionConfig()
    thresholds = settings.thresholds if settings.thresholds is not None else default_thresholds(kind)
    fill(c.thresholds, thresholds)
    fill(c.quasi_static, settings.quasi_static)
    return c


def supervisor_config(settings: SupervisorSettings) -> _core.SupervisorConfig:
    return fill(_core.SupervisorConfig(), settings, release_max=RELEASE_MAX)


def release_config(settings: ControllerSettings) -> _core.BrakeReleaseConfig:
    return fill(
        _core.BrakeReleaseConfig(),
        release_filter_s=RELEASE_FILTER_S,
        release_done_N=RELEASE_DONE_N,
        rest_speed=settings.reaction.rest_speed,
    )


def clock_config(settings: ControllerSettings) -> _core.SampleClockConfig:
    return fill(_core.SampleClockConfig(), dt=settings.dt, max_stale_cycles=settings.supervisor.max_stale_cycles)


def reaction_config(settings: ReactionSettings) -> _core.ReactionConfig:
    """ReactionSettings field by field (the strategy and start_from by name)."""
    c = _core.ReactionConfig()
    for f in dataclasses.fields(settings):
        value = getattr(settings, f.name)
        setattr(c, f.name, core_limits(value) if f.name == "limits" else value)
    return c


def estimator_gains(config: Any, est: Estimator) -> None:
    """The estimator's configs and the gains designed in Python (the steady-state Kalman gains) into
    the controller config ``config``."""
    if isinstance(est, MomentumObserver):
        config.estimator = _core.EstimatorKind.MOMENTUM
        fill(config.momentum, gain=est.K_o, dt=est.dt)
    elif isinstance(est, MomentumKalman):
        config.estimator = _core.EstimatorKind.KALMAN
        fill_some(config.kalman, est.settings, dt=est.dt)
        fill(config.kalman_gains, gain=est.gain)
    else:
        assert isinstance(est, ImuFusion)
        config.estimator = _core.EstimatorKind.FUSION
        fill_some(config.fusion, est.settings, dt=est.dt)
        fill(
            config.fusion_gains,
            **{k: getattr(est, k) for k in ("C_xy", "C_phi", "K_x", "K_y", "K_phi")},
            **{k: getattr(est, k)[:, 0] for k in ("K_x_pose", "K_y_pose", "K_phi_pose")},
        )


def controller_config(
    settings: ControllerSettings, robot: Robot, K: np.ndarray, D_xi: np.ndarray, estimator: Estimator | None = None
) -> Any:
    """Everything the compiled cycle reads, from ``settings`` (the estimator resolved by the declared
    sensors, as the controller resolves it); ``estimator``: its design, if made already."""
    s = settings
    has_imu = s.estimator.platform_imu
    kind = resolve_kind(s.estimator.kind, has_imu)
    c = _core.ControllerConfig()
    c.dt, c.K, c.D_xi = s.dt, np.asarray(K, float), np.asarray(D_xi, float)
    fill(c.velocity, dt=s.dt, cutoff_hz=VELOCITY_CUTOFF_HZ)
    c.clock = clock_config(s)
    estimator_gains(c, estimator if estimator is not None else make_estimator(s.estimator, s.dt, robot, has_imu))
    c.detection = detection_config(s.detection, kind)
    c.supervisor = supervisor_config(s.supervisor)
    c.release = release_config(s)
    c.reaction = reaction_config(s.reaction)
    margins = dataclasses.replace(
        s.supervisor.margins(),
        step_length_max=s.reaction.elbow_opening_step_max,
        step_rotation_max=s.reaction.elbow_opening_rotation_max,
    )
    c.margins = margins.core()
    c.squeeze_lever_m = s.detection.quasi_static.lever_m
    c.squeeze_distance_m = s.detection.quasi_static.max_distance_m
    c.squeeze_rest_floor_Nm = s.detection.quasi_static.rest_torque_Nm
    c.stiffness_blend_s = STIFFNESS_BLEND_S
    return c


def compiled_events(core: _core.Controller, classifier: Classifier | None) -> PlannerEvents:
    """What the compiled cycle's planner saw and did, as ``PlannerEvents``."""
    return events_from_core(core.planner.events, None if classifier is None else classifier.name)


def compiled_warnings(core: _core.Controller, settings: ControllerSettings) -> list[str]:
    """The compiled cycle's one-line warnings of the run (the noise monitor's, as the log states it)."""
    if not core.noise_warned:
        return []
    kind = resolve_kind(settings.estimator.kind, settings.estimator.platform_imu)
    th = settings.detection.thresholds if settings.detection.thresholds is not None else default_thresholds(kind)
    noise = np.asarray(th.noise, float)
    return [
        noise_warning(
            core.noise_warned_t, np.asarray(core.noise_warned_sigma), noise, np.asarray(core.noise_warned_raise)
        )
    ]
