"""``parasafe soak``: an endurance run of random task motions with random contacts on ONE twin.

The twin is built once and never resets (one physics, one set of sensors, one noise stream, like
the bench's real-time computer running for minutes). Each episode

1. settles for ``settle_s`` under a hold at the measured pose (a new controller: the observer
   starts from rest);
2. plans a random rest-to-rest task from the measured pose to a random goal within ``xy_limit``
   and ``phi_limit_deg`` at a random peak speed in ``speed_range``;
3. with probability ``contact_probability`` moves a collision obstacle onto the path
   (``sim.placement.place_collision``, ``Twin.move_obstacle``), otherwise parks it 2 m away;
4. runs a new controller (retraction) for the task and a tail, until the robot is at rest and clear.

Recorded (``SoakSummary``): supervisor trips (there must be none), the largest |F^| contact-free
(settles, and episodes before their first contact) as a share of the detector's threshold of each
cycle (1 would be a false detection) and at rest as a share of the threshold floor, its drift from
the run's first half to its second, the contacts, RSS and cycles per second.

A contact must be detected and released if it is *detectable*: the true wrench on the platform
through the estimator's own response (``ideal_estimate``: what a perfect model would let it see)
exceeds ``detectable_margin`` x eps_r on some axis. Below that ("gentle": a body that barely moves
on after touching presses a few N) it is under the thresholds by design, counted and its force
reported; placements ask for a planned penetration of ``min_depth`` so that most contacts are firm.
README, "Endurance", has a 10-minute run's figures.
"""

from __future__ import annotations

import dataclasses
import gc
import json
import math
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..config import json_default
from ..control.controller import Controller
from ..control.settings import ControllerSettings
from ..control.trajectory import hold
from ..errors import InputError, ParasafeError
from ..experiments.build import build
from ..experiments.logs import scenario_logging
from ..experiments.metrics import CONTACT_EPS_N, run_metrics
from ..experiments.scenario import Scenario, scenario_from_dict
from ..sim.placement import body_gaps, first_contact, place_collision
from ..sim.runner import ClosedLoop, no_contact_record
from ..sim.twin import CONTROL_DT

BODIES = ("platform", "link")


@dataclass(frozen=True)
class SoakSettings:
    minutes: float = 10.0  # simulated minutes (10 -> 600k cycles at 1 kHz)
    seed: int = 0
    xy_limit: float = 0.10  # m, |x|, |y| of the random goals
    phi_limit_deg: float = 15.0  # deg, |phi| of the random goals
    speed_range: tuple = (0.05, 0.42)  # m/s, peak platform speed of a task
    min_path: float = 0.03  # m, shortest translation of a task
    contact_probability: float = 0.6  # share of episodes with an obstacle on the path
    at_range: tuple = (0.3, 0.6)  # fraction of the motion at which the obstacle is met
    s_range: tuple = (0.3, 0.9)  # where along a link
    obstacle_radius: float = 0.02  # m
    obstacle_stiffness: float = 10.0  # N/mm (docs/design.md: calibrated to the paper's Fig. 8a)
    other_body_clearance: float = 0.06  # m, gap of the other bodies at the first contact (> d_react)
    min_depth: float = 0.005  # m, how far the planned motion would press into the obstacle
    detectable_margin: float = 1.2  # a contact must be detected if an ideal observer's estimate
    # (the true wrench through the observer's lag) exceeds this x eps_r
    n_obstacles: int = 2  # relocated in turn; the others stay parked
    park_distance: float = 2.0  # m from the base centre: out of any reach
    settle_s: float = 0.3  # s under a hold trajectory before each task
    tail_s: float = 0.4  # s after the task's end (reaction, release)
    max_extra_s: float = 1.5  # s more while the robot still moves or touches
    rest_speed: float = 2e-3  # m/s (and rad/s): "at rest"
    # controller.estimator.kind of the soak's scenario (None: the scenario default); another estimator
    # runs with its tuned thresholds and the reaction from the measured state (docs/estimators.md)
    estimator: str | None = None
    settings: tuple = ()  # (scenario key, value) pairs set on the soak's scenario (the controller's, to compare)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.minutes) and round(self.minutes * 60.0 / CONTROL_DT) >= 1):
            raise InputError(
                f"minutes must be at least one control cycle ({CONTROL_DT / 60.0:.1e} min), got {self.minutes!r}"
            )
        if not (isinstance(self.seed, int) and self.seed >= 0):
            raise InputError(f"seed must be an integer >= 0, got {self.seed!r}")
        lo, hi = self.speed_range
        if not 0 < lo <= hi:
            raise InputError(f"speed_range must be 0 < low <= high, got {self.speed_range!r}")
        if not 0 <= self.contact_probability <= 1:
            raise InputError(f"contact_probability must be in [0, 1], got {self.contact_probability!r}")
        if not (isinstance(self.n_obstacles, int) and self.n_obstacles >= 1):
            raise InputError(f"n_obstacles must be an integer >= 1, got {self.n_obstacles!r}")
        # from the square's centre no goal inside it lies farther than sqrt(2) xy_limit
        if not 0 <= self.min_path < math.sqrt(2.0) * self.xy_limit:
            raise InputError(
                f"min_path must be >= 0 and below sqrt(2) x xy_limit ({math.sqrt(2.0) * self.xy_limit:g} m), "
                f"got {self.min_path!r}"
            )

    def as_dict(self) -> dict:
        """The settings as soak.json's summary writes them (tuples as lists)."""
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in asdict(self).items()}


def soak_scenario(s: SoakSettings) -> Scenario:
    """The scenario the soak's twin and controllers are built from (``experiments.build``): the
    defaults of every table, the soak's seed, its obstacles and the retraction strategy. Its
    motion only supplies the task limits; each episode plans its own start, goal and speed."""
    sc = scenario_from_dict(
        {
            "name": f"soak (seed {s.seed})",
            "seed": s.seed,
            "motion": {"start": [0.0, 0.0, 0.0]},
            # the paper's fixture (docs/design.md: 10 N/mm against ground), as the collision scenarios
            "obstacle": {
                "kind": "collision",
                "radius": s.obstacle_radius,
                "mount": "fixed",
                "stiffness": s.obstacle_stiffness,
            },
            "controller": {
                "reaction": {"strategy": "retraction", **({} if s.estimator is None else {"start_from": "actual"})},
                **({} if s.estimator is None else {"estimator": {"kind": s.estimator}}),
            },
        },
        source="<soak>",
    )
    return sc.replace(dict(s.settings)) if s.settings else sc


# the largest estimate at rest (a share of the threshold floor) in the run's second half may be
# DRIFT_GROWTH x the first half's + DRIFT_ALLOWANCE (the noise of a share near zero): more is drift
DRIFT_GROWTH = 1.5
DRIFT_ALLOWANCE = 0.05


def ideal_estimate(F: np.ndarray, estimator) -> np.ndarray:
    """F (n, 3) through ``estimator``'s own response to a wrench its model does not explain
    (``wrench_response``: per axis a discrete transfer function): what it would estimate with a
    perfect model and no sensor noise."""
    from scipy.signal import lfilter

    out = np.zeros_like(F)
    for j, (b, a) in enumerate(estimator.wrench_response()):
        out[:, j] = lfilter(b, a, F[:, j])
    return out


def threshold_floor(settings: ControllerSettings) -> np.ndarray:
    """eps_r: the floor of the thresholds of a scenario's controller (N, N, Nm)."""
    th = settings.detection.thresholds
    assert th is not None, "the scenario's controller carries its thresholds"
    return np.asarray(th.floor, float)


def floor_share(F: np.ndarray, eps_r: np.ndarray) -> float:
    """The largest |F_j| of F (n, 3) as a share of the threshold floor eps_r,j (0 for no rows)."""
    return float((np.abs(F).max(axis=0) / eps_r).max()) if len(F) else 0.0


def task_record(k: int, start, goal, speed: float, duration_s: float, placed: dict | None, **index) -> dict:
    """soak.json's first keys of episode ``k``: its task and obstacle (``Soak.place``'s draw; ``index``:
    which of the soak's obstacles)."""
    obstacle = None
    if placed is not None:
        obstacle = {
            **index,
            "body": placed["body"],
            "at": round(placed["at"], 3),
            "position": np.round(placed["position"], 5).tolist(),
            "planned_bodies": placed["planned_bodies"],
        }
    return {
        "episode": k,
        "start": np.round(start, 5).tolist(),
        "goal": np.round(goal, 5).tolist(),
        "speed_m_s": round(speed, 4),
        "duration_s": round(duration_s, 3),
        "obstacle": obstacle,
    }


def with_progress(run, description: str, total: float, show: bool, completed=lambda done: done):
    """``run(progress)`` under a progress bar to ``total`` (``completed`` maps what ``run`` reports
    to the bar), or ``run()`` without one."""
    if not show:
        return run()
    from ..experiments.batch import progress_bar

    with progress_bar() as bar:
        task = bar.add_task(description, total=total)
        return run(lambda done, _total: bar.update(task, completed=completed(done)))


@dataclass(frozen=True)
class EpisodeCounts:
    """The soak report's counts over its episodes (``Soak``'s, and the bridged soak's, which records
    the same keys per episode): contacts placed, touched, detectable, detected and released, the
    gentle ones (below eps_r by design: reported only), false detections, zero-g, the largest force
    and the slowest release."""

    episodes: int
    contact_free_episodes: int
    contacts_placed: int
    contacts_touched: int
    contacts_detectable: int
    contacts_detected: int
    contacts_released: int
    missed_contacts: int
    gentle_contacts: int
    gentle_contacts_max_force_N: float | None  # N
    placed_not_touched: int
    false_detections: int
    zero_g_episodes: int
    rest_probes: int
    rest_probes_free: int
    max_contact_force_N: float | None  # N
    max_reaction_to_release_ms: float | None  # ms

    @classmethod
    def of(cls, eps: list[dict]) -> EpisodeCounts:
        placed = [e for e in eps if e["obstacle"] is not None]
        touched = [e for e in eps if e["touched"]]
        detectable = [e for e in touched if e["detectable"]]
        gentle = [e for e in touched if not e["detectable"]]
        return EpisodeCounts(
            episodes=len(eps),
            contact_free_episodes=len(eps) - len(placed),
            contacts_placed=len(placed),
            contacts_touched=len(touched),
            contacts_detectable=len(detectable),
            contacts_detected=sum(1 for e in detectable if e["detected"] and not e["false_detection"]),
            contacts_released=sum(1 for e in detectable if e["released"]),
            missed_contacts=sum(1 for e in detectable if not e["detected"]),
            gentle_contacts=len(gentle),
            gentle_contacts_max_force_N=max((e["max_contact_force_N"] for e in gentle), default=None),
            placed_not_touched=sum(1 for e in placed if not e["touched"]),
            false_detections=sum(1 for e in eps if e["false_detection"]),
            zero_g_episodes=sum(1 for e in eps if e["zero_g"]),
            rest_probes=sum(e["rest_probes"] for e in eps),
            rest_probes_free=sum(e["rest_probes_free"] for e in eps),
            max_contact_force_N=max((e["max_contact_force_N"] for e in touched), default=None),
            max_reaction_to_release_ms=max(
                (e["reaction_to_release_ms"] for e in touched if e["reaction_to_release_ms"] is not None), default=None
            ),
        )

    @property
    def every_contact_handled(self) -> bool:
        """No false detection, every placed contact touched, every detectable one detected and released."""
        n = self.contacts_detectable
        return (
            self.false_detections == 0
            and self.contacts_detected == n
            and self.contacts_released == n
            and self.placed_not_touched == 0
        )

    def as_dict(self) -> dict:
        """soak.json's ``summary`` (the fields in order, nested values as JSON takes them)."""
        return asdict(self)


@dataclass(frozen=True)
class SoakSummary(EpisodeCounts):
    """``parasafe soak``'s verdict and figures: soak.json's ``summary`` (module docstring)."""

    minutes: float
    seed: int
    cycles: int
    target_cycles: int
    simulated_s: float  # s
    wall_s: float  # s
    cycles_per_s: float | None
    realtime_factor: float | None
    gentle_contacts_detected: int
    supervisor_trips: int
    trips: list[dict]  # episode, phase, t, reason, message of each
    overruns: int  # wall-clock steps over the cycle budget (preemption included)
    cpu_overruns: int  # steps whose own computation exceeded it
    largest_cycle_us: float  # us, the compiled cycle's largest step, wall clock
    largest_cycle_cpu_us: float  # us, ... in CPU time
    eps_r: list[float]  # N, N, Nm: the thresholds' floor
    max_free_F_hat: list[float]  # N, N, Nm: the largest |F^| per axis, contact-free
    max_free_F_hat_ratio: float
    max_rest_F_hat: list[float]  # N, N, Nm: ... while held at rest
    max_rest_F_hat_ratio: float
    rest_F_hat_ratio_first_half: float
    rest_F_hat_ratio_second_half: float
    max_free_threshold_ratio: float  # the largest |F^_j| / eps_r,j(t) contact-free (1: a false detection)
    rss_start_MB: float
    rss_after_warmup_MB: float
    rss_end_MB: float
    rss_growth_after_warmup_MB: float
    settings: dict  # SoakSettings, as JSON
    ok: bool  # the soak's verdict (``Soak.summary``)


def rss_mb() -> float:
    import psutil

    return psutil.Process().memory_info().rss / 2**20


class Soak:
    """State of one soak run; ``run()`` returns the summary (see module docstring)."""

    def __init__(self, settings: SoakSettings = SoakSettings()):
        self.s = settings
        self.rng = np.random.default_rng(settings.seed)
        self.scenario = soak_scenario(settings)
        angles = 2 * np.pi * np.arange(settings.n_obstacles) / settings.n_obstacles
        self.parked = [settings.park_distance * np.array([np.cos(a), np.sin(a)]) for a in angles + np.pi / 4]
        # one twin for the whole soak, its obstacles parked out of reach; a controller per episode
        self.setup = build(self.scenario, warn=False, obstacles_at=self.parked)
        self.twin = self.setup.twin
        self.robot = self.setup.controller.robot  # the controller's model
        self.settings = self.setup.controller.settings
        self.loop: ClosedLoop | None = None
        self.on_step = None  # ClosedLoop.run's on_step for every phase (scripts/soak_episode.py)
        self.eps_r = threshold_floor(self.settings)
        self.cycles = 0
        self.episodes: list[dict] = []
        self.trips: list[dict] = []
        self.overruns = 0  # wall-clock steps over the cycle budget (preemption included)
        self.cpu_overruns = 0  # steps whose own computation (CPU time) exceeded it
        self.largest_cycle_s = 0.0  # s, the compiled cycle's largest compute time over the soak
        self.largest_cycle_cpu_s = 0.0  # s, ... in CPU time (without preemption)
        self.free_F_hat = np.zeros(3)  # largest |F^| per axis in contact-free stretches
        self.rest_F_hat = np.zeros(3)  # largest |F^| per axis while holding at rest (drift)
        self.free_threshold_ratio = 0.0  # largest |F^_j| / eps_r,j(t) in contact-free stretches

    # ------------------------------------------------------------- pieces
    def measured_pose(self) -> np.ndarray:
        m = self.twin.last_measurement
        q_guess = np.stack([m.qa, m.qp, np.zeros(3)], 1).reshape(-1)
        return self.robot.forward_kinematics(m.qa, q_guess=q_guess)

    def _controller(self, task) -> Controller:
        """A new controller (fresh observer and planner) for ``task``, on the running loop."""
        ctl = self.setup.controller_for(task)
        self.loop = self.setup.loop()
        self.loop.controller = ctl
        return ctl

    def _run(self, controller: Controller, duration: float, episode: int, phase: str) -> dict:
        with scenario_logging(f"{self.scenario.name}, episode {episode} ({phase})"):
            assert self.loop is not None, "_controller makes the loop"
            log = self.loop.run(duration, on_step=self.on_step)
        self.cycles += len(log["t"])
        sup = controller.supervisor
        self.overruns += sup.overruns
        self.cpu_overruns += controller.cycle.cpu_overruns
        self.largest_cycle_s = max(self.largest_cycle_s, controller.cycle.max_duration_s)
        self.largest_cycle_cpu_s = max(self.largest_cycle_cpu_s, controller.cycle.max_cpu_s)
        if sup.reason is not None:
            self.trips.append(
                {"episode": episode, "phase": phase, "t": sup.trip_s, "reason": sup.reason, "message": sup.message}
            )
        return log

    def _free(self, F_hat: np.ndarray, eps_r_t: np.ndarray) -> None:
        """Contact-free cycles: the largest estimate, and its largest share of the detector's own
        threshold of that cycle (which follows the commanded motion); >= 1 is a false detection."""
        if len(F_hat):
            self.free_F_hat = np.maximum(self.free_F_hat, np.abs(F_hat).max(axis=0))
            ok = np.all(np.isfinite(eps_r_t), axis=1)
            if ok.any():
                share = float(np.max(np.abs(F_hat[ok]) / eps_r_t[ok]))
                self.free_threshold_ratio = max(self.free_threshold_ratio, share)

    def _at_rest(self) -> bool:
        xd = self.twin.true_xd()
        return bool(np.linalg.norm(xd[:2]) < self.s.rest_speed and abs(xd[2]) < self.s.rest_speed)

    def _touching(self) -> bool:
        return bool(self.twin.data.ncon and self.twin.contact().max_force > CONTACT_EPS_N)

    def random_task(self, start: np.ndarray):
        s = self.s
        for _ in range(1000):
            goal = np.array(
                [
                    self.rng.uniform(-s.xy_limit, s.xy_limit),
                    self.rng.uniform(-s.xy_limit, s.xy_limit),
                    np.deg2rad(self.rng.uniform(-s.phi_limit_deg, s.phi_limit_deg)),
                ]
            )
            if np.linalg.norm(goal[:2] - start[:2]) >= s.min_path:
                break
        else:
            raise InputError(
                f"soak: no goal {s.min_path:g} m (min_path) from the start within +-{s.xy_limit:g} m (xy_limit) "
                "in 1000 draws"
            )
        speed = float(self.rng.uniform(*s.speed_range))
        motion = dataclasses.replace(self.scenario.motion, start=tuple(start), goal=tuple(goal), speed=speed)
        return goal, speed, motion.plan(t0=self.twin.time)

    def place(self, task) -> dict | None:
        """A collision obstacle on the task's path: where, against which body, when planned."""
        s = self.s
        for _ in range(20):
            body = str(self.rng.choice(BODIES))
            chain, link = int(self.rng.integers(1, 4)), int(self.rng.integers(1, 3))
            sl = float(self.rng.uniform(*s.s_range))
            at = float(self.rng.uniform(*s.at_range))
            try:
                pos = place_collision(self.twin.robot, task, body, s.obstacle_radius, chain, link, sl, at)
            except ParasafeError:
                continue
            t_first, bodies = first_contact(self.twin.robot, task, pos, s.obstacle_radius, dt=2e-3)
            if t_first is None or t_first - task.start_time < 0.05:
                continue  # touching from the start, or never: draw again
            # other bodies clear by more than the retraction distance: a retraction that drives
            # another body into the obstacle makes a second contact that Algorithm 1 (one reaction,
            # then hold) leaves standing when it stays below eps_r (see README, soak)
            gaps = body_gaps(self.twin.robot, task.at(t_first)[0], pos, s.obstacle_radius)
            if min(g for b, g in gaps.items() if b not in bodies) < s.other_body_clearance:
                continue
            # a firm contact: without a reaction the planned motion would press this deep into the
            # obstacle (a body that barely moves on after touching makes a contact of a few N, below
            # eps_r by design; see the "detectable" criterion in episode())
            depth = -min(
                min(body_gaps(self.twin.robot, task.at(t)[0], pos, s.obstacle_radius)[b] for b in bodies)
                for t in np.arange(t_first, task.end_time + 1e-9, 5e-3)
            )
            if depth < s.min_depth:
                continue
            target = "platform" if body == "platform" else f"chain{chain}_link{link}"
            return {
                "position": pos,
                "body": target,
                "at": at,
                "planned_first_contact_s": t_first,
                "planned_bodies": bodies,
                "planned_depth_m": depth,
            }
        return None

    # ------------------------------------------------------------- episode
    def run_to(self, k: int) -> None:
        """Episodes 0 .. k-1 as the soak runs them: episode ``k`` then starts where the soak's does."""
        for j in range(k):
            self.episode(j)

    def episode(self, k: int) -> dict:
        s = self.s
        settle_ratio = self._settle(k)
        # 2. a random task from the measured pose
        start = self.measured_pose()
        goal, speed, task = self.random_task(start)
        # 3. an obstacle on its path, or none
        j = k % s.n_obstacles
        placed = self.place(task) if self.rng.random() < s.contact_probability else None
        if placed is not None:
            self.twin.move_obstacle(j, placed["position"])
        # 4. the task with a new controller, then until at rest and clear
        ctl = self._controller(task)
        log = self._task_log(ctl, task, k)
        self.last_log, self.last_events = log, ctl.events  # the latest episode, for inspection
        m = run_metrics(log, ctl.events, self.scenario.obstacle if placed is not None else None)
        t0 = m.contact_start_s
        # what a perfect model would let the observer see: the true wrench through its first-order lag
        visible = floor_share(ideal_estimate(log["F_true"], ctl.estimator), self.eps_r)
        free = log["t"] < t0 if t0 is not None else np.ones(len(log["t"]), dtype=bool)
        self._free(log["F_hat"][free], log["eps_r_t"][free])
        free_ratio = floor_share(log["F_hat"][free], self.eps_r)
        still_touching = self._touching()
        if placed is not None:
            self.twin.move_obstacle(j, self.parked[j])
        duration = float(log["t"][-1] - log["t"][0]) + CONTROL_DT
        return {
            **task_record(k, start, goal, speed, duration, placed, index=j),
            "touched": t0 is not None,
            "visible_ratio": round(visible, 3),
            "detectable": t0 is not None and visible >= s.detectable_margin,
            "detected": m.detected,
            "false_detection": m.false_detection,
            "detection_delay_ms": m.detection_delay_ms,
            "reaction": m.reaction,
            "released": bool(m.released and not still_touching) if t0 is not None else None,
            "reaction_to_release_ms": m.reaction_to_release_ms,
            "max_contact_force_N": m.max_contact_force_N,
            "zero_g": m.zero_g_triggered,
            "fault": ctl.supervisor.reason,
            "free_F_hat_ratio": round(max(free_ratio, settle_ratio), 4),
            "rest_F_hat_ratio": round(settle_ratio, 4),
            "rest_probes": m.rest_probes,
            "rest_probes_free": m.rest_probes_free,
        }

    def _settle(self, k: int) -> float:
        """1. Hold at the measured pose (the previous episode ended at rest); the largest |F^| as a
        share of the threshold floor."""
        ctl = self._controller(hold(self.measured_pose(), self.twin.time))
        log = self._run(ctl, self.s.settle_s, k, "settle")
        self._free(log["F_hat"], log["eps_r_t"])
        self.rest_F_hat = np.maximum(self.rest_F_hat, np.abs(log["F_hat"]).max(axis=0))
        return floor_share(log["F_hat"], self.eps_r)

    def _task_log(self, ctl: Controller, task, k: int) -> dict:
        """The task and its tail, then 0.1 s more at a time while the robot moves or touches (up to
        ``max_extra_s``): one log, with the first contact's record."""
        s = self.s
        logs = [self._run(ctl, task.duration + s.tail_s, k, "task")]
        extra = 0.0
        while (
            extra < s.max_extra_s - 1e-9 and ctl.supervisor.reason is None and (not self._at_rest() or self._touching())
        ):
            logs.append(self._run(ctl, 0.1, k, "task"))
            extra += 0.1
        log = {
            key: np.concatenate([lg[key] for lg in logs])
            for key in ("t", "F_hat", "eps_r_t", "F_true", "f_contact", "squeeze", "x_d", "x", "xd", "closure")
        }
        log["touched_bodies"] = logs[0]["touched_bodies"]
        touching = next((lg for lg in logs if str(lg["contact_body"])), None)  # the first contact's record
        log.update(no_contact_record() if touching is None else {key: touching[key] for key in no_contact_record()})
        return log

    # ---------------------------------------------------------------- run
    def run(self, progress=None) -> SoakSummary:
        s = self.s
        total = int(round(s.minutes * 60.0 / CONTROL_DT))
        gc.collect()
        rss_start = rss_mb()
        wall0 = time.perf_counter()
        rss_warm = None
        k = 0
        while self.cycles < total:
            self.episodes.append(self.episode(k))
            k += 1
            if k == 1:  # after the warm-up episode (JIT, caches)
                gc.collect()
                rss_warm = rss_mb()
            if progress is not None:
                progress(min(self.cycles, total), total)
        wall = time.perf_counter() - wall0
        gc.collect()
        rss_end = rss_mb()
        assert rss_warm is not None, "the warm-up episode ran (minutes > 0)"
        return self.summary(total, wall, rss_start, rss_warm, rss_end)

    def summary(self, total: int, wall: float, rss_start: float, rss_warm: float, rss_end: float) -> SoakSummary:
        eps = self.episodes
        gentle = [e for e in eps if e["touched"] and not e["detectable"]]
        ratio = float((self.free_F_hat / self.eps_r).max())
        rest_ratio = float((self.rest_F_hat / self.eps_r).max())
        # drift: an estimator that drifts grows at rest over the run; the estimate at rest itself is
        # the drives' stiction the model cannot see (up to ~2 N with the fusion's 4 N floor)
        half = len(eps) // 2
        rest_first = max((e["rest_F_hat_ratio"] for e in eps[:half]), default=0.0)
        rest_last = max((e["rest_F_hat_ratio"] for e in eps[half:]), default=0.0)
        counts = EpisodeCounts.of(eps)
        ok = bool(
            not self.trips
            and rest_ratio < 1.0  # a robot held at rest is never detected
            and rest_last <= DRIFT_GROWTH * rest_first + DRIFT_ALLOWANCE  # and its estimate does not grow: no drift
            and self.free_threshold_ratio < 1.0  # in motion it stays below the detector's threshold
            and counts.every_contact_handled
        )
        return SoakSummary(
            **asdict(counts),
            minutes=self.s.minutes,
            seed=self.s.seed,
            cycles=self.cycles,
            target_cycles=total,
            simulated_s=round(self.cycles * CONTROL_DT, 3),
            wall_s=round(wall, 2),
            cycles_per_s=round(self.cycles / wall, 1) if wall > 0 else None,
            realtime_factor=round(self.cycles * CONTROL_DT / wall, 2) if wall > 0 else None,
            gentle_contacts_detected=sum(1 for e in gentle if e["detected"]),
            supervisor_trips=len(self.trips),
            trips=self.trips,
            overruns=self.overruns,
            cpu_overruns=self.cpu_overruns,
            largest_cycle_us=round(self.largest_cycle_s * 1e6, 1),
            largest_cycle_cpu_us=round(self.largest_cycle_cpu_s * 1e6, 1),
            eps_r=self.eps_r.tolist(),
            max_free_F_hat=np.round(self.free_F_hat, 4).tolist(),
            max_free_F_hat_ratio=round(ratio, 4),
            max_rest_F_hat=np.round(self.rest_F_hat, 4).tolist(),
            max_rest_F_hat_ratio=round(rest_ratio, 4),
            rest_F_hat_ratio_first_half=round(rest_first, 4),
            rest_F_hat_ratio_second_half=round(rest_last, 4),
            max_free_threshold_ratio=round(self.free_threshold_ratio, 4),
            rss_start_MB=round(rss_start, 1),
            rss_after_warmup_MB=round(rss_warm, 1),
            rss_end_MB=round(rss_end, 1),
            rss_growth_after_warmup_MB=round(rss_end - rss_warm, 1),
            settings=self.s.as_dict(),
            ok=ok,
        )


def soak(
    minutes: float = 10.0, seed: int = 0, out: str | Path | None = None, show: bool = True, **settings
) -> tuple[SoakSummary, list[dict]]:
    """Run a soak of ``minutes`` simulated minutes; writes ``out``/soak.json (summary and episodes).
    Returns (summary, the episodes' records)."""
    s = SoakSettings(minutes=minutes, seed=seed, **settings)
    runner = Soak(s)
    summary = with_progress(runner.run, "soak (simulated cycles)", int(round(minutes * 60.0 / CONTROL_DT)), show)
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        doc = {"summary": summary.as_dict(), "episodes": runner.episodes}
        (out / "soak.json").write_text(json.dumps(doc, indent=2, default=json_default) + "\n")
    return summary, runner.episodes
