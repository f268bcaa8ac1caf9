"""The one build path: from a scenario spec (SI) to a twin, a controller and the channel between them.

``build(scenario, overrides)`` checks the scenario (``experiments.checks``: ConfigError naming file,
key and value for what cannot run, one-line warnings for what runs but will not show what was asked)
and builds everything one run needs (``Setup``); ``Setup.run()`` runs it and measures it. Every
command and study, and the data-set generator, go through it. One that needs another shape keeps the
built pieces: the soak builds once with its obstacles parked (``obstacles_at``), keeps the one twin
running and asks ``Setup.controller_for(task)`` for a new controller per episode; the data set runs
``Setup.loop()`` in pieces until a detection. Each piece takes its table of the scenario
(``experiments.scenario``), seeded by the scenario.
"""

from __future__ import annotations

import dataclasses
import logging
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from ..config import settings_from
from ..contact.classify import Classifier, OracleClassifier
from ..control.controller import Controller
from ..control.detection import eps_g
from ..control.io import Command
from ..control.planner import PlannerEvents
from ..control.reactions import needs_chain
from ..control.settings import ControllerSettings, ThresholdSettings
from ..control.speed_limit import SpeedCap
from ..control.trajectory import PlannedTrajectory
from ..errors import ConfigError, InputError
from ..model.params import RobotParams, read_params
from ..model.robot import Robot
from ..sim.obstacles import Obstacle
from ..sim.placement import first_contact, place_clamping, place_collision
from ..sim.runner import MODES, ClosedLoop
from ..sim.settings import Channel
from ..sim.twin import Twin
from . import checks
from .bounds import contact_bounds
from .calibrate import Calibration, read_calibration
from .logs import scenario_logging
from .metrics import ObstacleRecord, RunMetrics, run_metrics
from .scenario import ObstacleSpec, Scenario, load_scenario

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


def robot_models(scenario: Scenario) -> tuple[RobotParams, RobotParams]:
    """(true parameters for the twin: the robot file under [twin.perturbation], seeded by the scenario
    unless it names its own seed; nominal parameters for the controller: with a ``calibration`` file,
    they carry its corrections)."""
    p = scenario.twin.perturbation
    if p.seed is None:
        p = dataclasses.replace(p, seed=scenario.seed)
    true, nominal = p.apply(robot_params(scenario))
    cal = calibration(scenario)
    return true, (nominal if cal is None else cal.apply(nominal))


def estimator_kind(scenario: Scenario) -> str:
    """The estimator the scenario runs on the twin ("auto" resolved at load: the twin has a platform IMU)."""
    return scenario.controller.estimator.kind


def calibration(scenario: Scenario) -> Calibration | None:
    """The scenario's ``calibration`` file, read (None: none)."""
    path = scenario.calibration
    if path is None:
        return None
    cal = read_calibration(path)
    if cal.estimator != estimator_kind(scenario):
        raise ConfigError(
            scenario.source,
            "calibration",
            path,
            f"was fitted for the {cal.estimator} estimator, the scenario runs {estimator_kind(scenario)}",
        )
    return cal


def thresholds(scenario: Scenario) -> ThresholdSettings:
    """The detection thresholds: the estimator's tuned ones, or a calibration file's, with the keys
    the scenario writes in [controller.detection.thresholds] on top."""
    th = scenario.controller.detection.thresholds
    assert th is not None, "the scenario's controller carries its estimator's thresholds"
    cal = calibration(scenario)
    if cal is None:
        return th
    written = scenario.written("controller.detection.thresholds")
    return settings_from(
        ThresholdSettings, written, cal.thresholds, scenario.source, "controller.detection.thresholds."
    )


# ------------------------------------------------------------------------- controller
def controller_settings(scenario: Scenario) -> ControllerSettings:
    """The controller's settings: the scenario's [controller] table (SI), with ``thresholds``."""
    c = scenario.controller
    if scenario.calibration is None:
        return c
    return dataclasses.replace(c, detection=dataclasses.replace(c.detection, thresholds=thresholds(scenario)))


def make_classifier(scenario: Scenario, model_dir: str | Path | None = None) -> Classifier:
    """The classifiers of Algorithm 1 for this scenario: the shipped FNNs ("default"), a model
    directory from `parasafe train`, or the scenario's ground truth ("oracle"). "auto" (the default)
    is the FNNs for strategy auto and the ground truth for a forced strategy: a user who forces
    the structure opening on a clamping scenario means that scenario's chain (asking the FNNs
    instead could silently turn the opening into a hold when they answer "collision")."""
    kind = scenario.classifier if model_dir is None else str(model_dir)
    if kind == "auto":
        kind = "default" if scenario.controller.reaction.strategy == "auto" else "oracle"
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
    classifier = make_classifier(scenario, model_dir) if needs_chain(settings.reaction.strategy) else None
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


def _obstacle_record(ob: Obstacle, planned: PlannedContact | None) -> ObstacleRecord:
    """metrics.json's ``obstacle``: the obstacle as built, and where the planned motion meets it."""
    return ObstacleRecord(
        kind=ob.kind,
        position_m=tuple(ob.position),
        radius_m=ob.radius,
        region=ob.region,
        mount=ob.mount,
        stiffness_N_per_m=ob.stiffness,
        mass_kg=ob.mass,
        hold_stiffness_N_per_m=ob.hold_stiffness,
        chain=ob.chain,
        planned_first_contact_s=None if planned is None else planned.time_s,
        planned_bodies=() if planned is None else planned.bodies,
    )


# ------------------------------------------------------------------------- twin and bus
def make_twin(
    scenario: Scenario, params: RobotParams, obstacles: Iterable[Obstacle] = (), x0: ArrayLike | None = None
) -> Twin:
    """The twin with the scenario's sensors, IMU and drives, at rest at x0 (default: motion.start)."""
    tw = scenario.twin
    return Twin(
        params,
        list(obstacles),
        dataclasses.replace(tw.sensors, seed=scenario.seed),
        x0=scenario.start if x0 is None else x0,
        torque_scale=tw.torque_scale,
        imu=tw.imu,
    )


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


# ------------------------------------------------------------------------- the whole setup
@dataclass
class RunResult:
    """One run: its scenario, the log (``sim.runner.ClosedLoop.run``'s arrays), metrics.json's
    table and the twin's obstacle."""

    scenario: Scenario
    log: dict
    metrics: RunMetrics
    obstacle: Obstacle | None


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
    model_dir: str | Path | None = None
    speed_cap: SpeedCap | None = None  # the ISO/TS 15066 speed cap of a task with motion.body_region
    _loop: ClosedLoop | None = field(default=None, repr=False)

    def loop(self) -> ClosedLoop:
        """The closed loop of this setup (twin, controller, bus; one for the setup's life): ``step()``
        runs one cycle, ``run(s)`` the next s seconds."""
        if self._loop is None:
            self._loop = ClosedLoop(self.twin, self.controller, self.channel)
        return self._loop

    def controller_for(self, task: PlannedTrajectory) -> Controller:
        """A new controller (fresh estimator, detector and planner) with this setup's model and
        settings, following ``task``; ``loop().controller = ...`` puts it on the running twin."""
        return make_controller(self.scenario, self.controller.robot, task, self.model_dir, self.controller.settings)

    @property
    def check(self) -> dict | None:
        """The planned contact as metrics.json writes it (None without an obstacle)."""
        return None if self.planned is None else self.planned.as_dict()

    def run(
        self,
        duration: float | None = None,
        progress: Callable[[int, int], object] | None = None,
        on_step: Callable[[int, Twin, Command], object] | None = None,
    ) -> RunResult:
        """Run the scenario for ``duration`` s (default: its duration) and measure it: the log, and
        metrics.json's table. ``progress(k, n)``: called every 100 cycles; ``on_step``: see
        ``ClosedLoop.run``."""
        sc = self.scenario
        with scenario_logging(sc.name):
            data = self.loop().run(sc.duration if duration is None else duration, progress, on_step)
        return self.measure(data, Outcome.of(self.controller))

    def measure(self, data: dict, outcome: Outcome) -> RunResult:
        """The run's result from its log (``ClosedLoop.run``'s arrays) and what its controller
        left (``Outcome``): metrics.json's table, and the log with the detection, the reaction
        start and the thresholds added. A bridged run measures itself here too."""
        sc = self.scenario
        ev = outcome.events
        # the pressed-harder check allows what braking from the measured detection cannot stop
        braked = contact_bounds(self.twin.robot, self.obstacle, data, ev.detection_s).braked_peak_N
        metrics = dataclasses.replace(
            run_metrics(data, ev, sc.obstacle, outcome.reason, outcome.trip_s, braked),
            scenario=sc.name,
            strategy=str(sc.controller.reaction.strategy),
            requested_speed_m_s=sc.motion.speed,
            speed_m_s=sc.motion.speed,
            supervisor_overruns=outcome.overruns,
            warnings=(*self.warnings, *outcome.warnings),  # the build's, then the run's
            speed_cap=None if self.speed_cap is None else self.speed_cap.as_dict(),
            obstacle=None if self.obstacle is None else _obstacle_record(self.obstacle, self.planned),
        )
        data["detection_s"] = np.array(np.nan if ev.detection_s is None else ev.detection_s)
        data["reaction_start_s"] = np.array(np.nan if ev.reaction_start_s is None else ev.reaction_start_s)
        th = outcome.thresholds
        data["eps_r"] = np.asarray(th.floor, float)
        data["eps_g"] = eps_g(th, data["eps_r"])
        data["modes"] = np.array(MODES)
        return RunResult(sc, data, metrics, self.obstacle)


@dataclass(frozen=True)
class Outcome:
    """What a controller leaves of a run for measuring it (picklable: the bridge's controller
    process hands it to the parent): the planner's events, the supervisor's trip and overruns,
    the detector's thresholds."""

    events: PlannerEvents
    reason: str | None
    trip_s: float | None
    overruns: int
    thresholds: ThresholdSettings
    warnings: tuple[str, ...] = ()  # the controller's one-line warnings of the run

    @classmethod
    def of(cls, controller: Controller) -> Outcome:
        sup = controller.supervisor
        reason = None if sup.reason is None else str(sup.reason)
        th = controller.detector.thresholds
        return cls(controller.events, reason, sup.trip_s, sup.overruns, th, tuple(controller.warnings))


def build(
    scenario: Scenario | str | Path,
    overrides: dict | None = None,
    *,
    model_dir: str | Path | None = None,
    warn: bool = True,
    obstacles_at: Sequence[np.ndarray | Sequence[float]] | None = None,
) -> Setup:
    """Twin, controller, obstacle, planned contact and bus of ``scenario`` (a Scenario, a file or a
    shipped name) with ``overrides`` (keys in file units, as ``Scenario.replace`` takes them),
    checked before running: ConfigError (file, key, value) for what cannot run; one-line warnings
    (logged unless ``warn`` is false, and kept in ``Setup.warnings``) for what runs but does not show
    what was asked. ``model_dir``: the classifier networks (default: the scenario's ``classifier``).
    ``obstacles_at``: positions (m) of copies of the scenario's obstacle instead of the one placed
    on the motion (the soak parks its obstacles and moves them itself)."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if overrides:
        scenario = scenario.replace(overrides)
    with scenario_logging(scenario.name):
        true_params, nominal_params = robot_models(scenario)
        twin_robot, model_robot = Robot(true_params), Robot(nominal_params)
        checks.check_start(scenario, twin_robot)
        task, cap = plan_task(scenario, model_robot)
        settings = controller_settings(scenario)
        checks.check_path(scenario, model_robot, task, settings.supervisor)
        # a capped task does not reach motion.speed by design: the cap's own line says why
        warnings = [cap.message()] if cap is not None and cap.capped else checks.speed_warnings(scenario, task)
        obstacle, planned, obstacles = None, None, []
        if obstacles_at is not None:
            spec = scenario.required_obstacle("obstacles_at")
            obstacles = [obstacle_model(spec, p) for p in obstacles_at]
        elif scenario.obstacle is not None:
            ob = scenario.obstacle
            if ob.position is not None:
                checks.check_obstacle_position(scenario, twin_robot, ob.position, ob.radius)
            pos, pads = place_obstacle(scenario, twin_robot, task)
            checks.check_start_overlap(scenario, twin_robot, pos, ob.radius)
            obstacle = obstacle_model(ob, pos, pads)
            obstacles = [obstacle]
            t_contact, bodies = first_contact(twin_robot, task, pos, ob.radius)
            planned = PlannedContact(t_contact, tuple(bodies))
            warnings += checks.contact_warnings(scenario, planned)
        twin = make_twin(scenario, true_params, obstacles)
        controller = make_controller(scenario, model_robot, task, model_dir, settings)
        if warn:
            for w in warnings:
                log.warning("%s", w)
    bus = dataclasses.replace(scenario.twin.bus, seed=scenario.seed)
    return Setup(scenario, twin, controller, task, obstacle, planned, bus, warnings, model_dir, cap)
