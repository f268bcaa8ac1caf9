"""Scenario files (TOML): one experiment on the twin. Schema, defaults, validation, and the typed spec.

A scenario has two forms, converted once, at load:

- the *file* (TOML), in the units people write: lengths in m, the platform angle phi and the
  opening angle in **degrees**, stiffnesses in N/mm, angular rates in rad/s;
- the *spec* (``Scenario`` and its frozen tables ``MotionSpec``, ``ObstacleSpec``,
  ``ControllerSpec``, ``ReactionSpec``, ``TwinSpec``), in SI: m, **rad**, N/m, kg, s. Everything
  below the file reader (build, run, metrics, the Python API) reads the spec only.

Every key has a default (``parasafe scenarios --keys``, docs/scenario.md); unknown keys, wrong
types, NaN and impossible values are rejected with file, key and value. ``Scenario.replace``
takes changes in file units and validates them again. A path in ``robot`` is relative to the
scenario file.

A new key is three lines: a ``Field`` in SCENARIO_SCHEMA (with its file ``unit`` and ``to_si``
factor), a field of the same name in the table's spec class (SI), and its use in
``experiments.build`` (``controller_settings`` for the controller, ``obstacle_model`` for the
obstacle, ``make_twin``/``model_error`` for the twin); then ``python scripts/scenario_doc.py``.
"""

from __future__ import annotations

import copy
from collections.abc import Iterable
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..config import Field, fields, load_toml, markdown_table, read_table, to_si
from ..contact.iso_ts_15066 import REGIONS, body_region
from ..control.controller import STIFFNESS_DEFAULT
from ..control.detection import EPS_G_FACTOR_DEFAULT, EPS_R_DEFAULT
from ..control.estimators import DEFAULT_ESTIMATOR, KINDS
from ..control.estimators.momentum import OBSERVER_GAIN_DEFAULT
from ..control.planner import START_FROM, ReactionSettings
from ..control.reactions import STRATEGIES
from ..control.speed_limit import SpeedCap, cap_task_speed
from ..control.squeeze import QuasiStaticSettings
from ..control.trajectory import REACTION_LIMITS_DEFAULT, TASK_LIMITS_DEFAULT, PlannedTrajectory, plan_point_to_point
from ..errors import ConfigError, InputError
from ..model.robot import Robot

TESTBENCH = "planar_3rrr_testbench"  # the shipped robot file's name in a scenario
DEG = float(np.pi / 180.0)
MM = 1e3  # N/mm -> N/m
SQUEEZE = QuasiStaticSettings()

SCENARIO_SCHEMA = {
    "name": Field("str", "", doc="label used in tables and plots (default: the file name)"),
    "description": Field("str", "", doc="one line on what the scenario shows"),
    "robot": Field(
        "str",
        TESTBENCH,
        doc="the shipped test bench, or a robot file (a relative path is relative to the scenario file)",
    ),
    "duration": Field("float", 1.5, positive=True, high=600.0, unit="s", doc="simulated time"),
    "seed": Field("int", 0, low=0, doc="seeds sensor noise and model error"),
    "motion": {
        "start": Field(
            "vector",
            (0.0, -0.10, 0.0),
            length=3,
            unit="m, m, deg",
            to_si=(1.0, 1.0, DEG),
            doc="start pose x, y, phi (robot at rest)",
        ),
        "goal": Field(
            "vector", (0.0, 0.15, 0.0), length=3, unit="m, m, deg", to_si=(1.0, 1.0, DEG), doc="goal pose x, y, phi"
        ),
        "speed": Field(
            "float",
            0.25,
            positive=True,
            high=2.0,
            unit="m/s",
            doc="requested peak platform speed of the task (reached where the path is long enough)",
        ),
        "max_acceleration": Field(
            "float",
            TASK_LIMITS_DEFAULT.acceleration[0],
            positive=True,
            high=100.0,
            unit="m/s^2",
            doc="translational acceleration limit of the task trajectory",
        ),
        "max_jerk": Field(
            "float",
            TASK_LIMITS_DEFAULT.jerk[0],
            positive=True,
            high=1e5,
            unit="m/s^3",
            doc="translational jerk limit of the task trajectory",
        ),
        "max_rotation_speed": Field(
            "float",
            TASK_LIMITS_DEFAULT.velocity[2],
            positive=True,
            high=100.0,
            unit="rad/s",
            doc="platform rotation speed limit of the task trajectory",
        ),
        "max_rotation_acceleration": Field(
            "float",
            TASK_LIMITS_DEFAULT.acceleration[2],
            positive=True,
            high=1e4,
            unit="rad/s^2",
            doc="platform rotation acceleration limit of the task trajectory",
        ),
        "max_rotation_jerk": Field(
            "float",
            TASK_LIMITS_DEFAULT.jerk[2],
            positive=True,
            high=1e6,
            unit="rad/s^3",
            doc="platform rotation jerk limit of the task trajectory",
        ),
        "body_region": Field(
            "str",
            None,
            choices=REGIONS,
            doc="the ISO/TS 15066 body region the task expects to meet: every robot point's speed is capped at "
            "the Annex A.3.2 permitted speed for that region and the point's reflected mass (power and force "
            "limiting; none: no cap)",
        ),
    },
    "obstacle": {
        "kind": Field(
            "str",
            "collision",
            choices=("collision", "clamping"),
            doc="a collision obstacle, or an object clamped in a chain's elbow",
        ),
        "body": Field(
            "str", "platform", choices=("platform", "link"), doc="the body a collision obstacle is placed against"
        ),
        "chain": Field("int", 1, low=1, high=3, doc="chain of the link (collision) or of the clamped elbow"),
        "link": Field("int", 2, low=1, high=2, doc="link 1 or 2 (collision with body = link)"),
        "s": Field("float", 0.5, low=0.0, high=1.0, doc="where along the link, 0 = proximal joint"),
        "at": Field(
            "float",
            0.5,
            low=0.0,
            high=1.0,
            doc="placed where the body passes at this fraction of the motion's duration",
        ),
        "region": Field(
            "str",
            "hand_fingers",
            choices=REGIONS,
            doc="ISO/TS 15066 body region: its force limits, and by default its spring and effective mass",
        ),
        "mount": Field(
            "str",
            "held",
            choices=("fixed", "held"),
            doc="held: the region's effective mass held by the person's arm (a person); "
            "fixed: the region's spring against ground (a measuring device, the paper's fixture)",
        ),
        "position": Field(
            "vector", None, length=2, unit="m, m", doc="explicit obstacle centre (overrides the placement)"
        ),
        "radius": Field("float", 0.02, positive=True, high=0.2, unit="m", doc="obstacle radius"),
        "stiffness": Field(
            "float",
            None,
            positive=True,
            high=1000.0,
            unit="N/mm",
            to_si=MM,
            doc="the body region's spring behind each contact (default: the region's, ISO/TS 15066 Table A.2)",
        ),
        "anchor_stiffness": Field(
            "float",
            None,
            positive=True,
            high=1000.0,
            unit="N/mm",
            to_si=MM,
            doc="mount held: the person's arm holding the region (default 1 N/mm, sim.obstacles.ARM_STIFFNESS_N_PER_M)",
        ),
        "mass": Field(
            "float",
            None,
            positive=True,
            high=100.0,
            unit="kg",
            doc="held: the moving mass behind the region's spring (default: the region's effective mass, Table A.3); "
            "fixed: the contact plate (default 0.02 kg)",
        ),
        "damping_ratio": Field(
            "float",
            None,
            low=0.0,
            high=10.0,
            doc="held: of the region's mass on the arm (default 1.0); fixed: of the contact plate (default 0.3)",
        ),
        "friction": Field("float", 0.0, low=0.0, high=2.0, doc="robot-obstacle contact friction coefficient"),
    },
    "controller": {
        "stiffness": Field(
            "vector",
            (STIFFNESS_DEFAULT[0] / MM, STIFFNESS_DEFAULT[1] / MM, STIFFNESS_DEFAULT[2]),
            length=3,
            positive=True,
            unit="N/mm, N/mm, Nm/rad",
            to_si=(MM, MM, 1.0),
            doc="K_d of eq. (6), the task's impedance",
        ),
        "damping_ratio": Field("float", 1.0, positive=True, high=10.0, doc="D_xi of eq. (7), all axes"),
        "observer_gain": Field(
            "float", OBSERVER_GAIN_DEFAULT, positive=True, high=500.0, unit="1/s", doc="k_o of eq. (9), all axes"
        ),
        "estimator": Field(
            "str",
            DEFAULT_ESTIMATOR,
            choices=KINDS,
            doc="the external-wrench estimator: momentum (the paper's observer, eq. 9-10), kalman (Kalman "
            "filter on the momentum), fusion (platform IMU + encoders; the twin has the IMU) or auto (fusion "
            "with an IMU, kalman without), docs/estimators.md",
        ),
        "eps_r": Field(
            "vector",
            None,
            length=3,
            positive=True,
            unit="N, N, Nm",
            doc="reaction thresholds (floor); default: the estimator's tuned floor (momentum: the paper's "
            f"{EPS_R_DEFAULT})",
        ),
        "accel_gain": Field(
            "vector",
            None,
            length=3,
            low=0.0,
            unit="N/(m/s^2), N/(m/s^2), Nm/(rad/s^2)",
            doc="eps_r grows by this times the size of the commanded acceleration; default: the estimator's tuned gain",
        ),
        "velocity_gain": Field(
            "vector",
            None,
            length=3,
            low=0.0,
            unit="N/(m/s), N/(m/s), Nm/(rad/s)",
            doc="eps_r grows by this times the size of the commanded velocity; default: the estimator's tuned gain",
        ),
        "calibration": Field(
            "str",
            None,
            doc="a file from `parasafe calibrate` (relative to the scenario file): its model corrections and "
            "thresholds; the keys above still override its thresholds",
        ),
        "eps_g_factor": Field(
            "float", EPS_G_FACTOR_DEFAULT, low=1.0001, high=100.0, doc="eps_g = eps_g_factor * eps_r (zero-g)"
        ),
        "quasi_static": Field("bool", True, doc="the squeeze detection path (control.squeeze) runs"),
        "squeeze_threshold": Field(
            "float",
            SQUEEZE.squeeze_N,
            positive=True,
            high=500.0,
            unit="N",
            doc="quasi-static path: the squeeze at squeeze_lever from the elbow that counts as loaded",
        ),
        "squeeze_lever": Field(
            "float",
            SQUEEZE.lever_m,
            positive=True,
            high=0.6,
            unit="m",
            doc="quasi-static path: where along link 2 the squeeze is read (threshold torque = threshold x lever)",
        ),
    },
    "reaction": {
        "strategy": Field(
            "str",
            "auto",
            choices=tuple(STRATEGIES),
            doc="the reaction: none, zero_g, retraction, structure_opening, retraction+structure_opening, "
            "elbow_opening, or auto (Algorithm 1 with the classifiers)",
        ),
        "classifier": Field(
            "str",
            "auto",
            doc="who names collision/clamping and the chain: 'default' (the shipped FNNs), 'oracle' (the "
            "scenario's ground truth), a model directory from `parasafe train`, or 'auto': the FNNs for "
            "strategy auto, the scenario's own chain for a forced strategy",
        ),
        "stiffness": Field(
            "float",
            2.0,
            low=0.0,
            high=100.0,
            unit="N/mm",
            to_si=MM,
            doc="translational stiffness after detection",
        ),
        "distance": Field("float", 0.05, low=0.0, high=0.5, unit="m", doc="d_react of eq. (15)"),
        "opening_angle": Field(
            "float", 5.0, low=0.0, high=45.0, unit="deg", to_si=DEG, doc="abs(gamma) of eq. (20), structure opening"
        ),
        "elbow_opening_angle": Field(
            "float",
            3.0,
            positive=True,
            high=45.0,
            unit="deg",
            to_si=DEG,
            doc="elbow opening: how far beyond the squeeze's onset it opens the clamping angle",
        ),
        "clearance": Field(
            "float",
            0.008,
            low=0.0,
            high=0.1,
            unit="m",
            doc="elbow opening: how far both links' faces near the elbow move off the object",
        ),
        "max_releases": Field(
            "int", 3, low=0, high=20, doc="elbow openings after a reaction while a squeeze stays loaded"
        ),
        "eps_g_grace": Field(
            "float",
            ReactionSettings().eps_g_grace_s,
            low=0.0,
            high=1.0,
            unit="s",
            doc="eps_g switches to zero-g only after a reaction has run this long and stopped the robot "
            "moving into the contact (0: the paper, at once)",
        ),
        "zero_g_settle": Field(
            "float",
            ReactionSettings().zero_g_settle_s,
            low=0.0,
            high=10.0,
            unit="s",
            doc="zero-g comes to rest with this velocity time constant once no contact is detected "
            "(0: the paper's zero-g, F_m = g_x)",
        ),
        "torque_margin": Field(
            "float",
            ReactionSettings().torque_margin,
            low=0.05,
            high=1.0,
            doc="share of the motors' torque limit the reaction's acceleration may use",
        ),
        "start_from": Field(
            "str",
            ReactionSettings().start_from,
            choices=START_FROM,
            doc="the reaction trajectory starts at the desired state (the paper) or the measured one",
        ),
        "max_velocity": Field(
            "vector",
            REACTION_LIMITS_DEFAULT.velocity,
            length=3,
            positive=True,
            unit="m/s, m/s, rad/s",
            doc="reaction trajectory velocity limits",
        ),
        "max_acceleration": Field(
            "vector",
            REACTION_LIMITS_DEFAULT.acceleration,
            length=3,
            positive=True,
            unit="m/s^2, m/s^2, rad/s^2",
            doc="reaction trajectory acceleration limits",
        ),
        "max_jerk": Field(
            "vector",
            REACTION_LIMITS_DEFAULT.jerk,
            length=3,
            positive=True,
            unit="m/s^3, m/s^3, rad/s^3",
            doc="reaction trajectory jerk limits",
        ),
    },
    "twin": {
        "noise_scale": Field("float", 1.0, low=0.0, high=100.0, doc="multiplies the sensor noise (0: ideal sensors)"),
        "model_error": Field("bool", True, doc="twin runs with perturbed masses, inertias and friction"),
        "mass_error": Field("float", 0.05, low=0.0, high=0.9, doc="relative, uniform +-"),
        "inertia_error": Field("float", 0.05, low=0.0, high=0.9, doc="relative, uniform +-"),
        "friction_error": Field("float", 0.20, low=0.0, high=0.9, doc="relative, uniform +-"),
        "geometry_error": Field("bool", False, doc="controller uses the symmetric nominal geometry"),
        "mass_scale": Field(
            "float",
            1.0,
            positive=True,
            high=10.0,
            doc="systematic: twin's masses = model's x this (after mass_error; 1.2 = 20 % heavier)",
        ),
        "inertia_scale": Field(
            "float",
            1.0,
            positive=True,
            high=10.0,
            doc="systematic: twin's inertias = model's x this (after inertia_error)",
        ),
        "friction_scale": Field(
            "float",
            1.0,
            positive=True,
            high=10.0,
            doc="systematic: twin's friction coefficients = model's x this (after friction_error)",
        ),
        "torque_scale": Field("float", 1.0, positive=True, high=2.0, doc="actual / commanded motor torque"),
        "delay_cycles": Field("int", 0, low=0, high=100, doc="measurement delay in control cycles"),
        "drop_rate": Field("float", 0.0, low=0.0, high=0.5, doc="probability a measurement is lost (stale)"),
    },
}

Vec3 = tuple[float, float, float]


# ------------------------------------------------------------------------- the typed spec (SI)
@dataclass(frozen=True)
class MotionSpec:
    """The preplanned task: a rest-to-rest straight line in (x, y, phi). SI: m, rad, s."""

    start: Vec3  # m, m, rad
    goal: Vec3  # m, m, rad
    speed: float  # m/s, requested peak platform speed
    max_acceleration: float  # m/s^2
    max_jerk: float  # m/s^3
    max_rotation_speed: float  # rad/s
    max_rotation_acceleration: float  # rad/s^2
    max_rotation_jerk: float  # rad/s^3
    body_region: str | None = None  # ISO/TS 15066 region the task expects to meet (None: no speed cap)

    def plan(self, t0: float = 0.0, robot: Robot | None = None) -> PlannedTrajectory:
        """The task trajectory (control.trajectory.plan_point_to_point with these limits), from t0 s;
        with a ``body_region``, its speed capped for it on ``robot`` (``speed_cap``)."""
        return self.speed_cap(robot, t0)[0] if self.body_region is not None else self._plan(1.0, t0)

    def speed_cap(self, robot: Robot | None, t0: float = 0.0) -> tuple[PlannedTrajectory, SpeedCap]:
        """(the task, the ISO/TS 15066 speed cap it got) for ``body_region`` on ``robot`` (the
        controller's model): control.speed_limit.cap_task_speed over the platform's rim and the links."""
        from ..sim.builder import PLATFORM_COLLISION_RADIUS  # the platform's outline (not at import: MuJoCo)

        if self.body_region is None or robot is None:
            raise InputError("the speed cap needs motion.body_region and the robot (plan(robot=...))")
        return cap_task_speed(
            robot,
            np.array(self.start),
            np.array(self.goal),
            self.speed,
            lambda factor: self._plan(factor, t0),
            body_region(self.body_region),
            PLATFORM_COLLISION_RADIUS,
        )

    def _plan(self, factor: float, t0: float) -> PlannedTrajectory:
        """The task with its speed limits times ``factor``."""
        return plan_point_to_point(
            self.start,
            self.goal,
            self.speed * factor,
            t0=t0,
            accel=self.max_acceleration,
            jerk=self.max_jerk,
            rot_speed=self.max_rotation_speed * factor,
            rot_accel=self.max_rotation_acceleration,
            rot_jerk=self.max_rotation_jerk,
        )


@dataclass(frozen=True)
class ObstacleSpec:
    """The obstacle: where it is placed and what it is. SI: m, N/m, kg."""

    kind: str  # "collision" | "clamping"
    body: str  # "platform" | "link": the body a collision obstacle is placed against
    chain: int  # 1..3
    link: int  # 1 | 2
    s: float  # fraction along the link, 0 = proximal joint
    at: float  # fraction of the motion's duration at which the body meets it
    region: str  # ISO/TS 15066 body region
    position: tuple[float, float] | None  # m, explicit centre (None: placed on the motion)
    radius: float  # m
    stiffness: float | None  # N/m (None: the region's spring)
    anchor_stiffness: float | None  # N/m, mount held: the arm (None: sim.obstacles' default)
    mass: float | None  # kg (None: the body model's default)
    damping_ratio: float | None  # (None: the body model's default)
    friction: float
    mount: str = "held"  # "fixed" | "held"


@dataclass(frozen=True)
class ControllerSpec:
    """The controller's task impedance, estimator and thresholds. SI: N/m, Nm/rad, 1/s, N, Nm."""

    stiffness: Vec3  # N/m, N/m, Nm/rad
    damping_ratio: float
    observer_gain: float  # 1/s
    estimator: str  # control.estimators.ESTIMATORS
    eps_r: Vec3 | None  # N, N, Nm (None: the estimator's tuned floor, or the calibration's)
    accel_gain: Vec3 | None  # N/(m/s^2), N/(m/s^2), Nm/(rad/s^2)
    velocity_gain: Vec3 | None  # N/(m/s), N/(m/s), Nm/(rad/s)
    eps_g_factor: float
    calibration: str | None  # the calibration file, resolved (None: none)
    quasi_static: bool = True
    squeeze_threshold: float = 15.0  # N
    squeeze_lever: float = 0.07  # m


@dataclass(frozen=True)
class ReactionSpec:
    """Algorithm 1's reaction. SI: N/m, m, rad; limits in m/s..., rad/s..."""

    strategy: str
    classifier: str
    stiffness: float  # N/m
    distance: float  # m
    opening_angle: float  # rad
    elbow_opening_angle: float  # rad
    clearance: float  # m
    max_releases: int
    eps_g_grace: float  # s
    zero_g_settle: float  # s
    torque_margin: float
    start_from: str
    max_velocity: Vec3
    max_acceleration: Vec3
    max_jerk: Vec3


@dataclass(frozen=True)
class TwinSpec:
    """How the twin differs from the controller's model: sensors, parameters, drives, bus."""

    noise_scale: float
    model_error: bool
    mass_error: float
    inertia_error: float
    friction_error: float
    geometry_error: bool
    mass_scale: float
    inertia_scale: float
    friction_scale: float
    torque_scale: float
    delay_cycles: int
    drop_rate: float


@dataclass(frozen=True)
class Scenario:
    """A validated scenario in SI units (m, rad, N/m, kg, s); ``raw`` keeps the file's form.

    ``start``/``goal`` are (3,) arrays [x m, y m, phi rad]. ``robot`` is what the file says;
    ``robot_file`` the resolved path (None: the shipped test bench).
    """

    name: str
    description: str
    robot: str
    duration: float  # s
    seed: int
    motion: MotionSpec
    obstacle: ObstacleSpec | None
    controller: ControllerSpec
    reaction: ReactionSpec
    twin: TwinSpec
    robot_path: str | None = None  # the robot file, resolved (None: the shipped test bench)
    source: str = field(default="<dict>", compare=False)  # the file (or "<dict>") it was read from
    base_dir: str | None = field(default=None, compare=False)  # where a relative robot path starts
    raw: dict = field(default_factory=dict, compare=False, repr=False)  # validated, file units

    @property
    def start(self) -> np.ndarray:
        """(3,) the motion's start pose [x m, y m, phi rad]."""
        return np.array(self.motion.start, float)

    @property
    def goal(self) -> np.ndarray:
        """(3,) the motion's goal pose [x m, y m, phi rad]."""
        return np.array(self.motion.goal, float)

    @property
    def robot_file(self) -> Path | None:
        """The robot file, resolved (None: the shipped test bench)."""
        return None if self.robot_path is None else Path(self.robot_path)

    def required_obstacle(self, what: str) -> ObstacleSpec:
        """The obstacle, for ``what`` (a phrase naming the caller) that needs one; ConfigError
        naming the file and the key ``obstacle`` when the scenario has none."""
        if self.obstacle is None:
            raise ConfigError(self.source, "obstacle", None, f"{what} needs an [obstacle] table")
        return self.obstacle

    def replace(self, **tables: Any) -> Scenario:
        """A copy with some keys changed, in file units, validated again: e.g.
        ``replace(reaction={"strategy": "zero_g"})``, ``replace(duration=2.0)``,
        ``replace(motion={"goal": [0.1, 0.0, 10.0]})`` (phi in deg), ``replace(obstacle=None)``;
        a key set to None goes back to its default (``replace(motion={"body_region": None})``)."""
        raw = self.as_dict()
        for table, values in tables.items():
            if isinstance(values, dict) and isinstance(raw.get(table), dict):
                raw[table] = {k: v for k, v in {**raw[table], **values}.items() if v is not None}
            elif table == "obstacle" and values is None:
                raw.pop("obstacle", None)
            else:
                raw[table] = values
        return scenario_from_dict(raw, source=f"{self.source} (modified)", base_dir=self.base_dir)

    def as_dict(self) -> dict:
        """The scenario in file form (a TOML table: units of the file), a deep copy."""
        return copy.deepcopy(self.raw)


# ------------------------------------------------------------------------- reading
def resolve_robot(robot: str, base_dir: str | Path | None) -> Path | None:
    """The robot file a scenario names (None: the shipped test bench); relative to ``base_dir``."""
    if robot == TESTBENCH:
        return None
    p = Path(robot).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    return p


def _file_form(v: dict, has_obstacle: bool, name: str) -> dict:
    """The validated values as a TOML-like table (lists, no None), for ``as_dict``/``replace``."""
    out: dict[str, Any] = {}
    for k, val in v.items():
        if k == "obstacle" and not has_obstacle:
            continue
        if isinstance(val, dict):
            out[k] = {kk: list(x) if isinstance(x, tuple) else x for kk, x in val.items() if x is not None}
        else:
            out[k] = val
    out["name"] = name
    return out


def scenario_from_dict(
    raw: dict, source: str = "<dict>", name: str = "", base_dir: str | Path | None = None
) -> Scenario:
    """Validate a scenario table (file units, as TOML reads it) and convert it to the SI spec.
    ``base_dir``: where a relative ``robot`` path starts (default: the current directory)."""
    has_obstacle = "obstacle" in raw
    v = read_table(raw, SCENARIO_SCHEMA, source)
    m = v["motion"]
    if np.allclose(m["start"], m["goal"]):
        raise ConfigError(source, "motion.goal", list(m["goal"]), "must differ from motion.start")
    for key in ("start", "goal"):
        if abs(m[key][2]) > 90:
            raise ConfigError(source, f"motion.{key}", list(m[key]), "phi (deg) must be within +-90 deg")
    if not v["robot"].strip():
        raise ConfigError(source, "robot", v["robot"], "must name the test bench or a robot file")
    base = None if base_dir is None else str(base_dir)
    robot_file = resolve_robot(v["robot"], base)
    if robot_file is not None and not robot_file.is_file():
        raise ConfigError(source, "robot", v["robot"], f"no such robot file ({robot_file})")
    if has_obstacle and v["obstacle"]["mount"] == "fixed" and v["obstacle"]["anchor_stiffness"] is not None:
        raise ConfigError(
            source,
            "obstacle.anchor_stiffness",
            v["obstacle"]["anchor_stiffness"],
            "is the arm of a held region; a fixed mount stands on ground (mount = 'fixed')",
        )
    label = v["name"] or name or Path(source).stem
    si = to_si(v, SCENARIO_SCHEMA)
    cal = v["controller"]["calibration"]
    if cal is not None:  # relative to the scenario file, as the robot file
        cal_path = Path(cal).expanduser()
        if not cal_path.is_absolute() and base is not None:
            cal_path = Path(base) / cal_path
        if not cal_path.is_file():
            raise ConfigError(source, "controller.calibration", cal, f"no such calibration file ({cal_path})")
        si["controller"]["calibration"] = str(cal_path)
    return Scenario(
        name=label,
        description=v["description"],
        robot=v["robot"],
        duration=v["duration"],
        seed=v["seed"],
        motion=MotionSpec(**si["motion"]),
        obstacle=ObstacleSpec(**si["obstacle"]) if has_obstacle else None,
        controller=ControllerSpec(**si["controller"]),
        reaction=ReactionSpec(**si["reaction"]),
        twin=TwinSpec(**si["twin"]),
        robot_path=None if robot_file is None else str(robot_file),
        source=source,
        base_dir=base,
        raw=_file_form(v, has_obstacle, label),
    )


def library_dir() -> Path:
    """The folder of the shipped scenarios."""
    return Path(str(resources.files("parasafe") / "experiments" / "scenarios"))


def library() -> dict[str, Path]:
    """Shipped scenarios by name."""
    return {p.stem: p for p in sorted(library_dir().glob("*.toml"))}


def scenario_path(name_or_path: str | Path) -> Path:
    """The file of a scenario: a path, or the name of a shipped scenario."""
    shipped = library()
    path = Path(name_or_path)
    if str(name_or_path) in shipped and not path.is_file():
        return shipped[str(name_or_path)]
    if not path.is_file():
        raise ConfigError(
            str(name_or_path),
            "<file>",
            str(name_or_path),
            "no such file and no shipped scenario of that name (see `parasafe scenarios`)",
        )
    return path


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A scenario file, or the name of a shipped scenario (``parasafe scenarios`` lists them)."""
    path = scenario_path(name_or_path)
    return scenario_from_dict(load_toml(path), source=str(path), name=path.stem, base_dir=path.parent)


def scenario_files(paths: Iterable[str | Path]) -> list[Path]:
    """Scenario files from files, shipped names and folders (a folder: its *.toml, sorted)."""
    out: list[Path] = []
    for p in paths:
        path = Path(p)
        if path.is_dir():
            found = sorted(path.glob("*.toml"))
            if not found:
                raise ConfigError(str(path), "<file>", str(path), "folder holds no scenario file (*.toml)")
            out += found
        else:
            out.append(scenario_path(p))
    return out


# ------------------------------------------------------------------------- documentation
def _default(f: Field) -> str:
    if f.default is None:
        return "none"
    if isinstance(f.default, bool):
        return str(f.default).lower()
    if isinstance(f.default, str):
        return f'"{f.default}"'
    if isinstance(f.default, tuple):
        return "[" + ", ".join(f"{x:g}" for x in f.default) + "]"
    return f"{f.default:g}"


def schema_rows() -> list[tuple[str, str, str, str]]:
    """(key, default as written in TOML, unit in the file, meaning) of every scenario key."""
    rows = []
    for k, f in fields(SCENARIO_SCHEMA):
        choices = f" (one of: {', '.join(f.choices)})" if f.choices and k != "reaction.strategy" else ""
        rows.append((k, _default(f), f.unit, f.doc + choices))
    return rows


def keys_markdown() -> str:
    """The key table of docs/scenario.md (``parasafe scenarios --keys --markdown``): the file's units."""
    return markdown_table(SCENARIO_SCHEMA)
