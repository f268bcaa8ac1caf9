"""``parasafe study clamping``: the failures a person next to the robot would feel, found on runs no
scenario file holds.

Four families of runs, each a scenario built and run the package's one way (``experiments.run.run``:
``build(scenario).loop().run(...)``), parasafe's defaults, Algorithm 1 with the shipped networks:

- ``random``: clampings drawn at random (seeded): a start pose near home, a chain, a speed in
  0.05-0.4 m/s, a mount (fixed, or held by a 1, 5 or 20 N/mm arm) and where along the motion the
  hand sits; the motion closes that chain's elbow (``sim.placement.elbow_closing_goal``);
- ``library``: every shipped scenario as shipped;
- ``slow_squeeze``: slow motions (0.05 m/s) that end with the hand lightly squeezed; a blind run
  (no reaction, no squeeze path) measures where the squeeze settles, the run with the reaction
  whether it is released within SLOW_RELEASE_S of the robot coming to rest;
- ``free``: free motions up to 1.5 m/s (the shipped ones and random ones) at 1x, 2x and 3x sensor
  noise (``twin.sensors.noise_scale``).

Every run becomes one row (``FailureRow``, rows.csv) and its failure classes (``failures``, the
definitions in ``FAILURES``); ``summary.md`` counts each class per family and mount.
"""

from __future__ import annotations

import json
import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, fields, replace
from pathlib import Path
from typing import Any, TypeVar

import numpy as np

from ..control.settings import QuasiStaticSettings, Strategy
from ..errors import InputError, ParasafeError
from ..experiments.batch import parallel_map, write_csv
from ..experiments.build import build
from ..experiments.metrics import RELEASE_FORCE_N, RunMetrics, reaction_history
from ..experiments.run import run
from ..experiments.scenario import Scenario, library, load_scenario
from ..model.params import read_params
from ..model.robot import Robot
from ..sim.placement import elbow_closing_goal
from .tables import dict_table

T = TypeVar("T")

# the mounts of the clamped hand, as [obstacle] keys (file units: N/mm)
MOUNTS: dict[str, dict[str, object]] = {
    "fixed": {"mount": "fixed"},
    "held 1 N/mm": {"mount": "held", "anchor_stiffness": 1.0},
    "held 5 N/mm": {"mount": "held", "anchor_stiffness": 5.0},
    "held 20 N/mm": {"mount": "held", "anchor_stiffness": 20.0},
}
SPEEDS_M_S = (0.05, 0.4)  # random clampings: uniform in between
START_XY_M = 0.05  # random start poses: x, y uniform in +-this ...
START_PHI_DEG = 15.0  # ... and phi in +-this
PATH_M = 0.12  # the elbow-closing motion's length (the shipped clampings')
AT = (0.2, 0.5)  # where along the motion the hand sits (fraction of its duration), uniform
AFTER_TASK_S = 1.5  # runs last the task and this (the reaction and its releases)
SLOW_SPEED_M_S = 0.05
SLOW_AT = (0.45, 0.9)  # a hand met late in the motion: the squeeze settles low at its end
SETTLE_N = (3.0, 15.0)  # the slow squeezes the target is about
SLOW_RELEASE_S = 0.5  # released within this of the robot coming to rest (the task's end)
FREE_SPEEDS_M_S = (0.4, 1.5)  # random free motions: uniform in between, over FREE_PATH_M
FREE_PATH_M = 0.36
NOISES = (1.0, 2.0, 3.0)
SQUEEZE_FLOOR_N = QuasiStaticSettings().squeeze_N  # the quasi-static path's default threshold: "low" below it
STEP_MM, STEP_DEG = 50.0, 20.0  # an elbow-opening step larger than the retraction's 50 mm, or 20 deg

FAILURES = {
    "not_detected": "the contact was never detected",
    "wrong_decision": "Algorithm 1 decided collision, or the wrong chain",
    "pressed_harder": "force after the reaction start above max(1.5 x its value then + 5 N, braked bound)",
    "above_limit": "force on the person above the region's ISO/TS 15066 limit (clamping: 140 N)",
    "supervisor_trip": "the supervisor tripped (safe state)",
    "not_released": "not released (every force <= 0.5 N for 200 ms), pressed again, or > 0.5 N at the end",
    "trapped_low_squeeze": f"a squeeze of 0.5-{SQUEEZE_FLOOR_N:g} N still on the hand at the end",
    "opening_halved": "an elbow-opening step was halved to stay inside the limits",
    "no_opening": "no elbow opening inside the limits",
    "large_step": f"an elbow opening's step > {STEP_MM:g} mm or > {STEP_DEG:g} deg",
    "slow_squeeze_held": f"a squeeze settling at {SETTLE_N[0]:g}-{SETTLE_N[1]:g} N not released within "
    f"{SLOW_RELEASE_S:g} s of the robot coming to rest",
    "false_detection": "a free motion detected",
}
CLAMPING_CLASSES = tuple(k for k in FAILURES if k not in ("slow_squeeze_held", "false_detection"))
COLLISION_CLASSES = ("not_detected", "pressed_harder", "above_limit", "supervisor_trip", "not_released")


@dataclass(frozen=True)
class StudyCase:
    family: str  # "random" | "library" | "slow_squeeze" | "free"
    label: str
    scenario: Scenario
    mount: str = ""  # a key of MOUNTS (clampings)
    rest_s: float | None = None  # s, when the task ends (slow squeezes)


@dataclass(frozen=True)
class Sizes:
    """How many runs of each family (``library``: the shipped scenarios, or none)."""

    poses: int = 60
    squeezes: int = 12
    free: int = 6
    library: bool = True
    noises: tuple[float, ...] = NOISES
    seed: int = 0
    # scenario keys (file units) set in every case, e.g. (("controller.reaction.brake_back", False),)
    sets: tuple[tuple[str, object], ...] = ()

    def __post_init__(self) -> None:
        for name in ("poses", "squeezes", "free"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 0:
                raise InputError(f"--{name} must be an integer >= 0, got {v!r}")
        if not self.noises or any(not (math.isfinite(n) and n >= 0) for n in self.noises):
            raise InputError(f"--noise must be noise scales >= 0, got {self.noises!r}")


# ------------------------------------------------------------------------------------------ drawing
def _clamping(base: Scenario, start, goal, chain: int, speed: float, mount: str, at: float, seed: int) -> Scenario:
    sc = base.replace(
        seed=seed,
        motion={"start": [start[0], start[1], math.degrees(start[2])], "goal": [goal[0], goal[1], 0.0], "speed": speed},
        obstacle={"kind": "clamping", "chain": chain, "at": at, "region": "hand_fingers", **MOUNTS[mount]},
        classifier="default",
        controller={"reaction": {"strategy": "auto"}},
    )
    return sc.replace(duration=round(sc.motion.plan().duration + AFTER_TASK_S, 3))


def _valid(sc: Scenario) -> bool:
    """The scenario builds (its path inside the limits, the hand placed) and the planned motion touches it."""
    try:
        setup = build(sc, warn=False)
    except ParasafeError:
        return False
    return setup.planned is not None and setup.planned.time_s is not None


def _draw(n: int, draw: Callable[[int], T | None]) -> list[T]:
    """``n`` draws of ``draw(k)`` (``k``: how many are kept so far; None or a ParasafeError: rejected),
    with at most 50 tries per draw kept."""
    out: list[T] = []
    for _ in range(50 * max(n, 1)):
        if len(out) == n:
            break
        try:
            got = draw(len(out))
        except ParasafeError:
            continue
        if got is not None:
            out.append(got)
    return out


def random_clampings(n: int, seed: int) -> list[StudyCase]:
    """``n`` random clampings (module docstring), each checked to build and touch."""
    rng = np.random.default_rng(seed)
    base = load_scenario("clamping_chain1_0.4")
    robot = Robot(read_params(base.robot_file))

    def draw(k: int) -> StudyCase | None:
        chain = int(rng.integers(1, 4))
        start = np.array([*rng.uniform(-START_XY_M, START_XY_M, 2), math.radians(rng.uniform(-1, 1) * START_PHI_DEG)])
        speed = round(float(rng.uniform(*SPEEDS_M_S)), 3)
        mount = str(rng.choice(list(MOUNTS)))
        at = round(float(rng.uniform(*AT)), 3)
        goal = elbow_closing_goal(robot, start, chain, PATH_M)
        sc = _clamping(base, start, goal, chain, speed, mount, at, seed=k + 1000 * seed)
        if not _valid(sc):
            return None
        label = f"random {k + 1}: chain {chain}, {speed:g} m/s, {mount}, at {at:g}"
        return StudyCase("random", label, sc.replace(name=f"random_{k + 1:03d}"), mount)

    out = _draw(n, draw)
    if len(out) < n:
        raise InputError(f"drew only {len(out)} of {n} valid random clampings")
    return out


def slow_squeezes(n: int, seed: int) -> list[StudyCase]:
    """``n`` slow clampings of a hand held by the 1 N/mm arm, met late in the motion from home."""
    rng = np.random.default_rng(seed + 1)
    base = load_scenario("clamping_chain1_0.05")
    robot = Robot(read_params(base.robot_file))
    mount, start = "held 1 N/mm", np.zeros(3)

    def draw(k: int) -> StudyCase | None:
        chain = int(rng.integers(1, 4))
        at = round(float(rng.uniform(*SLOW_AT)), 3)
        goal = elbow_closing_goal(robot, start, chain, PATH_M)
        sc = _clamping(base, start, goal, chain, SLOW_SPEED_M_S, mount, at, seed=k + 1000 * seed)
        if not _valid(sc):
            return None
        named = sc.replace(name=f"slow_{k + 1:03d}")
        return StudyCase(
            "slow_squeeze", f"slow squeeze {k + 1}: chain {chain}, at {at:g}", named, mount, sc.motion.plan().end_time
        )

    return _draw(n, draw)


def free_motions(n: int, noises: tuple[float, ...], seed: int, with_library: bool) -> list[StudyCase]:
    """The shipped free motions (``with_library``) and ``n`` random ones, each at every noise scale."""
    rng = np.random.default_rng(seed + 2)
    motions = [load_scenario(name) for name in library() if name.startswith("free_motion")] if with_library else []
    base = load_scenario("free_motion_1.5")

    def draw(k: int) -> Scenario:
        c = rng.uniform(-0.03, 0.03, 2)
        u = np.array([math.cos(a := rng.uniform(0, 2 * math.pi)), math.sin(a)])
        dphi = rng.uniform(-10.0, 10.0)
        a_, b_ = c - 0.5 * FREE_PATH_M * u, c + 0.5 * FREE_PATH_M * u
        sc = base.replace(
            seed=k + 1000 * seed,
            motion={
                "start": [a_[0], a_[1], -dphi / 2],
                "goal": [b_[0], b_[1], dphi / 2],
                "speed": round(float(rng.uniform(*FREE_SPEEDS_M_S)), 3),
            },
        )
        build(sc, warn=False)  # a ParasafeError: rejected
        return sc.replace(name=f"free_random_{k + 1:03d}")

    motions += _draw(n, draw)
    return [
        StudyCase("free", f"{sc.name} at {noise:g}x noise", sc.replace(twin={"sensors": {"noise_scale": noise}}))
        for sc in motions
        for noise in noises
    ]


def library_cases() -> list[StudyCase]:
    out = []
    for name in library():
        if name.startswith("free_motion"):
            continue  # in the free family, at every noise
        sc = load_scenario(name)
        mount = ""
        if sc.obstacle is not None and sc.obstacle.kind == "clamping":
            k = sc.obstacle.anchor_stiffness
            mount = "fixed" if sc.obstacle.mount == "fixed" else f"held {1.0 if k is None else k / 1e3:g} N/mm"
        out.append(StudyCase("library", name, sc, mount))
    return out


def study_cases(sizes: Sizes) -> list[StudyCase]:
    cases = (
        random_clampings(sizes.poses, sizes.seed)
        + (library_cases() if sizes.library else [])
        + slow_squeezes(sizes.squeezes, sizes.seed)
        + free_motions(sizes.free, sizes.noises, sizes.seed, sizes.library)
    )
    if not sizes.sets:
        return cases
    return [replace(c, scenario=c.scenario.replace(dict(sizes.sets))) for c in cases]


# ------------------------------------------------------------------------------------------ running
@dataclass(frozen=True)
class FailureRow:
    """One run of the study (``measure``): a row of rows.csv; the metrics keep their metrics.json
    names and units (docs/results.md)."""

    family: str  # "random" | "library" | "slow_squeeze" | "free"
    label: str
    scenario: str
    kind: str  # "free" | "collision" | "clamping"
    chain: int | None  # a clamping's
    mount: str  # a key of MOUNTS (clampings), else ""
    speed_m_s: float
    noise_scale: float
    detected: bool
    detection_delay_ms: float | None
    detection_path: str | None
    decided_as: str | None
    decided_chain: int | None
    reaction: str
    fault: str | None
    max_force_on_person_N: float
    limit_N: float | None  # the region's ISO/TS 15066 limit
    max_squeeze_N: float | None
    squeeze_at_end_N: float
    force_on_person_at_end_N: float
    released: bool | None
    release_s: float | None
    reaction_to_release_ms: float | None
    max_force_after_release_N: float | None
    force_at_reaction_start_N: float | None
    max_force_after_reaction_N: float | None
    braked_bound_N: float | None
    allowed_force_after_reaction_N: float | None
    pressed_harder: bool | None
    halvings: int  # elbow-opening steps halved
    no_opening: bool
    max_reaction_excursion_mm: float | None
    max_reaction_excursion_deg: float | None
    false_detection: bool
    max_threshold_share_before_contact: float | None
    rest_probes: int  # the probe's turns at rest (control.planner), and how many found friction
    rest_probes_free: int
    rest_s: float | None  # when the task ends (slow squeezes)
    settled_squeeze_N: float | None  # where a slow squeeze settles in a blind run
    failures: str  # the classes (``failures``), ";"-joined


ROW_KEYS = tuple(f.name for f in fields(FailureRow))


def row_of(
    m: RunMetrics, log: dict, sc: Scenario, family: str, label: str = "", mount: str = "", rest_s: float | None = None
) -> FailureRow:
    """The study's row of one run (failures still empty) from its metrics and log."""
    ob, notes = sc.obstacle, m.notes
    row: dict[str, Any] = {
        k: getattr(m, k, None) for k in ROW_KEYS
    }  # the metrics' own keys (None: not one), the rest below
    row.update(
        family=family,
        label=label,
        scenario=sc.name,
        kind="free" if ob is None else ob.kind,
        chain=None if ob is None or ob.kind != "clamping" else ob.chain,
        mount=mount,
        speed_m_s=sc.motion.speed,
        noise_scale=sc.twin.sensors.noise_scale,
        limit_N=None if m.iso_ts_15066 is None else m.iso_ts_15066.limit_N,
        squeeze_at_end_N=round(float(log["squeeze"][-1].max()), 3) if log["squeeze"].size else 0.0,
        fault=None if m.fault is None else str(m.fault),
        halvings=sum("halved" in n for n in notes),
        no_opening=any("no elbow opening inside the limits" in n for n in notes),
        rest_s=rest_s,
        failures="",
    )
    return FailureRow(**row)


def measure(case: StudyCase) -> FailureRow:
    """One case's row (with its failure classes); a slow squeeze runs blind first for its settled squeeze."""
    res = run(case.scenario, warn=False)
    row = row_of(res.metrics, res.log, case.scenario, case.family, case.label, case.mount, case.rest_s)
    if case.family == "slow_squeeze":
        blind = case.scenario.replace(
            controller={"detection": {"quasi_static": {"enabled": False}}, "reaction": {"strategy": "none"}}
        )
        log = run(blind, warn=False).log
        end = log["t"] >= log["t"][-1] - 0.1  # the last 100 ms, at rest
        row = replace(row, settled_squeeze_N=round(float(log["squeeze"][end].max(axis=1).mean()), 3))
    return replace(row, failures=";".join(failures(row)))


def failures(row: FailureRow) -> list[str]:
    """The failure classes of one row (``FAILURES``)."""
    if row.family == "free" or row.kind == "free":
        return ["false_detection"] if row.detected else []
    if row.family == "slow_squeeze":
        lo, hi = SETTLE_N
        settled = row.settled_squeeze_N
        if settled is None or not lo <= settled <= hi:
            return []  # not a squeeze the target is about
        assert row.rest_s is not None, "a slow squeeze has its rest time"
        on_time = row.released is True and row.release_s is not None and row.release_s <= row.rest_s + SLOW_RELEASE_S
        return [] if on_time else ["slow_squeeze_held"]
    clamping = row.kind == "clamping"
    return [c for c, failed in _CONTACT_CHECKS.items() if (clamping or c in COLLISION_CLASSES) and failed(row)]


def _large_step(row: FailureRow) -> bool:
    """An elbow opening's own step is too large: judged where the reaction starts with it, or with it
    after the brake back (a retraction before it would add its distance; the brake back's is a few mm)."""
    steps = reaction_history(row.reaction)
    first = steps[1:2] if steps[:1] == (Strategy.BRAKE_BACK,) else steps[:1]
    too_far = (row.max_reaction_excursion_mm or 0.0) > STEP_MM or (row.max_reaction_excursion_deg or 0.0) > STEP_DEG
    return first == (Strategy.ELBOW_OPENING,) and too_far


# the failure classes of a collision or clamping (FAILURES), in order; only COLLISION_CLASSES judge a collision
_CONTACT_CHECKS: dict[str, Callable[[FailureRow], bool]] = {
    "not_detected": lambda r: not r.detected,
    "wrong_decision": lambda r: (
        r.detected and r.decided_as is not None and (r.decided_as != "clamping" or r.decided_chain != r.chain)
    ),
    "pressed_harder": lambda r: bool(r.pressed_harder),
    "above_limit": lambda r: r.limit_N is not None and r.max_force_on_person_N > r.limit_N,
    "supervisor_trip": lambda r: r.fault is not None,
    "not_released": lambda r: r.released is not True or r.force_on_person_at_end_N > RELEASE_FORCE_N,
    "trapped_low_squeeze": lambda r: RELEASE_FORCE_N < r.squeeze_at_end_N <= SQUEEZE_FLOOR_N,
    "opening_halved": lambda r: bool(r.halvings),
    "no_opening": lambda r: r.no_opening,
    "large_step": _large_step,
}
assert tuple(_CONTACT_CHECKS) == CLAMPING_CLASSES, "one check per failure class of a clamping, in FAILURES' order"


# ------------------------------------------------------------------------------------------ summary
def _classes(r: FailureRow) -> set[str]:
    return set(r.failures.split(";")) - {""}


def class_counts(rows: list[FailureRow]) -> dict[str, dict[str, tuple[int, int]]]:
    """Per failure class of a clamping (and "any"): (runs showing it, runs) of each group: random
    clampings by mount, all random, the shipped clampings."""
    clamp = [r for r in rows if r.kind == "clamping" and r.family in ("random", "library")]
    groups = [(f"random, {m}", [r for r in clamp if r.family == "random" and r.mount == m]) for m in MOUNTS]
    groups.append(("random, all", [r for r in clamp if r.family == "random"]))
    groups.append(("shipped clampings", [r for r in clamp if r.family == "library"]))
    return {
        cls: {
            name: (sum(1 for r in sel if (cls in _classes(r)) or (cls == "any" and _classes(r))), len(sel))
            for name, sel in groups
        }
        for cls in CLAMPING_CLASSES + ("any",)
    }


def count_table(rows: list[FailureRow]) -> list[dict]:
    """``class_counts`` as summary.md and summary.json write it: "k/n" per group."""
    return [
        {"class": cls, "criterion": FAILURES.get(cls, "at least one of the above")}
        | {name: f"{k}/{n}" for name, (k, n) in groups.items()}
        for cls, groups in class_counts(rows).items()
    ]


def other_tables(rows: list[FailureRow]) -> dict[str, list[dict]]:
    """The shipped collisions, the slow squeezes and the free motions per noise, counted."""
    coll = [r for r in rows if r.family == "library" and r.kind == "collision"]
    collisions = [
        {
            "class": c,
            "criterion": FAILURES[c],
            "shipped collisions": f"{sum(c in _classes(r) for r in coll)}/{len(coll)}",
        }
        for c in COLLISION_CLASSES
    ]
    slow = [r for r in rows if r.family == "slow_squeeze"]
    lo, hi = SETTLE_N
    settled = [r for r in slow if r.settled_squeeze_N is not None and lo <= r.settled_squeeze_N <= hi]
    held = sum("slow_squeeze_held" in _classes(r) for r in settled)
    squeezes = [
        {
            "runs": len(slow),
            f"settled at {lo:g}-{hi:g} N": len(settled),
            "settled squeeze (N)": _range([r.settled_squeeze_N for r in settled]),
            f"released within {SLOW_RELEASE_S:g} s of rest": len(settled) - held,
            "held (slow_squeeze_held)": held,
            "probed at rest / found friction": f"{sum(bool(r.rest_probes) for r in slow)} / "
            f"{sum(bool(r.rest_probes_free) for r in slow)}",
        }
    ]
    free = []
    for noise in sorted({r.noise_scale for r in rows if r.family == "free"}):
        sel = [r for r in rows if r.family == "free" and r.noise_scale == noise]
        shares = [r.max_threshold_share_before_contact for r in sel if r.max_threshold_share_before_contact]
        free.append(
            {
                "noise": f"{noise:g}x",
                "free motions": len(sel),
                "speeds (m/s)": _range([r.speed_m_s for r in sel], 2),
                "false detections": sum("false_detection" in _classes(r) for r in sel),
                "largest \\|F^\\|/eps_r": f"{max(shares):.3f}" if shares else "-",
            }
        )
    return {"collisions": collisions, "slow_squeezes": squeezes, "free_motions": free}


def _range(values: list, digits: int = 1) -> str:
    v = [x for x in values if x is not None]
    return "-" if not v else f"{min(v):.{digits}f}-{max(v):.{digits}f}"


def markdown(rows: list[dict]) -> list[str]:
    return dict_table(rows, list(rows[0]) if rows else [], lambda v: "-" if v is None else str(v))


def summary_markdown(rows: list[FailureRow], command: str) -> str:
    """summary.md: the counts per failure class (``count_table``) and the other families' tables."""
    other = other_tables(rows)
    n = {f: sum(r.family == f for r in rows) for f in ("random", "library", "slow_squeeze", "free")}
    lines = [
        f"# Failure classes on the twin (`{command}`)",
        "",
        f"{len(rows)} runs: {n['random']} random clampings, {n['library']} shipped contact scenarios, "
        f"{n['slow_squeeze']} slow squeezes, {n['free']} free motions (each at every noise scale). Parasafe's "
        "defaults, Algorithm 1 with the shipped networks; rows.csv holds every run.",
        "",
    ]
    for title, body in (
        ("Clampings: runs with each failure class", count_table(rows)),
        ("Shipped collisions", other["collisions"]),
        (
            f"Slow squeezes (0.05 m/s, the 1 N/mm arm; released within {SLOW_RELEASE_S:g} s of the task's end?)",
            other["slow_squeezes"],
        ),
        ("Free motions at 1x-3x sensor noise", other["free_motions"]),
    ):
        lines += [f"## {title}", "", *markdown(body), ""]
    return "\n".join(lines)


def figure(rows: list[FailureRow], path: Path) -> None:
    """Left: the largest force on the person after the reaction start against its value at the start
    (every clamping), with the pressed-harder line 1.5 x + 5 N; right: the count of each class."""
    from matplotlib.figure import Figure

    from ..experiments.metrics import PRESS_ALLOWANCE_N, PRESS_FACTOR

    clamp = [r for r in rows if r.kind == "clamping" and r.family in ("random", "library") and r.detected]
    fig = Figure(figsize=(12.0, 4.8), constrained_layout=True)
    ax, bx = fig.subplots(1, 2)
    for i, mount in enumerate(MOUNTS):
        sel = [r for r in clamp if r.mount == mount and r.force_at_reaction_start_N is not None]
        x = [r.force_at_reaction_start_N for r in sel]
        y = [r.max_force_after_reaction_N for r in sel]
        ax.scatter(x, y, s=18, color=f"C{i}", label=mount, alpha=0.8)
    hi = max([r.force_at_reaction_start_N or 0.0 for r in clamp] + [10.0])
    xs = np.linspace(0.0, hi, 50)
    ax.plot(xs, PRESS_FACTOR * xs + PRESS_ALLOWANCE_N, "k--", lw=1.0, label="1.5 x + 5 N (allowed)")
    ax.plot(xs, xs, color="0.6", lw=0.8, label="no rise")
    ax.set_xlabel("force on the person at the reaction start (N)")
    ax.set_ylabel("largest force after the reaction start (N)")
    ax.set_yscale("symlog", linthresh=10.0)
    ax.set_title("Does the reaction press harder? (every detected clamping)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    counts = class_counts(rows)
    yy = np.arange(len(counts))
    for dy, group, what in ((-0.2, "random, all", "random clampings"), (0.2, "shipped clampings", "shipped clampings")):
        runs = [c[group][0] for c in counts.values()]
        bx.barh(yy + dy, runs, height=0.4, label=f"{what} ({counts['any'][group][1]})")
    bx.set_yticks(yy, list(counts), fontsize=8)
    bx.invert_yaxis()
    bx.set_xlabel("runs")
    bx.set_title("Runs with each failure class", fontsize=10)
    bx.legend(fontsize=8)
    bx.grid(alpha=0.3, axis="x")
    fig.savefig(path, dpi=120)


def clamping_failure_study(
    out: str | Path, sizes: Sizes = Sizes(), workers: int | None = None, show: bool = True
) -> list[FailureRow]:
    """Every case of ``sizes``, in parallel with a progress bar; writes ``out``/rows.csv, summary.md,
    summary.json and failures.png; returns the rows."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    cases = study_cases(sizes)
    # the longest runs first, so that the last worker does not finish alone
    order = sorted(range(len(cases)), key=lambda i: -cases[i].scenario.duration * (2 if cases[i].rest_s else 1))
    done = parallel_map(measure, [cases[i] for i in order], "study runs", workers, show=show)
    rows = [r for _, r in sorted(zip(order, done), key=lambda p: p[0])]
    write_csv(out / "rows.csv", [asdict(r) for r in rows], ROW_KEYS)
    command = (
        f"parasafe study clamping --poses {sizes.poses} --squeezes {sizes.squeezes} --free {sizes.free} "
        f"--seed {sizes.seed}"
        + ("" if sizes.library else " --no-library")
        + "".join(f" --set {k}={str(v).lower() if isinstance(v, bool) else v}" for k, v in sizes.sets)
    )
    (out / "summary.md").write_text(summary_markdown(rows, command))
    (out / "summary.json").write_text(
        json.dumps({"command": command, "clampings": count_table(rows), **other_tables(rows)}, indent=1) + "\n"
    )
    figure(rows, out / "failures.png")
    return rows
