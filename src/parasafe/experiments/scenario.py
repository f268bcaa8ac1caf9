"""Scenario files (TOML): one experiment on the twin, read onto the settings dataclasses the code runs.

A scenario's tables are dataclasses, its keys their fields (``config.param``): ``[motion]`` is
``MotionSpec``, ``[obstacle]`` ``ObstacleSpec``, ``[controller]`` with its sub-tables
``control.settings.ControllerSettings`` (``[controller.estimator]``, ``[controller.detection.
thresholds]``, ``[controller.reaction]``, ...), ``[twin]`` ``sim.settings.TwinSettings``; the top
level is ``Scenario``. Each field's metadata holds its doc, the unit the file writes it in and the
bounds of a file value, so the schema, the validation, docs/scenario.md and ``parasafe scenarios
--keys`` come from the fields. A new key is one line in one dataclass (then ``python
scripts/scenario_doc.py``).

Two forms, converted once, at load: the *file* in the units people write (the platform angle phi
and the opening angles in **degrees**, stiffnesses in N/mm), and the *spec* (``Scenario``) in SI
(rad, N/m). Everything below the file reader reads the spec only. Unknown keys, wrong types, NaN
and impossible values are rejected with file, key and value. ``Scenario.replace`` takes changes
in file units and validates them again. Keys renamed in this release (``RENAMED``) are still read,
with a one-line warning. A path in ``robot`` or ``calibration`` is relative to the scenario file.
"""

from __future__ import annotations

import copy
import dataclasses
import logging
from collections.abc import Iterable
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from ..config import (
    Field,
    Table,
    fixed,
    key_rows,
    load_toml,
    param,
    read_keys,
    schema_of,
    settings_from,
    table,
)
from ..config import keys_markdown as _keys_markdown
from ..contact.iso_ts_15066 import REGIONS, body_region
from ..control.settings import TASK_LIMITS_DEFAULT, ControllerSettings, EstimatorSettings, resolve_kind
from ..control.speed_limit import SpeedCap, cap_task_speed
from ..control.trajectory import PlannedTrajectory, plan_point_to_point
from ..errors import ConfigError, InputError
from ..model.robot import Robot
from ..sim.obstacles import ARM_DAMPING_RATIO, ARM_STIFFNESS_N_PER_M, PAD_DEFAULTS, PAD_MODE_MAX_HZ, Obstacle
from ..sim.settings import TwinSettings

log = logging.getLogger("parasafe.scenario")

TESTBENCH = "planar_3rrr_testbench"  # the shipped robot file's name in a scenario
Vec3 = tuple[float, float, float]


# ------------------------------------------------------------------------- the tables (SI)
def _task_limit(default: float, what: str, unit: str, high: float) -> Any:
    """A positive limit of the task trajectory, at most ``high`` in ``unit``."""
    return param(default, f"{what} of the task trajectory", unit=unit, positive=True, high=high)


@dataclass(frozen=True)
class MotionSpec:
    """The preplanned task: a rest-to-rest straight line in (x, y, phi), planned with Ruckig."""

    start: Vec3 = param((0.0, -0.10, 0.0), "start pose x, y, phi (robot at rest)", unit="m, m, deg")
    goal: Vec3 = param((0.0, 0.15, 0.0), "goal pose x, y, phi", unit="m, m, deg")
    speed: float = param(
        0.25,
        "requested peak platform speed of the task (reached where the path is long enough)",
        unit="m/s",
        positive=True,
        high=2.0,
    )
    max_acceleration: float = _task_limit(
        TASK_LIMITS_DEFAULT.acceleration[0], "translational acceleration limit", "m/s^2", 100.0
    )
    max_jerk: float = _task_limit(TASK_LIMITS_DEFAULT.jerk[0], "translational jerk limit", "m/s^3", 1e5)
    max_rotation_speed: float = _task_limit(
        TASK_LIMITS_DEFAULT.velocity[2], "platform rotation speed limit", "rad/s", 100.0
    )
    max_rotation_acceleration: float = _task_limit(
        TASK_LIMITS_DEFAULT.acceleration[2], "platform rotation acceleration limit", "rad/s^2", 1e4
    )
    max_rotation_jerk: float = _task_limit(TASK_LIMITS_DEFAULT.jerk[2], "platform rotation jerk limit", "rad/s^3", 1e6)

    body_region: str | None = param(
        None,
        "the ISO/TS 15066 body region the task expects to meet: every robot point's speed is capped at "
        "the Annex A.3.2 permitted speed for that region and the point's reflected mass (power and force "
        "limiting; none: no cap)",
        choices=REGIONS,
    )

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


# what the scenario's obstacle shares with the twin's: its defaults are the twin's
_OBSTACLE = {f.name: f.default for f in dataclasses.fields(Obstacle)}
_PLATE_KG, _PLATE_ZETA = PAD_DEFAULTS["collision"]
_PAD_KG, _PAD_ZETA = PAD_DEFAULTS["clamping"]


@dataclass(frozen=True)
class ObstacleSpec:
    """The obstacle: where it is placed (sim.placement) and what it is (sim.obstacles.Obstacle)."""

    kind: str = param(
        "collision", "a collision obstacle, or an object clamped in a chain's elbow", choices=("collision", "clamping")
    )
    body: str = param("platform", "the body a collision obstacle is placed against", choices=("platform", "link"))
    chain: int = param(1, "chain of the link (collision) or of the clamped elbow", low=1, high=3)
    link: int = param(2, "link 1 or 2 (collision with body = link)", low=1, high=2)
    s: float = param(0.5, "where along the link, 0 = proximal joint", low=0.0, high=1.0)
    at: float = param(0.5, "placed where the body passes at this fraction of the motion's duration", low=0.0, high=1.0)
    region: str = param(
        _OBSTACLE["region"],
        "ISO/TS 15066 body region: its force limits, and by default its spring and effective mass",
        choices=REGIONS,
    )
    mount: str = param(
        _OBSTACLE["mount"],
        "held: the region's effective mass held by the person's arm (a person); fixed: the region's spring "
        "against ground (a measuring device, the paper's fixture)",
        choices=("fixed", "held"),
    )
    position: tuple[float, float] | None = param(
        None, "explicit obstacle centre (overrides the placement)", unit="m, m"
    )
    radius: float = param(_OBSTACLE["radius"], "obstacle radius", unit="m", positive=True, high=0.2)
    stiffness: float | None = param(
        None,
        "the body region's spring behind each contact (default: the region's, ISO/TS 15066 Table A.2)",
        unit="N/mm",
        positive=True,
        high=1000.0,
    )
    anchor_stiffness: float | None = param(
        None,
        f"mount held: the person's arm holding the region (default {ARM_STIFFNESS_N_PER_M / 1000:g} N/mm, "
        "sim.obstacles.ARM_STIFFNESS_N_PER_M)",
        unit="N/mm",
        positive=True,
        high=1000.0,
    )
    mass: float | None = param(
        None,
        "held: the moving mass behind the region's spring (default: the region's effective mass, Table A.3); "
        f"fixed: each contact pad (default {_PLATE_KG:g} kg for a collision plate; for a clamped object's pads "
        f"{_PAD_KG:g} kg, raised so that a pad on its spring stays below {PAD_MODE_MAX_HZ:g} Hz: sim.obstacles)",
        unit="kg",
        positive=True,
        high=100.0,
    )
    damping_ratio: float | None = param(
        None,
        f"held: of the region's mass on the arm (default {ARM_DAMPING_RATIO:g}); fixed: of each contact pad "
        f"(default {_PLATE_ZETA:g} for a collision plate, {_PAD_ZETA:g} for a clamped object's pads)",
        low=0.0,
        high=10.0,
    )
    friction: float = param(_OBSTACLE["friction"], "robot-obstacle contact friction coefficient", low=0.0, high=2.0)


@dataclass(frozen=True)
class Scenario:
    """A validated scenario in SI units (m, rad, N/m, kg, s); ``raw`` keeps what the file wrote.

    ``controller`` is what the controller runs with on the twin: the estimator "auto" resolved (the
    twin carries a platform IMU) and the thresholds the file does not write are the estimator's
    tuned ones (a ``calibration`` file's, once ``experiments.build`` has read it). ``robot`` is
    what the file says, ``robot_path`` the resolved file (None: the shipped test bench).
    """

    name: str = param("", "label used in tables and plots (default: the file name)")
    description: str = param("", "one line on what the scenario shows")
    robot: str = param(
        TESTBENCH, "the shipped test bench, or a robot file (a relative path is relative to the scenario file)"
    )
    duration: float = param(1.5, "simulated time", unit="s", positive=True, high=600.0)
    seed: int = param(0, "seeds sensor noise, lost frames and the model error (unless [twin.perturbation] seed)", low=0)
    classifier: str = param(
        "auto",
        "who names collision/clamping and the chain: 'default' (the shipped FNNs), 'oracle' (the scenario's "
        "ground truth), a model directory from `parasafe train`, or 'auto': the FNNs for strategy auto, the "
        "scenario's own chain for a forced strategy",
    )
    calibration: str | None = param(
        None,
        "a file from `parasafe calibrate` (relative to the scenario file): its model corrections and "
        "thresholds; the [controller.detection.thresholds] keys still override its thresholds",
    )
    motion: MotionSpec = table(MotionSpec(), "the task (a rest-to-rest straight line)")
    obstacle: ObstacleSpec | None = table(None, "the obstacle (optional: without it the run is a free motion)")
    controller: ControllerSettings = table(ControllerSettings(), "the controller (control.settings)")
    twin: TwinSettings = table(TwinSettings(), "how the simulated robot differs from the controller's model")
    robot_path: str | None = fixed(None, "the robot file, resolved (None: the shipped test bench)")
    source: str = fixed("<dict>", "the file (or <dict>) it was read from", compare=False)
    base_dir: str | None = fixed(None, "where a relative robot path starts", compare=False)
    raw: dict = fixed(why="what the file writes (file units)", default_factory=dict, compare=False, repr=False)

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

    def replace(self, changes: dict | None = None, **tables: Any) -> Scenario:
        """A copy with some keys changed, in file units, validated again: nested tables or dotted
        keys, e.g. ``replace(controller={"reaction": {"strategy": "zero_g"}})``,
        ``replace({"controller.reaction.strategy": "zero_g"})``, ``replace(duration=2.0)``,
        ``replace(motion={"goal": [0.1, 0.0, 10.0]})`` (phi in deg), ``replace(obstacle=None)``.
        A key set to None is removed (back to its default)."""
        source = f"{self.source} (modified)"
        raw = with_keys(self.as_dict(), {**(changes or {}), **tables}, source)
        return scenario_from_dict(raw, source=source, base_dir=self.base_dir)

    def as_dict(self) -> dict:
        """The scenario in file form (the keys it writes, as a TOML table in file units), a deep copy."""
        return copy.deepcopy(self.raw)

    def written(self, key: str) -> dict:
        """The keys the file writes in table ``key`` (dotted), validated and in SI (``config.read_keys``)."""
        raw, spec = _get(self.raw, key), SCHEMA
        for part in key.split("."):
            spec = spec.keys[part]  # type: ignore[assignment]
        return {} if raw is _ABSENT else read_keys(raw, spec, self.source, key + ".")

    def file_value(self, key: str) -> Any:
        """The value of the dotted ``key`` as the file writes it (its default, in file units, when
        the file does not write it): for messages that quote the file."""
        value = _get(self.raw, key)
        return _default(key) if value is _ABSENT else value


SCHEMA: Table = schema_of(Scenario)


# ------------------------------------------------------------------------- renamed keys
# Keys renamed when the tables became the settings dataclasses: old -> new. A file (or a replace)
# with an old name is read as the new one, with a one-line warning, until the next release.
RENAMED: dict[str, str] = {
    "controller.estimator": "controller.estimator.kind",  # first: the old string makes room for the table
    "controller.observer_gain": "controller.estimator.gain",
    "controller.eps_r": "controller.detection.thresholds.floor",
    "controller.accel_gain": "controller.detection.thresholds.accel_gain",
    "controller.velocity_gain": "controller.detection.thresholds.velocity_gain",
    "controller.eps_g_factor": "controller.detection.thresholds.eps_g_factor",
    "controller.quasi_static": "controller.detection.quasi_static.enabled",
    "controller.squeeze_threshold": "controller.detection.quasi_static.squeeze_N",
    "controller.squeeze_lever": "controller.detection.quasi_static.lever_m",
    "controller.calibration": "calibration",
    "reaction.classifier": "classifier",
    **{
        f"reaction.{k}": f"controller.reaction.{k}"
        for k in (
            "strategy",
            "stiffness",
            "distance",
            "opening_angle",
            "elbow_opening_angle",
            "clearance",
            "max_releases",
            "torque_margin",
            "start_from",
        )
    },
    "reaction.eps_g_grace": "controller.reaction.eps_g_grace_s",
    "reaction.zero_g_settle": "controller.reaction.zero_g_settle_s",
    "reaction.max_velocity": "controller.reaction.limits.velocity",
    "reaction.max_acceleration": "controller.reaction.limits.acceleration",
    "reaction.max_jerk": "controller.reaction.limits.jerk",
    "twin.noise_scale": "twin.sensors.noise_scale",
    "twin.mass_error": "twin.perturbation.mass",
    "twin.inertia_error": "twin.perturbation.inertia",
    "twin.friction_error": "twin.perturbation.friction",
    "twin.geometry_error": "twin.perturbation.geometry",
    "twin.mass_scale": "twin.perturbation.mass_scale",
    "twin.inertia_scale": "twin.perturbation.inertia_scale",
    "twin.friction_scale": "twin.perturbation.friction_scale",
    "twin.delay_cycles": "twin.bus.delay_cycles",
    "twin.drop_rate": "twin.bus.drop_rate",
}
# the random part of the model error switched off: twin.model_error = false
NO_RANDOM_ERROR = {"twin.perturbation.mass": 0.0, "twin.perturbation.inertia": 0.0, "twin.perturbation.friction": 0.0}
_ABSENT = object()
_warned: set[str] = set()  # the old keys warned about: once each per process


def _get(d: dict, key: str) -> Any:
    for part in key.split("."):
        if not isinstance(d, dict) or part not in d:
            return _ABSENT
        d = d[part]
    return d


def _put(d: dict, key: str, value: Any) -> None:
    *tables, last = key.split(".")
    for part in tables:
        d = d.setdefault(part, {})
    d[last] = value


def _pop(d: dict, key: str) -> Any:
    """Remove the leaf ``key`` (not a table) and the tables it leaves empty; its value or _ABSENT."""
    *tables, last = key.split(".")
    path = [d]
    for part in tables:
        if not isinstance(path[-1].get(part), dict):
            return _ABSENT
        path.append(path[-1][part])
    if last not in path[-1] or isinstance(path[-1][last], dict):
        return _ABSENT
    value = path[-1].pop(last)
    for parent, part, child in zip(reversed(path[:-1]), reversed(tables), reversed(path[1:])):
        if not child:
            del parent[part]
    return value


def _warn(old: str, text: str) -> None:
    if old not in _warned:
        _warned.add(old)
        log.warning("%s", text)


def _renamed(
    raw: dict, source: str, renamed: dict[str, str] | None = None, notes: list[tuple[str, str]] | None = None
) -> dict:
    """``raw`` (file form) with the old key names (RENAMED, twin.model_error) read as the new ones, a
    warning for each (logged now, or collected in ``notes`` as (old key, text) to log once the file
    has been read); ``renamed`` collects new -> old (to name the old key in an error)."""
    raw = copy.deepcopy(raw)
    say = _warn if notes is None else lambda old, text: notes.append((old, text))
    for old, new in RENAMED.items():
        value = _pop(raw, old)
        if value is _ABSENT:
            continue
        if _get(raw, new) is not _ABSENT:
            raise ConfigError(source, old, value, f"is the old name of {new}, which the file also sets")
        _put(raw, new, value)
        if renamed is not None:
            renamed[new] = old
        say(
            old, f"{source}: key '{old}' is now '{new}' (docs/scenario.md); the old name is read until the next release"
        )
    model_error = _pop(raw, "twin.model_error")
    if model_error is not _ABSENT:
        if not isinstance(model_error, bool):
            raise ConfigError(source, "twin.model_error", model_error, "must be true or false")
        if not model_error:
            for key, value in NO_RANDOM_ERROR.items():
                _put(raw, key, value)
        say(
            "twin.model_error",
            f"{source}: key 'twin.model_error' is gone: false is [twin.perturbation] mass = inertia = friction = 0 "
            "(docs/scenario.md); the old key is read until the next release",
        )
    left = raw.pop("reaction", None)  # a table that is gone: what is left in it is unknown
    if left:
        key = next(iter(left))
        raise ConfigError(source, f"reaction.{key}", left[key], "unknown key ([reaction] is now [controller.reaction])")
    return raw


def key_values(items: Iterable[str]) -> tuple[tuple[str, Any], ...]:
    """KEY=VALUE items (``--set``) as (key, value) pairs for ``Scenario.replace``: the value read as
    TOML (true, 0.4, [1, 2]) or else as text; InputError for an item without a key."""
    import tomllib

    out = []
    for item in items:
        key, eq, text = item.partition("=")
        if not eq or not key.strip():
            raise InputError(f"--set {item!r}: must be KEY=VALUE, e.g. controller.reaction.brake_back=false")
        try:
            value = tomllib.loads(f"v = {text}")["v"]
        except tomllib.TOMLDecodeError:
            value = text
        out.append((key.strip(), value))
    return tuple(out)


def with_keys(raw: dict, changes: dict, source: str = "<dict>") -> dict:
    """The scenario table ``raw`` (file form) with ``changes`` set: nested tables or dotted keys in
    file units (old names read as the new ones), tables merged key by key, None removing a key."""
    return _merged(raw, _renamed(_nested(changes), source))


def _nested(changes: dict) -> dict:
    """``changes`` with dotted keys ("controller.reaction.strategy") as nested tables."""
    out: dict = {}
    for key, value in changes.items():
        _put(out, key, value)
    return out


def _merged(raw: dict, changes: dict) -> dict:
    """``raw`` with ``changes`` set: tables merged key by key, None removing a key or table."""
    out = dict(raw)
    for key, value in changes.items():
        if value is None:
            out.pop(key, None)
        elif isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = _merged(out[key], value)
        else:
            out[key] = value
    return out


def _default(key: str) -> Any:
    """The default of the dotted ``key`` as a file writes it (None: no such key)."""
    spec: Field | Table = SCHEMA
    for part in key.split("."):
        if not isinstance(spec, Table) or part not in spec.keys:
            return None
        spec = spec.keys[part]
    return spec.default if isinstance(spec, Field) else None


# ------------------------------------------------------------------------- reading
def controller_for_twin(values: dict, source: str) -> ControllerSettings:
    """The [controller] keys (``config.read_keys``: SI) on ControllerSettings' defaults, for the twin:
    the estimator "auto" resolved (the twin has a platform IMU), and the thresholds the table does
    not write the resolved estimator's tuned ones (``control.settings.DEFAULT_THRESHOLDS``)."""
    default = ControllerSettings()
    kind = resolve_kind(values.get("estimator", {}).get("kind", default.estimator.kind), has_imu=True)
    values = _merged(values, {"estimator": {"kind": kind}})
    base = dataclasses.replace(default, estimator=EstimatorSettings(kind=kind))  # tuned thresholds of ``kind``
    return settings_from(ControllerSettings, values, base, source, "controller.")


def _checks(v: dict, raw: dict, source: str) -> None:
    """What the keys alone cannot say (between keys); poses compared as the file writes them (deg)."""
    written = {k: _get(raw, f"motion.{k}") for k in ("start", "goal")}
    pose = {k: np.array(_default(f"motion.{k}") if x is _ABSENT else x, float) for k, x in written.items()}
    if np.allclose(pose["start"], pose["goal"]):
        raise ConfigError(source, "motion.goal", written["goal"], "must differ from motion.start")
    for key in ("start", "goal"):
        if abs(pose[key][2]) > 90:
            raise ConfigError(source, f"motion.{key}", written[key], "phi (deg) must be within +-90 deg")
    ob = v.get("obstacle", {})
    if ob.get("mount", ObstacleSpec().mount) == "fixed" and ob.get("anchor_stiffness") is not None:
        raise ConfigError(
            source,
            "obstacle.anchor_stiffness",
            _get(raw, "obstacle.anchor_stiffness"),
            "is the arm of a held region; a fixed mount stands on ground (mount = 'fixed')",
        )


def _relative(path: str, base: str | None) -> Path:
    """``path`` (a file the scenario names), relative to ``base`` (the scenario file's folder) unless absolute."""
    p = Path(path).expanduser()
    return Path(base) / p if not p.is_absolute() and base is not None else p


def _files(v: dict, source: str, base: str | None) -> Path | None:
    """The robot file the keys ``v`` name (None: the test bench), and ``v``'s calibration file made a
    path, both relative to ``base`` (the scenario file's folder); ConfigError for one that is not a file."""
    robot = v.get("robot", TESTBENCH)
    if not robot.strip():
        raise ConfigError(source, "robot", robot, "must name the test bench or a robot file")
    robot_file = None if robot == TESTBENCH else _relative(robot, base)
    if robot_file is not None and not robot_file.is_file():
        raise ConfigError(source, "robot", robot, f"no such robot file ({robot_file})")
    if v.get("calibration") is not None:
        cal = _relative(v["calibration"], base)
        if not cal.is_file():
            raise ConfigError(source, "calibration", v["calibration"], f"no such calibration file ({cal})")
        v["calibration"] = str(cal)
    return robot_file


def scenario_from_dict(
    raw: dict, source: str = "<dict>", name: str = "", base_dir: str | Path | None = None
) -> Scenario:
    """Validate a scenario table (file units, as TOML reads it) and convert it to the SI spec.
    ``base_dir``: where a relative ``robot`` path starts (default: the current directory)."""
    renamed: dict[str, str] = {}
    notes: list[tuple[str, str]] = []
    raw = _renamed(raw, source, renamed, notes)
    try:
        v = read_keys(raw, SCHEMA, source)
        _checks(v, raw, source)
        base = None if base_dir is None else str(base_dir)
        robot_file = _files(v, source, base)
        label = v.get("name") or name or Path(source).stem
        tables = {
            "motion": settings_from(MotionSpec, v.pop("motion", {}), file=source, prefix="motion."),
            "obstacle": settings_from(ObstacleSpec, v.pop("obstacle"), file=source, prefix="obstacle.")
            if "obstacle" in v
            else None,
            "controller": controller_for_twin(v.pop("controller", {}), source),
            "twin": settings_from(TwinSettings, v.pop("twin", {}), file=source, prefix="twin."),
        }
    except ConfigError as exc:  # name the key the file wrote, also an old one
        if exc.key in renamed:
            raise ConfigError(exc.file, renamed[exc.key], exc.value, exc.problem) from None
        raise
    for old, text in notes:  # after the file has been read: a file with an error gets one line
        _warn(old, text)
    return Scenario(
        **{**v, "name": label},
        **tables,
        robot_path=None if robot_file is None else str(robot_file),
        source=source,
        base_dir=base,
        raw={**raw, "name": label},
    )


def library() -> dict[str, Path]:
    """Shipped scenarios by name."""
    folder = Path(str(resources.files("parasafe") / "experiments" / "scenarios"))
    return {p.stem: p for p in sorted(folder.glob("*.toml"))}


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
def schema_rows() -> list[tuple[str, str, str, str]]:
    """(key, default as written in TOML, unit in the file, meaning) of every scenario key."""
    return [
        (key, default.strip("`"), spec.unit, spec.doc)
        for key, spec, default in key_rows(SCHEMA)
        if isinstance(spec, Field)
    ]


def keys_markdown() -> str:
    """The key table of docs/scenario.md (``parasafe scenarios --keys --markdown``): the file's units."""
    return _keys_markdown(SCHEMA)


def renames_markdown() -> str:
    """The renamed keys of docs/scenario.md: old name, new name."""
    rows = ["| old key (read until the next release) | key |", "|---|---|"]
    rows += [f"| `{old}` | `{new}` |" for old, new in RENAMED.items()]
    rows.append("| `twin.model_error = false` | `[twin.perturbation]` `mass`, `inertia`, `friction` = 0 |")
    return "\n".join(rows) + "\n"
