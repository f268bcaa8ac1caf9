"""The one build path: from a scenario spec (SI) to a twin, a controller and the channel between them.

``build(scenario) -> Setup`` is what ``parasafe run``, ``check``, ``render``, ``view``, ``bench``
and the data-set generator use. Its pieces are public so that a study that needs another shape
(the soak keeps one twin running and builds a new controller per episode) assembles the same
objects the same way:

- ``robot_models``: the robot file and the model error -> (true parameters for the twin,
  nominal parameters for the controller);
- ``controller_settings``: the scenario's [controller] and [reaction] tables -> ControllerSettings
  (the only place the spec meets the controller's settings);
- ``make_classifier`` / ``make_controller``: Algorithm 1's classifiers, the controller;
- ``place_obstacle`` / ``obstacle_model``: where the obstacle stands, and the twin's body for it;
- ``make_twin``, ``channel``: the twin with its sensors, and the bus.

Before anything runs, ``experiments.checks`` rejects what cannot run (ConfigError naming file, key
and value) and returns one-line warnings for what runs but will not show what was asked.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..contact.classify import Classifier, OracleClassifier
from ..control.controller import Controller, ControllerSettings
from ..control.detection import DetectionSettings, ThresholdSettings
from ..control.estimators import EstimatorSettings, default_thresholds, resolve_kind
from ..control.planner import ReactionSettings
from ..control.reactions import STRATEGIES
from ..control.speed_limit import SpeedCap
from ..control.squeeze import QuasiStaticSettings
from ..control.trajectory import MotionLimits, PlannedTrajectory
from ..errors import ConfigError, InputError
from ..model.params import RobotParams, read_params
from ..model.robot import Robot
from ..sim.model_error import ModelError
from ..sim.obstacles import Obstacle
from ..sim.placement import first_contact, place_clamping, place_collision
from ..sim.runner import Channel, ClosedLoop
from ..sim.sensors import SensorSettings
from ..sim.twin import Twin
from . import checks
from .calibrate import Calibration, read_calibration
from .logs import scenario_logging
from .scenario import ObstacleSpec, Scenario

log = logging.getLogger("parasafe.scenario")


# ------------------------------------------------------------------------- robot and model error
def robot_params(scenario: Scenario) -> RobotParams:
    """The robot file the scenario names (relative to the scenario file), read and validated."""
    try:
        return read_params(scenario.robot_file)
    except ConfigError as exc:
        if exc.key != "<file>" or exc.file != str(scenario.robot_file):
            raise  # a malformed robot file: its own file, key and value
        raise ConfigError(scenario.source, "robot", scenario.robot, f"robot file: {exc.problem}") from None


def model_error(scenario: Scenario) -> ModelError:
    """The twin's parameter error of the scenario's [twin] table (random part off with model_error = false)."""
    tw = scenario.twin
    random = tw.model_error
    return ModelError(
        mass=tw.mass_error if random else 0.0,
        inertia=tw.inertia_error if random else 0.0,
        friction=tw.friction_error if random else 0.0,
        geometry=tw.geometry_error,
        seed=scenario.seed,
        mass_scale=tw.mass_scale,
        inertia_scale=tw.inertia_scale,
        friction_scale=tw.friction_scale,
    )


def robot_models(scenario: Scenario) -> tuple[RobotParams, RobotParams]:
    """(true parameters for the twin, nominal parameters for the controller; with a
    ``controller.calibration`` file, the controller's carry its corrections)."""
    true, nominal = model_error(scenario).apply(robot_params(scenario))
    cal = calibration(scenario)
    return true, (nominal if cal is None else cal.apply(nominal))


def estimator_kind(scenario: Scenario) -> str:
    """The estimator the scenario runs: its ``controller.estimator``, with "auto" resolved for the
    twin, which carries a platform IMU (``control.estimators.resolve_kind``)."""
    return resolve_kind(scenario.controller.estimator, has_imu=True)


def calibration(scenario: Scenario) -> Calibration | None:
    """The scenario's ``controller.calibration`` file, read (None: none)."""
    path = scenario.controller.calibration
    if path is None:
        return None
    cal = read_calibration(path)
    if cal.estimator != estimator_kind(scenario):
        raise ConfigError(
            scenario.source,
            "controller.calibration",
            path,
            f"was fitted for the {cal.estimator} estimator, the scenario runs {estimator_kind(scenario)}",
        )
    return cal


def thresholds(scenario: Scenario) -> ThresholdSettings:
    """The detection thresholds: the estimator's tuned ones, or the calibration's, with the keys the
    scenario sets (eps_r, accel_gain, velocity_gain, eps_g_factor) on top."""
    c = scenario.controller
    cal = calibration(scenario)
    th = default_thresholds(estimator_kind(scenario)) if cal is None else cal.thresholds
    return dataclasses.replace(
        th,
        eps_g_factor=c.eps_g_factor,
        floor=th.floor if c.eps_r is None else c.eps_r,
        accel_gain=th.accel_gain if c.accel_gain is None else c.accel_gain,
        velocity_gain=th.velocity_gain if c.velocity_gain is None else c.velocity_gain,
    )


# ------------------------------------------------------------------------- controller
def controller_settings(scenario: Scenario) -> ControllerSettings:
    """The controller's settings from the scenario's [controller] and [reaction] tables (SI).
    Keys the scenario does not have keep ControllerSettings' own defaults."""
    c, r = scenario.controller, scenario.reaction
    return ControllerSettings(
        stiffness=c.stiffness,  # a 3-tuple already (config.read_table)
        damping_ratio=(c.damping_ratio,) * 3,
        estimator=EstimatorSettings(kind=estimator_kind(scenario), gain=(c.observer_gain,) * 3),
        detection=DetectionSettings(
            thresholds=thresholds(scenario),
            quasi_static=QuasiStaticSettings(
                enabled=c.quasi_static, squeeze_N=c.squeeze_threshold, lever_m=c.squeeze_lever
            ),
        ),
        reaction=ReactionSettings(
            strategy=r.strategy,
            stiffness=r.stiffness,
            distance=r.distance,
            opening_angle=r.opening_angle,
            elbow_opening_angle=r.elbow_opening_angle,
            clearance=r.clearance,
            max_releases=r.max_releases,
            eps_g_grace_s=r.eps_g_grace,
            zero_g_settle_s=r.zero_g_settle,
            torque_margin=r.torque_margin,
            start_from=r.start_from,
            limits=MotionLimits(r.max_velocity, r.max_acceleration, r.max_jerk),
        ),
    )


def make_classifier(scenario: Scenario, model_dir: str | Path | None = None) -> Classifier:
    """The classifiers of Algorithm 1 for this scenario: the shipped FNNs ("default"), a model
    directory from `parasafe train`, or the scenario's ground truth ("oracle"). "auto" (the default)
    is the FNNs for strategy auto and the ground truth for a forced strategy: a user who forces
    the structure opening on a clamping scenario means that scenario's chain (asking the FNNs
    instead could silently turn the opening into a hold when they answer "collision")."""
    kind = scenario.reaction.classifier if model_dir is None else str(model_dir)
    if kind == "auto":
        kind = "default" if scenario.reaction.strategy == "auto" else "oracle"
    ob = scenario.obstacle
    if kind == "oracle":
        if ob is None:
            return OracleClassifier("collision")
        return OracleClassifier(ob.kind, ob.chain if ob.kind == "clamping" else None)
    from ..contact.fnn import load_classifier

    return load_classifier(None if kind == "default" else kind)


def make_controller(
    scenario: Scenario,
    robot: Robot,
    task: PlannedTrajectory,
    model_dir: str | Path | None = None,
    settings: ControllerSettings | None = None,
) -> Controller:
    """A controller on ``robot`` (the nominal model) following ``task``, configured by the scenario."""
    settings = controller_settings(scenario) if settings is None else settings
    needs_chain = STRATEGIES[settings.reaction.strategy].needs_chain
    classifier = make_classifier(scenario, model_dir) if needs_chain else None
    return Controller(robot, task, settings, classifier)


# ------------------------------------------------------------------------- obstacle
@dataclass(frozen=True)
class PlannedContact:
    """Where the planned motion (kinematics only) first meets the obstacle."""

    time_s: float | None  # s, None: never touched
    bodies: tuple[str, ...]

    def as_dict(self) -> dict:
        return {"planned_first_contact_s": self.time_s, "planned_bodies": list(self.bodies)}


def obstacle_model(
    spec: ObstacleSpec, position: np.ndarray | Sequence[float], pads: np.ndarray | None = None
) -> Obstacle:
    """The twin's body for the obstacle ``spec`` at ``position`` (m); ``pads``: a clamped object's
    two pad directions (unit vectors towards link 1 and link 2). Unset springs and masses come from
    the body region (sim.obstacles); ``mass`` and ``damping_ratio`` are the held region's (on the
    arm) or the fixed mount's contact plate's."""
    held = spec.mount == "held"
    mounting = (
        dict(mass=spec.mass, hold_stiffness=spec.anchor_stiffness, hold_damping_ratio=spec.damping_ratio)
        if held
        else dict(pad_mass=spec.mass, pad_damping_ratio=spec.damping_ratio)
    )
    return Obstacle(
        spec.kind,
        (float(position[0]), float(position[1])),
        spec.radius,
        region=spec.region,
        mount=spec.mount,
        stiffness=spec.stiffness,
        chain=spec.chain if spec.kind == "clamping" else None,
        friction=spec.friction,
        pad_directions=None if pads is None else tuple(map(tuple, pads)),
        **mounting,
    )


def place_obstacle(scenario: Scenario, robot: Robot, task: PlannedTrajectory) -> tuple[np.ndarray, np.ndarray | None]:
    """(centre (2,) m, pad directions or None) of the scenario's obstacle: its explicit position,
    or where its body passes at fraction ``at`` of the task. A clamped object's pads face the
    elbow's links where it is placed."""
    ob = scenario.required_obstacle("placing the obstacle")
    pads = None
    try:
        if ob.kind == "clamping":
            placed, pads = place_clamping(robot, task, ob.chain, ob.radius, ob.at)
        elif ob.position is None:
            placed = place_collision(robot, task, ob.body, ob.radius, ob.chain, ob.link, ob.s, ob.at)
    except InputError as exc:  # the placement's own words, with the file and the key that chose it
        raise ConfigError(scenario.source, "obstacle.at", ob.at, str(exc)) from None
    pos = np.array(ob.position, float) if ob.position is not None else placed
    return pos, pads


def planned_contact(robot: Robot, task: PlannedTrajectory, position: ArrayLike, radius: float) -> PlannedContact:
    """When and where the planned ``task`` first touches an obstacle of ``radius`` (m) at ``position`` (m)."""
    t, bodies = first_contact(robot, task, position, radius)
    return PlannedContact(t, tuple(bodies))


# ------------------------------------------------------------------------- the task
def plan_task(scenario: Scenario, robot: Robot) -> tuple[PlannedTrajectory, SpeedCap | None]:
    """(the task, its ISO/TS 15066 speed cap or None): with ``motion.body_region`` every robot point
    is kept at the permitted speed for it on ``robot`` (the controller's model; control.speed_limit)."""
    m = scenario.motion
    if m.body_region is None:
        return m.plan(), None
    try:
        return m.speed_cap(robot)
    except InputError as exc:
        raise ConfigError(scenario.source, "motion.body_region", m.body_region, str(exc)) from None


# ------------------------------------------------------------------------- twin and bus
def sensor_settings(scenario: Scenario) -> SensorSettings:
    return SensorSettings(noise_scale=scenario.twin.noise_scale, seed=scenario.seed)


def make_twin(
    scenario: Scenario, params: RobotParams, obstacles: Iterable[Obstacle] = (), x0: ArrayLike | None = None
) -> Twin:
    """The twin with the scenario's sensors and drives, at rest at x0 (default: motion.start)."""
    return Twin(
        params,
        list(obstacles),
        sensor_settings(scenario),
        x0=scenario.start if x0 is None else x0,
        torque_scale=scenario.twin.torque_scale,
    )


def channel(scenario: Scenario) -> Channel:
    return Channel(scenario.twin.delay_cycles, scenario.twin.drop_rate, scenario.seed)


# ------------------------------------------------------------------------- the whole setup
@dataclass
class Setup:
    """Everything one run of a scenario needs, built and checked, nothing run yet."""

    scenario: Scenario
    twin: Twin
    controller: Controller
    task: PlannedTrajectory
    obstacle: Obstacle | None
    planned: PlannedContact | None
    channel: Channel
    warnings: list[str] = field(default_factory=list)
    speed_cap: SpeedCap | None = None  # the ISO/TS 15066 speed cap of a task with motion.body_region

    def loop(self) -> ClosedLoop:
        """The closed loop of this setup (twin, controller, bus): ``step()`` runs one cycle."""
        return ClosedLoop(self.twin, self.controller, self.channel)

    @property
    def check(self) -> dict | None:
        """The planned contact as metrics.json writes it (None without an obstacle)."""
        return None if self.planned is None else self.planned.as_dict()

    def __iter__(self) -> Iterator[object]:
        # unpacking as (twin, controller, obstacle, check), for code written before Setup
        return iter((self.twin, self.controller, self.obstacle, self.check))


def build(scenario: Scenario, model_dir: str | Path | None = None, warn: bool = True) -> Setup:
    """Twin, controller, obstacle, planned contact and bus of ``scenario``, checked before running:
    ConfigError (file, key, value) for what cannot run; one-line warnings (logged unless ``warn``
    is false, and kept in ``Setup.warnings``) for what runs but does not show what was asked."""
    with scenario_logging(scenario.name):
        true_params, nominal_params = robot_models(scenario)
        twin_robot, model_robot = Robot(true_params), Robot(nominal_params)
        checks.check_start(scenario, twin_robot)
        task, cap = plan_task(scenario, model_robot)
        settings = controller_settings(scenario)
        checks.check_path(scenario, model_robot, task, settings.supervisor)
        # a capped task does not reach motion.speed by design: the cap's own line says why
        warnings = [cap.message()] if cap is not None and cap.capped else checks.speed_warnings(scenario, task)
        obstacle, planned = None, None
        if scenario.obstacle is not None:
            ob = scenario.obstacle
            if ob.position is not None:
                checks.check_obstacle_position(scenario, twin_robot, ob.position, ob.radius)
            pos, pads = place_obstacle(scenario, twin_robot, task)
            checks.check_start_overlap(scenario, twin_robot, pos, ob.radius)
            obstacle = obstacle_model(ob, pos, pads)
            planned = planned_contact(twin_robot, task, pos, ob.radius)
            warnings += checks.contact_warnings(scenario, planned)
        twin = make_twin(scenario, true_params, [obstacle] if obstacle else [])
        controller = make_controller(scenario, model_robot, task, model_dir, settings)
        if warn:
            for w in warnings:
                log.warning("%s", w)
    return Setup(scenario, twin, controller, task, obstacle, planned, channel(scenario), warnings, cap)
