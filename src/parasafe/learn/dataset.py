"""The classifiers' data set, generated on the twin with the controller's default detection in the loop
(paper Sec. IV-B): what the planner classifies is the feature vector of its first detection cycle,
so a sample is a control cycle from the first detection on, computed by the code the planner runs
(``contact.features.contact_features`` of its own estimate and nominal model). Configurations,
objects, draws, the sample rule, discarded runs and the file format: docs/classifiers.md.

``generate(size, seed)`` returns a ``ContactDataset``; ``save``/``load`` keep it in one .npz file
with its metadata. Runs go through ``experiments.batch.parallel_map``: joblib, or Ray's task API.
"""

from __future__ import annotations

import contextlib
import json
import logging
import time
from dataclasses import asdict, dataclass, field, fields
from functools import lru_cache
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..config import json_default
from ..contact.features import FEATURE_NAMES, contact_features
from ..control.detection import exceeds
from ..control.modes import Mode
from ..control.trajectory import plan_point_to_point
from ..errors import ConfigError, InputError, MissingFileError, ParasafeError
from ..experiments.metrics import CONTACT_EPS_N
from ..model.robot import load_robot
from ..sim.obstacles import ARM_STIFFNESS_N_PER_M, PAPER_FIXTURE
from ..sim.placement import body_gaps, first_contact, place_clamping, place_collision

if TYPE_CHECKING:
    from ..experiments.build import Setup
    from ..experiments.scenario import Scenario

# Start poses (x m, y m, phi deg): the robot configurations. Different joint angles at each
# (translations and rotations of the platform); all well inside the workspace and far from
# singularities, also at the end of every motion below. Held out whole: a configuration's runs
# are either all in training or all in the test.
CONFIGURATIONS: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("home", (0.0, 0.0, 0.0)),
    ("right_up_ccw12", (0.06, 0.04, 12.0)),
    ("left_down_cw12", (-0.05, -0.05, -12.0)),
    ("left_up_ccw10", (-0.06, 0.05, 10.0)),
    ("right_down_cw8", (0.05, -0.05, -8.0)),
    ("up_cw15", (0.0, 0.06, -15.0)),
    ("left_up_ccw8", (-0.02, 0.06, 8.0)),
    ("down_cw18", (0.0, -0.04, -18.0)),
    ("left_down_cw4", (-0.02, -0.07, -4.0)),
)

# Poses no data set holds (RunSpec.config 9, 10, 11 index them after CONFIGURATIONS): the
# closed-loop evaluation on unseen scenarios (learn.closed_loop) starts from these.
UNSEEN_CONFIGURATIONS: tuple[tuple[str, tuple[float, float, float]], ...] = (
    ("left_cw6", (-0.05, 0.0, -6.0)),
    ("down_ccw14", (0.02, -0.06, 14.0)),
    ("right_up_cw10", (0.05, 0.05, -10.0)),
)
ALL_CONFIGURATIONS = CONFIGURATIONS + UNSEEN_CONFIGURATIONS

COLLISION_BODIES = ("platform",) + tuple(f"chain{c}_link{k}" for c in (1, 2, 3) for k in (1, 2))
CLAMPING_BODIES = tuple(f"chain{c}_elbow" for c in (1, 2, 3))
BODIES = COLLISION_BODIES + CLAMPING_BODIES  # the "body" column indexes this
REGIONS = ("hand_fingers", "lower_arm_wrist")  # ISO/TS 15066 body regions of the objects
MOUNTS = ("fixed", "held")  # sim.obstacles.MOUNTS
# the held arm's stiffness is drawn log-uniform over this factor range around its default (an
# assumption, sim.obstacles.ARM_STIFFNESS_N_PER_M): a person holds a hand more or less firmly
ARM_STIFFNESS_RANGE = (0.5, 3.0)


@dataclass(frozen=True)
class GenerationParameters:
    """Ranges the runs are drawn from (uniform; speeds and arm stiffnesses log-uniform)."""

    configurations: int = 9  # how many of CONFIGURATIONS
    collision_runs: int = 6  # per collision body and configuration
    clamping_runs: int = 14  # per chain and configuration
    motion_length: float = 0.12  # m, straight task motion from the start pose
    speed: tuple = (0.05, 0.4)  # m/s, peak platform speed (log-uniform; the paper's 0.05-0.42 m/s, Sec. IV)
    regions: tuple = REGIONS  # drawn uniformly
    mounts: tuple = MOUNTS  # drawn uniformly
    # this share of the collisions meets the paper's measuring fixture instead (10 N/mm, fixed:
    # sim.obstacles.PAPER_FIXTURE, the shipped collision scenarios' object), a softer contact than
    # any body region's
    fixture_share: float = 0.25
    rotation_deg: tuple = (-8.0, 8.0)  # collisions: rotation of the platform during the motion
    collision_at: tuple = (0.35, 0.7)  # fraction of the motion at which the body meets the obstacle
    collision_s: tuple = (0.1, 0.9)  # position along the link
    collision_radius: tuple = (0.015, 0.04)  # m
    clamping_at: tuple = (0.15, 0.5)
    clamping_radius: tuple = (0.015, 0.035)  # m, the clamped object (a hand, fingers, a wrist)
    anchor_stiffness: tuple = tuple(f * ARM_STIFFNESS_N_PER_M / 1e3 for f in ARM_STIFFNESS_RANGE)  # N/mm, held
    clamping_direction_deg: tuple = (-20.0, 20.0)  # motion direction off the elbow-closing direction
    # (0: link 1 stays still, see clamping_direction)
    window: float = 0.03  # s of samples from the first detection (the run ends then)
    collision_timeout: float = 0.4  # s after the planned first contact: a run not detected by then ends
    clamping_timeout: float = 1.6  # s (a slow clamping of a held hand is detected up to ~1 s after the touch)
    min_normal_speed: float = 0.5  # collisions: the contact point meets the obstacle with at least
    # this fraction of the normal speed of the best direction
    min_clearance: float = 0.02  # m, every other body this far from the obstacle at contact


SIZES = {
    # two runs per body and configuration (eight per chain's clamping) at four configurations, kept
    # short: well under a minute on two cores, for tests and smoke runs
    "small": GenerationParameters(
        configurations=4,
        collision_runs=2,
        clamping_runs=8,
        collision_timeout=0.25,
        clamping_timeout=1.2,
    ),
    "full": GenerationParameters(),
}


@dataclass(frozen=True, kw_only=True)
class RunSpec:
    """One run of the data set: what to simulate (drawn from the parameters, seeded)."""

    run: int
    config: int
    body: str  # an entry of BODIES
    seed: int
    speed: float
    at: float
    radius: float
    region: str
    stiffness: float | None = None  # N/mm: the paper's fixture (None: the region's own)
    mount: str
    anchor_stiffness: float  # N/mm, held: the arm
    s: float = 0.5  # collisions on a link (a clamping has none)
    rotation_deg: float = 0.0  # collisions (a clamping has none)
    direction_deg: float = 0.0  # clampings: off the elbow-closing direction
    # GenerationParameters' values, copied into each run
    window: float  # s of samples after the first detection
    timeout: float  # s after the planned first contact
    motion_length: float
    min_normal_speed: float
    min_clearance: float

    @property
    def kind(self) -> str:
        return "clamping" if self.body.endswith("_elbow") else "collision"

    @property
    def chain(self) -> int:
        return 0 if self.body == "platform" else int(self.body[5])

    @property
    def intended(self) -> tuple[str, ...]:
        """Robot bodies that may touch the object: the body itself, or both links of the clamping chain."""
        if self.kind == "clamping":
            return (f"chain{self.chain}_link1", f"chain{self.chain}_link2")
        return (self.body,)


def _uniform(rng, lo_hi):
    return float(rng.uniform(*lo_hi))


def _log_uniform(rng, lo_hi):
    return float(np.exp(rng.uniform(np.log(lo_hi[0]), np.log(lo_hi[1]))))


def run_specs(params: GenerationParameters, seed: int = 0) -> list[RunSpec]:
    """Every run of a data set. Each run's draws depend on (seed, configuration, body, repetition)
    only, so a run is the same whatever else the data set holds."""
    if not 1 <= params.configurations <= len(CONFIGURATIONS):
        raise InputError(f"configurations must be 1..{len(CONFIGURATIONS)}, got {params.configurations}")
    return specs_at(range(params.configurations), params, seed)


def specs_at(configs, params: GenerationParameters, seed: int = 0) -> list[RunSpec]:
    """The runs of ``params`` at the configurations ``configs`` (indices into ALL_CONFIGURATIONS:
    the data set's, then the UNSEEN ones)."""
    for c in configs:
        if not 0 <= c < len(ALL_CONFIGURATIONS):
            raise InputError(f"configuration must be 0..{len(ALL_CONFIGURATIONS) - 1}, got {c}")
    for name, values, known in (("regions", params.regions, None), ("mounts", params.mounts, MOUNTS)):
        if not values or (known is not None and not set(values) <= set(known)):
            raise InputError(
                f"{name} must be a non-empty subset of {known or 'the ISO/TS 15066 regions'}, got {values}"
            )
    specs: list[RunSpec] = []
    for c in configs:
        for b, body in enumerate(BODIES):
            for rep in range(params.clamping_runs if body in CLAMPING_BODIES else params.collision_runs):
                specs.append(_draw_run(params, np.random.SeedSequence([seed, c, b, rep]), len(specs), c, body))
    return specs


def _draw_run(params: GenerationParameters, ss: np.random.SeedSequence, run: int, config: int, body: str) -> RunSpec:
    """Run number ``run``, on ``body`` at configuration ``config``, drawn from ``params`` with the
    seed sequence ``ss`` (which also gives the run's own seed)."""
    rng = np.random.default_rng(ss)
    common = dict(
        run=run,
        config=config,
        body=body,
        seed=int(ss.generate_state(1)[0] % (2**31 - 1)),
        speed=_log_uniform(rng, params.speed),
        region=str(params.regions[rng.integers(len(params.regions))]),
        mount=str(params.mounts[rng.integers(len(params.mounts))]),
        anchor_stiffness=_log_uniform(rng, params.anchor_stiffness),
        **{k: getattr(params, k) for k in ("window", "motion_length", "min_normal_speed", "min_clearance")},
    )
    if body in CLAMPING_BODIES:
        return RunSpec(
            **common,
            at=_uniform(rng, params.clamping_at),
            radius=_uniform(rng, params.clamping_radius),
            direction_deg=_uniform(rng, params.clamping_direction_deg),
            timeout=params.clamping_timeout,
        )
    if rng.uniform() < params.fixture_share:
        common.update(mount=PAPER_FIXTURE["mount"], stiffness=PAPER_FIXTURE["stiffness"] / 1e3)
    return RunSpec(
        **common,
        at=_uniform(rng, params.collision_at),
        radius=_uniform(rng, params.collision_radius),
        s=_uniform(rng, params.collision_s),
        rotation_deg=_uniform(rng, params.rotation_deg),
        timeout=params.collision_timeout,
    )


# ----------------------------------------------------------------------------- motions
@lru_cache(maxsize=1)
def _robot():
    return load_robot()


def start_pose(config: int) -> np.ndarray:
    """The start pose x (m, m, rad) of configuration ``config``."""
    x, y, phi = ALL_CONFIGURATIONS[config][1]
    return np.array([x, y, np.deg2rad(phi)])


def _path_ok(robot, start, goal, n: int = 7) -> bool:
    """The straight motion stays inside the supervisor's workspace with margin and far from singularities."""
    for a in np.linspace(0.0, 1.0, n):
        x = start + a * (goal - start)
        if abs(x[0]) > 0.22 or abs(x[1]) > 0.22 or abs(x[2]) > np.deg2rad(35.0):
            return False
        try:
            q = robot.inverse_kinematics(x)
        except ParasafeError:
            return False
        if robot.type1_measure(q).min() < 0.3 or robot.type2_measure(q, x) < 0.15:
            return False
        if robot.active_limit_margin(q).min() < np.deg2rad(10.0):
            return False
    return True


def clamping_direction(robot, x0: np.ndarray, chain: int) -> np.ndarray:
    """Unit platform direction (2,) that closes the elbow of ``chain`` while its link 1 stays
    still: the null space of the qa_i row of J_qx at x0, signed so that qp_i grows."""
    J = robot.jacobian_q_x(robot.inverse_kinematics(x0), x0)
    a, p = J[3 * (chain - 1), :2], J[3 * (chain - 1) + 1, :2]
    d = np.array([-a[1], a[0]]) / np.linalg.norm(a)
    return d if p @ d > 0 else -d


def _collision_candidate(robot, spec: RunSpec, start: np.ndarray, angle: float):
    """(normal speed of the contact point at the planned contact, goal, task, obstacle position) of
    the straight motion in direction ``angle`` (rad), or None where that motion leaves the safe
    workspace, no obstacle can be placed on it or another body is within ``min_clearance`` at the
    contact."""
    link = None if spec.body == "platform" else int(spec.body[-1])
    goal = start + np.array(
        [spec.motion_length * np.cos(angle), spec.motion_length * np.sin(angle), np.deg2rad(spec.rotation_deg)]
    )
    if not _path_ok(robot, start, goal):
        return None
    try:
        task = plan_point_to_point(start, goal, spec.speed)
        if link is None:
            pos = place_collision(robot, task, "platform", spec.radius, at=spec.at)
        else:
            pos = place_collision(robot, task, "link", spec.radius, spec.chain, link, spec.s, spec.at)
    except ParasafeError:
        return None
    x_at, xd_at, _ = task.at(task.start_time + spec.at * task.duration)
    if link is None:
        vn = float(np.linalg.norm(xd_at[:2]))
    else:
        q_at = robot.inverse_kinematics(x_at)
        point = robot.contact_point(q_at, x_at, spec.chain, link, spec.s)
        v = robot.contact_jacobian(q_at, x_at, spec.chain, link, spec.s) @ xd_at
        vn = float((pos - point) @ v / np.linalg.norm(pos - point))
    gaps = body_gaps(robot, x_at, pos, spec.radius)
    if min(g for b, g in gaps.items() if b != spec.body) < spec.min_clearance:
        return None
    return vn, goal, task, pos


def _collision_motion(robot, spec: RunSpec, rng) -> tuple[np.ndarray, float] | None:
    """(goal, planned first contact time) of a straight motion in which the intended body, and no
    other, meets the obstacle squarely. The directions (every 15 deg, jittered) whose contact point
    meets the obstacle with at least ``min_normal_speed`` of the best direction's normal speed are
    tried in a seeded random order."""
    start = start_pose(spec.config)
    angles = np.deg2rad((np.arange(24) * 15.0 + rng.uniform(-7.5, 7.5)) % 360.0)
    candidates = [c for a in angles if (c := _collision_candidate(robot, spec, start, a)) is not None]
    if not candidates:
        return None
    best = max(c[0] for c in candidates)
    for i in rng.permutation(len(candidates)):
        vn, goal, task, pos = candidates[i]
        if vn < spec.min_normal_speed * best:
            continue
        t_first, bodies = first_contact(robot, task, pos, spec.radius)
        if t_first is not None and bodies == [spec.body]:
            return goal, t_first
    return None


def _clamping_motion(robot, spec: RunSpec) -> tuple[np.ndarray, float] | None:
    """(goal, planned first contact time) of the elbow-closing motion of the chain (see
    ``clamping_direction``, turned by ``direction_deg``), with the object touching only that
    chain's links first. Turned away from the elbow-closing direction, link 1 moves too, and the
    object placed at ``at`` can overlap a link at the start pose (the run would start inside it;
    the scenario check refuses such a run): the turn is then reduced (3/4, 1/2, 1/4 of it, none)
    to the largest that leaves the object clear of every body at the start."""
    start = start_pose(spec.config)
    d0 = clamping_direction(robot, start, spec.chain)
    for turn in dict.fromkeys(spec.direction_deg * f for f in (1.0, 0.75, 0.5, 0.25, 0.0)):
        c, s = np.cos(np.deg2rad(turn)), np.sin(np.deg2rad(turn))
        d = np.array([c * d0[0] - s * d0[1], s * d0[0] + c * d0[1]])
        goal = start + spec.motion_length * np.array([d[0], d[1], 0.0])
        if not _path_ok(robot, start, goal):
            continue
        task = plan_point_to_point(start, goal, spec.speed)
        try:
            pos, _ = place_clamping(robot, task, spec.chain, spec.radius, spec.at)
        except ParasafeError:
            continue
        if min(body_gaps(robot, start, pos, spec.radius).values()) <= 0:
            continue  # inside a body at the start pose
        t_first, bodies = first_contact(robot, task, pos, spec.radius)
        if t_first is None or not bodies or not set(bodies) <= set(spec.intended):
            continue
        return goal, t_first
    return None


def motion_for(spec: RunSpec) -> tuple[np.ndarray, float] | None:
    """(goal pose, planned first-contact time s) of the run's task motion, or None when no motion
    hits the intended body first (seeded by the run)."""
    robot = _robot()
    if spec.kind == "clamping":
        return _clamping_motion(robot, spec)
    return _collision_motion(robot, spec, np.random.default_rng(np.random.SeedSequence([spec.seed, 1])))


def scenario_for(spec: RunSpec, goal: np.ndarray, t_first: float, changes: dict | None = None, after: float = 0.0):
    """The scenario of one run: the body region on its mount, the default controller, reaction
    strategy "none" (the contact lasts; the run is cut ``window`` after the first detection).
    ``changes``: scenario keys set on top (``Scenario.replace``'s form), ``after`` (s) lengthens the
    run (closed-loop runs)."""
    from ..experiments.scenario import scenario_from_dict, with_keys

    start = start_pose(spec.config)
    ob = {"kind": spec.kind, "radius": spec.radius, "at": spec.at, "region": spec.region, "mount": spec.mount}
    if spec.mount == "held":
        ob["anchor_stiffness"] = spec.anchor_stiffness
    if spec.stiffness is not None:
        ob["stiffness"] = spec.stiffness
    if spec.kind == "clamping":
        ob["chain"] = spec.chain
    elif spec.body == "platform":
        ob["body"] = "platform"
    else:
        ob.update(body="link", chain=spec.chain, link=int(spec.body[-1]), s=spec.s)
    deg = np.array([1.0, 1.0, 180.0 / np.pi])
    raw = {
        "name": f"dataset_run{spec.run}",
        "description": f"data set run {spec.run}: {spec.kind} {spec.body}, {spec.region} {spec.mount}",
        "duration": round(float(t_first + spec.timeout + after), 3),
        "seed": spec.seed,
        "motion": {"start": (start * deg).tolist(), "goal": (goal * deg).tolist(), "speed": spec.speed},
        "obstacle": ob,
        "controller": {"reaction": {"strategy": "none"}},
    }
    source = f"<data set run {spec.run}>"
    return scenario_from_dict(with_keys(raw, changes or {}, source), source=source)


CHUNK_S = 0.01  # s, the closed loop runs in pieces this long, so that a run ends soon after its window
PER_CYCLE = ("t", "F_hat", "F_true", "eps_r_t", "q_est", "x_est", "xd_est", "f_contact", "mode")


def run_until_detected(scenario: Scenario, window: float) -> tuple[dict[str, Any], Setup]:
    """Run ``scenario`` (built and checked by ``experiments.build``) in pieces of CHUNK_S until
    ``window`` after the controller's first detection, its duration, or a supervisor fault.
    Returns (log with the PER_CYCLE arrays and ``touched``: body -> first touch s, setup)."""
    from ..experiments.build import build

    setup = build(scenario, warn=False)
    loop, ctl = setup.loop(), setup.controller
    parts: list[dict] = []
    touched: dict[str, float] = {}
    t_end = scenario.duration
    while setup.twin.time < t_end - 0.5 * setup.twin.control_dt:
        piece = loop.run(min(CHUNK_S, t_end - setup.twin.time))
        parts.append({k: piece[k] for k in PER_CYCLE})
        for b, tt in zip(piece["touched_bodies"], piece["touched_times"]):
            touched.setdefault(str(b), float(tt))
        if ctl.events.detection_s is not None:
            t_end = min(t_end, ctl.events.detection_s + window + 0.5 * setup.twin.control_dt)
        if ctl.supervisor.reason is not None:
            break
    log: dict[str, Any] = {k: np.concatenate([p[k] for p in parts]) for k in PER_CYCLE}
    log["f_contact"] = log["f_contact"][:, 0]
    log["touched"] = touched
    return log, setup


def wrong_first_touch(spec: RunSpec, touched: list[str]) -> str | None:
    """The discard status of a run whose first touched body (``touched``, in order) is not one the
    run intends, else None."""
    if touched and touched[0] in spec.intended:
        return None
    return f"discarded: first touched {touched[:1] or 'nothing'}, intended {list(spec.intended)}"


# ----------------------------------------------------------------------------- one run
def simulate_run(spec: RunSpec) -> dict:
    """Simulate one run and extract its samples: {"record": {...}, "samples": {column: array}}."""
    t0 = time.perf_counter()
    record = {**asdict(spec), "kind": spec.kind, "status": "ok", "samples": 0}
    motion = motion_for(spec)
    if motion is None:
        return _discarded(record, "discarded: no motion on which the intended body is hit first")
    goal, t_first = motion
    record.update(goal=goal.tolist(), planned_first_contact_s=t_first)
    try:
        with _supervisor_quiet():
            log, setup = run_until_detected(scenario_for(spec, goal, t_first), spec.window)
    except ConfigError as exc:  # refused before running (experiments.checks), e.g. the object overlaps at the start
        return _discarded(record, f"discarded: {exc.problem}")
    touched, planned = _record_run(record, spec, log, setup)
    wrong = wrong_first_touch(spec, touched)
    if wrong is None and not set(planned) <= set(spec.intended):
        wrong = f"discarded: planned bodies {planned}, intended {list(spec.intended)}"
    if wrong is not None:
        return _discarded(record, wrong)
    det = setup.controller.events.detection_s
    rows, first, none_kept = _sample_rows(spec, log, det)
    record.update(samples=int(rows.size), first_sample=bool(first.any()), wall_s=round(time.perf_counter() - t0, 3))
    if det is None or none_kept is not None:
        return _discarded(record, f"ok: {none_kept}")
    return {"record": record, "samples": _samples(spec, log, rows, first, det, setup.controller.robot)}


@contextlib.contextmanager
def _supervisor_quiet():
    """Without a reaction the impedance keeps pushing and the supervisor may trip (torque limit):
    expected here, recorded in the run's record (fault, fault_s), not worth a warning per run."""
    sup_log = logging.getLogger("parasafe.supervisor")
    level = sup_log.level
    sup_log.setLevel(logging.ERROR)
    try:
        yield
    finally:
        sup_log.setLevel(level)


def _discarded(record: dict, status: str) -> dict:
    record["status"] = status
    return {"record": record, "samples": None}


def _record_run(record: dict, spec: RunSpec, log: dict, setup) -> tuple[list[str], list[str]]:
    """What the run did, into its record; (bodies touched in order, bodies planned)."""
    ctl, sup = setup.controller, setup.controller.supervisor
    touched = sorted(log["touched"], key=log["touched"].__getitem__)
    if setup.planned is None or setup.obstacle is None:  # every data set run has its object
        raise InputError(f"data set run {spec.run}: the scenario has no obstacle")
    planned = list(setup.planned.bodies)
    record.update(
        touched_bodies=touched,
        touched_s=[round(log["touched"][b], 4) for b in touched],
        planned_bodies=planned,
        fault=None if sup.reason is None else str(sup.reason),
        fault_s=sup.trip_s,
        obstacle_position=[round(float(v), 5) for v in setup.obstacle.position],
        detection_s=ctl.events.detection_s,
        detection_path=ctl.events.detection_path,
        simulated_s=round(float(log["t"][-1]), 3),
    )
    return touched, planned


def _sample_rows(spec: RunSpec, log: dict, det: float | None) -> tuple[np.ndarray, np.ndarray, str | None]:
    """(rows kept, the mask of the detection cycle if kept, why no row is kept or None). Kept: the
    intended bodies touch the object and no other body has, from the first detection ``det`` on
    (its window), above the detector's own eps_r(t) or the detection cycle itself, task mode."""
    t = log["t"]
    if det is None:
        return np.zeros(0, np.intp), np.zeros(t.size, bool), "not detected"
    t_other = min([tt for b, tt in log["touched"].items() if b not in spec.intended], default=np.inf)
    on = log["f_contact"] > CONTACT_EPS_N
    eps = np.where(np.isnan(log["eps_r_t"]), np.inf, log["eps_r_t"])
    above = np.array([exceeds(F, e) for F, e in zip(log["F_hat"], eps)], dtype=bool)
    first = np.arange(t.size) == np.argmin(np.abs(t - det))
    keep = on & (above | first) & (log["mode"] == Mode.TASK.index) & (t < t_other) & (t >= det - 1e-9)
    rows = np.flatnonzero(keep)
    none_kept = None if rows.size else "no sample" if on[first].any() else "detected before the contact"
    return rows, first & keep, none_kept


def _samples(spec: RunSpec, log: dict, rows: np.ndarray, first: np.ndarray, det: float, nominal) -> dict:
    """The data set's columns of the kept rows; features from the controller's own (nominal) model."""
    t = log["t"]
    F, q, x, xd = log["F_hat"][rows], log["q_est"][rows], log["x_est"][rows], log["xd_est"][rows]
    n = rows.size
    return {
        "X": np.array([contact_features(nominal, *row) for row in zip(F, q, x, xd)]),
        "F_hat": F,
        "F_true": log["F_true"][rows],
        "q": q,
        "x": x,
        "t": t[rows],
        "t_since_detection": t[rows] - det,
        "first": first[rows].astype(np.int8),
        "f_contact": log["f_contact"][rows],
        "clamping": np.full(n, spec.kind == "clamping", np.int8),
        "chain": np.full(n, spec.chain if spec.kind == "clamping" else 0, np.int8),
        "config": np.full(n, spec.config, np.int16),
        "body": np.full(n, BODIES.index(spec.body), np.int16),
        "run": np.full(n, spec.run, np.int32),
    }


# ----------------------------------------------------------------------------- the data set
@dataclass
class ContactDataset:
    """Samples (one row per control cycle) and the metadata of how they were made."""

    X: np.ndarray  # (n, len(feature_names)) contact_features
    F_hat: np.ndarray  # (n, 3) the controller's estimate
    F_true: np.ndarray  # (n, 3) the twin's true contact wrench on the platform coordinates (diagnostics)
    q: np.ndarray  # (n, 9) the controller's joint angles
    x: np.ndarray  # (n, 3) the controller's platform pose
    t: np.ndarray  # (n,) s, time in the run
    t_since_detection: np.ndarray  # (n,) s since the controller's first detection in that run
    first: np.ndarray  # (n,) 1 on the first detection cycle of its run: what the planner classifies
    f_contact: np.ndarray  # (n,) N, the true contact force (sensor reading)
    clamping: np.ndarray  # (n,) 0 collision, 1 clamping
    chain: np.ndarray  # (n,) 1..3 the clamped chain, 0 for a collision
    config: np.ndarray  # (n,) index into metadata["configurations"]
    body: np.ndarray  # (n,) index into metadata["bodies"]
    run: np.ndarray  # (n,) index into metadata["runs"]
    metadata: dict = field(default_factory=dict)

    def __len__(self) -> int:
        return int(self.clamping.size)

    @property
    def feature_names(self) -> tuple[str, ...]:
        return tuple(self.metadata.get("feature_names", FEATURE_NAMES))

    def save(self, path: str | Path) -> Path:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        arrays = {c: getattr(self, c) for c in COLUMNS}
        np.savez_compressed(path, metadata=np.array(json.dumps(self.metadata, default=json_default)), **arrays)
        return path if path.suffix == ".npz" else path.with_name(path.name + ".npz")

    def subset(self, mask: np.ndarray) -> ContactDataset:
        return ContactDataset(**{c: getattr(self, c)[mask] for c in COLUMNS}, metadata=self.metadata)


def feature_indices(available, wanted) -> np.ndarray:
    """Indices in ``available`` (a data set's feature names) of the features ``wanted``."""
    names = list(available)
    missing = [f for f in wanted if f not in names]
    if missing:
        raise InputError(f"the data set has no feature(s) {', '.join(missing)}: regenerate it with this version")
    return np.array([names.index(f) for f in wanted])


COLUMNS = tuple(f.name for f in fields(ContactDataset) if f.name != "metadata")  # its arrays, in the file's order
_WIDTHS = {"X": len(FEATURE_NAMES), "F_hat": 3, "F_true": 3, "q": 9, "x": 3}  # the 2-D columns' widths


def load_dataset(path: str | Path) -> ContactDataset:
    path = Path(path)
    if not path.is_file():
        raise MissingFileError(f"no data set file {path} (make one with `parasafe dataset --out {path}`)")
    with np.load(path, allow_pickle=False) as f:
        missing = [c for c in COLUMNS + ("metadata",) if c not in f.files]
        if missing:
            raise InputError(f"{path} is not a parasafe data set: missing {', '.join(missing)}")
        return ContactDataset(**{c: f[c] for c in COLUMNS}, metadata=json.loads(str(f["metadata"])))


def generate(
    size: str | GenerationParameters = "full",
    seed: int = 0,
    workers: int | None = None,
    backend: str = "joblib",
    show: bool = True,
    specs: list[RunSpec] | None = None,
) -> ContactDataset:
    """Simulate every run of the data set of ``size`` ("small": well under a minute, for tests;
    "full": minutes) in parallel and collect the samples. ``specs`` runs only those runs (a subset of
    ``run_specs``), e.g. to check reproducibility quickly."""
    import parasafe

    from ..experiments.batch import parallel_map

    if isinstance(size, str):
        if size not in SIZES:
            raise InputError(f"size must be one of {', '.join(SIZES)}, got {size!r}")
        params, size_name = SIZES[size], size
    else:
        params, size_name = size, "custom"
    if specs is None:
        specs = run_specs(params, seed)
    t0 = time.perf_counter()
    results = parallel_map(
        simulate_run, specs, description="data set runs", workers=workers, backend=backend, show=show
    )
    wall = time.perf_counter() - t0
    parts = [r["samples"] for r in results if r["samples"] is not None]
    if parts:
        cols = {c: np.concatenate([p[c] for p in parts]) for c in COLUMNS}
    else:
        cols = {c: np.zeros((0, _WIDTHS[c]) if c in _WIDTHS else 0) for c in COLUMNS}
    metadata = {
        "format": "parasafe contact data set 2",
        "parasafe_version": parasafe.__version__,
        "created_unix_s": round(time.time(), 1),
        "size": size_name,
        "seed": seed,
        "backend": backend,
        "generation_wall_s": round(wall, 1),
        "n_samples": int(cols["clamping"].size),
        "feature_names": list(FEATURE_NAMES),
        "configurations": [
            {
                "index": i,
                "name": n,
                "start_pose": {"x_m": p[0], "y_m": p[1], "phi_deg": p[2]},
                "q_deg": np.rad2deg(_robot().inverse_kinematics(start_pose(i))).round(3).tolist(),
            }
            for i, (n, p) in enumerate(CONFIGURATIONS[: params.configurations])
        ],
        "bodies": list(BODIES),
        "parameters": asdict(params),
        "sample_rule": f"contact force of the intended bodies > {CONTACT_EPS_N:g} N, no other body touched yet, "
        "from the controller's first detection for `window` s, any |F_hat_j| >= eps_r_j(t) (the detector's "
        "thresholds of the cycle) or the first detection cycle itself, controller mode task",
        "controller": "the defaults (estimator auto, tuned thresholds, quasi-static path on), reaction strategy none",
        "runs": [r["record"] for r in results],
    }
    return ContactDataset(**cols, metadata=metadata)


def summary(ds: ContactDataset) -> dict:
    """Counts per class, chain, configuration and body; runs kept and discarded."""
    names = [c["name"] for c in ds.metadata.get("configurations", [])]
    runs = ds.metadata.get("runs", [])
    kinds = {"collision": ds.clamping == 0, "clamping": ds.clamping == 1}
    return {
        "samples": len(ds),
        **{k: int(sel.sum()) for k, sel in kinds.items()},
        "chain": {str(c): int((kinds["clamping"] & (ds.chain == c)).sum()) for c in (1, 2, 3)},
        "per_configuration": {
            name: {k: int((sel & (ds.config == i)).sum()) for k, sel in kinds.items()} for i, name in enumerate(names)
        },
        "per_body": {b: int((ds.body == i).sum()) for i, b in enumerate(ds.metadata.get("bodies", BODIES))},
        "runs": len(runs),
        "runs_with_samples": sum(1 for r in runs if r.get("samples", 0) > 0),
        "runs_discarded": sum(1 for r in runs if str(r.get("status", "")).startswith("discarded")),
        "runs_not_detected": sum(1 for r in runs if r.get("status") == "ok: not detected"),
        "first_samples": int(ds.first.sum()),
    }
