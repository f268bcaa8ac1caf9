"""``parasafe estimators``: every estimator, with a fixed and with the adaptive threshold, on the same runs.

One comparison for the choice of the default: each estimator's thresholds are calibrated by the
study itself (``experiments.calibrate`` on random free motions with the default model error), then
judged on held-out free motions (noise floor, false alarms per simulated minute; the robot does not
react) and on the shipped collisions at 0.4 m/s (delay, force, release, and the braked bound of
``experiments.bounds`` for that delay). What it runs and writes (estimators.csv, runs.csv,
thresholds.json, estimators.md): docs/estimators.md, "Comparison".
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import asdict, dataclass, field, fields
from functools import partial
from pathlib import Path

import numpy as np

from ..config import json_default
from ..control.detection import ThresholdSettings, eps_r_series, exceeds
from ..control.estimators import EstimatorSettings, default_thresholds
from ..experiments.batch import parallel_map, write_csv
from ..experiments.bounds import contact_bounds
from ..experiments.build import build
from ..experiments.calibrate import MARGIN_DEFAULT, calibrate
from ..experiments.replay import recorded_measurements, replay_step_times
from ..experiments.scenario import Scenario, load_scenario
from ..model.params import read_params
from ..model.robot import Robot
from ..sim.settings import ParameterPerturbation
from ..sim.twin import CONTROL_DT
from .tables import table

ESTIMATOR_VARIANTS = {
    "momentum": EstimatorSettings(kind="momentum"),  # the paper's k_o = 20 1/s
    "momentum_200": EstimatorSettings(kind="momentum", gain=(200.0,) * 3),
    "kalman": EstimatorSettings(kind="kalman"),
    "fusion": EstimatorSettings(kind="fusion"),
}
PAPER_THRESHOLDS = ThresholdSettings()  # 10 N, 10 N, 1 Nm (Sec. IV-C)
COLLISIONS = (
    "platform_collision_0.4",
    "link1_collision_chain1_0.4",
    "link1_collision_chain2_0.4",
    "link1_collision_chain3_0.4",
    "link2_collision_chain1_0.4",
    "link2_collision_chain2_0.4",
    "link2_collision_chain3_0.4",
)
# the shipped free motions' paths, held out from the calibration (start, goal with phi in deg, speed)
SHIPPED_FREE = (
    ((0.0, -0.1, 0.0), (0.0, 0.15, 0.0), 0.05),
    ((0.0, -0.1, 0.0), (0.0, 0.15, 0.0), 0.25),
    ((0.0, -0.1, 0.0), (0.0, 0.15, 0.0), 0.42),
    ((-0.1, -0.1, 0.0), (0.1, 0.1, 0.0), 0.42),
)


@dataclass(frozen=True)
class StudySettings:
    calibration_motions: int = 60
    test_minutes: float = 3.0  # simulated minutes of held-out free motion per estimator
    seed: int = 0
    speed_range: tuple = (0.05, 1.5)  # m/s
    xy_limit: float = 0.2  # m, random starts and goals
    phi_limit_deg: float = 15.0
    min_path: float = 0.08  # m
    margin: float = MARGIN_DEFAULT  # thresholds sit this much above the worst free-motion estimate
    collisions: tuple = COLLISIONS
    variants: tuple = tuple(ESTIMATOR_VARIANTS)
    workers: int | None = 1
    cycle_time: bool = True  # time Controller.step per estimator (off in `parasafe reproduce`: bench's job)


@dataclass(frozen=True)
class Motion:
    start: tuple
    goal: tuple  # phi in rad
    speed: float
    seed: int  # model error, sensor noise


def random_motions(n: int, seed: int, s: StudySettings) -> list[Motion]:
    rng = np.random.default_rng(seed)
    out: list[Motion] = []
    while len(out) < n:
        a = rng.uniform(-s.xy_limit, s.xy_limit, 2)
        b = rng.uniform(-s.xy_limit, s.xy_limit, 2)
        if np.linalg.norm(b - a) < s.min_path:
            continue
        phi = np.deg2rad(rng.uniform(-s.phi_limit_deg, s.phi_limit_deg, 2))
        # log-uniform speeds: slow motions, where the joints linger in their stiction band, are as
        # frequent as fast ones (the soak's tasks are 0.05-0.42 m/s)
        speed = float(np.exp(rng.uniform(*np.log(s.speed_range))))
        out.append(Motion((*a, phi[0]), (*b, phi[1]), speed, int(rng.integers(1, 2**31))))
    return out


def shipped_motions() -> list[Motion]:
    return [Motion(a, (g[0], g[1], np.deg2rad(g[2])), v, 0) for a, g, v in SHIPPED_FREE]


def _estimator_keys(estimator: EstimatorSettings) -> dict:
    """The scenario's [controller.estimator] keys of ``estimator``."""
    return {"kind": estimator.kind, "gain": list(estimator.gain)}


def free_scenario(
    estimator: EstimatorSettings,
    motion: Motion,
    model_error: ParameterPerturbation | None = None,
    calibration: str | Path | None = None,
) -> Scenario:
    """A free motion without reaction as a scenario: the motion's path and seed (sensor noise and, by
    default, the model error's draw), this estimator, ``model_error`` (default: the default error)
    and a ``calibration`` file for the controller's model."""
    deg = lambda pose: [pose[0], pose[1], float(np.rad2deg(pose[2]))]  # noqa: E731 (files write phi in deg)
    error = {} if model_error is None else {f.name: getattr(model_error, f.name) for f in fields(model_error)}
    error = {k: v for k, v in error.items() if v is not None}  # an unset seed: the scenario's
    return load_scenario("free_motion_1.5").replace(
        seed=motion.seed,
        calibration=None if calibration is None else str(calibration),
        motion={"start": deg(motion.start), "goal": deg(motion.goal), "speed": motion.speed},
        controller={"estimator": _estimator_keys(estimator), "reaction": {"strategy": "none"}},
        twin={"perturbation": error} if error else {},
    )


def free_run(
    estimator: EstimatorSettings,
    motion: Motion,
    tail_s: float = 0.3,
    model_error: ParameterPerturbation | None = None,
    calibration: str | Path | None = None,
) -> dict:
    """One free motion without reaction (``free_scenario``), built and run as every scenario is; the
    log plus the commanded velocity and acceleration of every cycle (xd_d, xdd_d), which the
    thresholds follow."""
    setup = build(free_scenario(estimator, motion, model_error, calibration), warn=False)
    n = int(round((setup.task.duration + tail_s) / CONTROL_DT))
    xd_d, xdd_d = np.zeros((n, 3)), np.zeros((n, 3))

    def record(k, tw, cmd):
        _, xd_d[k], xdd_d[k] = setup.controller.planner.desired(tw.time - CONTROL_DT)

    res = setup.run(n * CONTROL_DT, on_step=record)
    log = res.log
    log["xd_d"], log["xdd_d"] = xd_d, xdd_d
    log["fault"] = np.array(res.metrics.fault or "")
    return log


def false_alarms(log: dict, th: ThresholdSettings) -> int:
    """Rising edges of Algorithm 1's test |F^_j| >= eps_r,j(t) in a contact-free log."""
    eps = eps_r_series(th, log["xd_d"], log["xdd_d"], CONTROL_DT)
    hit = np.array([exceeds(f, e) for f, e in zip(log["F_hat"], eps)])
    return int(np.count_nonzero(hit[1:] & ~hit[:-1]) + int(hit[0]))


def fixed(th: ThresholdSettings, F: np.ndarray, margin: float) -> ThresholdSettings:
    """The constant threshold with the same margin over the worst free-motion estimate."""
    return dataclasses.replace(
        th, floor=tuple(np.maximum(margin * np.abs(F).max(axis=0), 1e-6)), accel_gain=(0, 0, 0), velocity_gain=(0, 0, 0)
    )


def scenario_for(name: str, estimator: EstimatorSettings, th: ThresholdSettings):
    """A shipped scenario with this estimator and these thresholds, retraction from the measured state."""
    thresholds = {"floor": list(th.floor), "accel_gain": list(th.accel_gain), "velocity_gain": list(th.velocity_gain)}
    controller = {
        "estimator": _estimator_keys(estimator),
        "detection": {"thresholds": thresholds},
        "reaction": {"strategy": "retraction", "start_from": "actual"},
    }
    return load_scenario(name).replace(controller=controller)


def collision_run(name: str, estimator: EstimatorSettings, th: ThresholdSettings) -> dict:
    """A shipped collision with this estimator and threshold, retraction from the measured state; the
    metrics of the run and the physics bound at the first contact (``experiments.bounds.contact_bounds``,
    with the twin's true robot and the obstacle as built): the passive peak v sqrt(k m), and the peak
    when the motors brake with all the torque they have left from the detection on."""
    setup = build(scenario_for(name, estimator, th), warn=False)
    res = setup.run()
    m, ctl = res.metrics, setup.controller
    b = contact_bounds(setup.twin.robot, setup.obstacle, res.log, ctl.events.detection_s)
    return {
        "scenario": name,
        "detected": m.detected,
        "false_detection": m.false_detection,
        "detection_delay_ms": m.detection_delay_ms,
        "max_contact_force_N": m.max_contact_force_N,
        "reaction_to_release_ms": m.reaction_to_release_ms,
        "contact_point_speed_m_s": m.contact_point_speed_m_s,
        "fault": ctl.supervisor.reason,
        "passive_peak_N": b.passive_peak_N,
        "braked_peak_N": b.braked_peak_N,
        "brake_force_N": b.brake_force_N,
    }


def cycle_time_us(estimator: EstimatorSettings, name: str = "platform_collision_0.4", repeats: int = 3) -> float:
    """Median wall time (us) of ``Controller.step`` with this estimator, replayed on the measurements of
    a recorded collision run (as ``parasafe bench`` times the controller cycle); the median of
    ``repeats`` replays (this machine is shared)."""
    sc = scenario_for(name, estimator, default_thresholds(estimator.kind))
    meas = recorded_measurements(sc, warn=False)
    medians = [float(np.median(replay_step_times(sc, meas))) * 1e6 for _ in range(repeats)]
    return round(float(np.median(medians)), 1)


@dataclass
class Row:
    estimator: str
    threshold: str
    thresholds: ThresholdSettings
    free: dict = field(default_factory=dict)
    runs: list = field(default_factory=list)


def _free_stats(logs: list[dict], th: ThresholdSettings) -> dict:
    minutes = sum(len(lg["t"]) for lg in logs) * CONTROL_DT / 60.0
    alarms = sum(false_alarms(lg, th) for lg in logs)
    F = np.concatenate([lg["F_hat"] for lg in logs])
    return {
        "free_minutes": round(minutes, 2),
        "false_alarms": alarms,
        "false_alarms_per_min": round(alarms / minutes, 2),
        "F_hat_rms": np.sqrt((F**2).mean(axis=0)).round(3).tolist(),
        "F_hat_max": np.abs(F).max(axis=0).round(3).tolist(),
    }


@dataclass(frozen=True)
class EstimatorStudy:
    """What ``run_study`` found: a summary per estimator and threshold (estimators.csv), the
    thresholds fitted per estimator (thresholds.json) and every run behind them."""

    summary: list[EstimatorSummary]
    thresholds: dict[str, dict[str, dict]]  # estimator -> threshold label -> ThresholdSettings as a dict
    rows: list[Row]


def run_study(
    settings: StudySettings = StudySettings(), out: str | Path | None = None, show: bool = True
) -> EstimatorStudy:
    s = settings
    calib_motions = random_motions(s.calibration_motions, s.seed, s)
    n_test = max(1, int(round(s.test_minutes * 60.0 / 0.9)))  # ~0.9 s per random motion
    test_motions = shipped_motions() + random_motions(n_test, s.seed + 1000, s)
    rows: list[Row] = []
    fitted = {}
    robot = Robot(read_params())
    for name in s.variants:
        est = ESTIMATOR_VARIANTS[name]
        train = parallel_map(partial(free_run, est), calib_motions, f"{name}: calibration", s.workers, show=show)
        cal = calibrate(train, robot, est, margin=s.margin, corrections=False)
        F_train = np.concatenate([lg["F_hat"] for lg in train])
        test = parallel_map(partial(free_run, est), test_motions, f"{name}: free motions", s.workers, show=show)
        variants = {"fixed": fixed(cal.thresholds, F_train, s.margin), "adaptive": cal.thresholds}
        if name == "momentum":
            variants = {"paper": PAPER_THRESHOLDS, **variants}
        fitted[name] = {k: dataclasses.asdict(v) for k, v in variants.items()}
        cycle_us = cycle_time_us(est) if s.cycle_time else None
        for label, th in variants.items():
            row = Row(name, label, th, {**_free_stats(test, th), "cycle_us_median": cycle_us})
            collisions = partial(collision_run, estimator=est, th=th)
            row.runs = parallel_map(collisions, s.collisions, f"{name} {label}: collisions", s.workers, show=show)
            rows.append(row)
    summary = [_summary(r) for r in rows]
    if out is not None:
        write(out, summary, rows, fitted)
    return EstimatorStudy(summary, fitted, rows)


@dataclass(frozen=True)
class EstimatorSummary:
    """One estimator and threshold over the study's runs: a row of estimators.csv (its columns in this
    order) and of ``parasafe reproduce``'s summary.json."""

    estimator: str
    threshold: str  # "paper" | "fixed" | "adaptive"
    floor: list[float]  # N, N, Nm: the thresholds' floor, accel and velocity gains
    accel_gain: list[float]
    velocity_gain: list[float]
    collisions: int
    detected: int
    false_detections_in_collision_runs: int
    detection_delay_ms_median: float | None  # ms
    detection_delay_ms_max: float | None  # ms
    max_force_N_median: float  # N
    max_force_N_max: float  # N
    braked_peak_N_max: float | None  # N
    release_ms_median: float | None  # ms
    release_ms_max: float | None  # ms
    free_minutes: float  # simulated minutes of held-out free motion
    false_alarms: int
    false_alarms_per_min: float
    F_hat_rms: list[float]  # N, N, Nm
    F_hat_max: list[float]  # N, N, Nm
    cycle_us_median: float | None  # us, the controller cycle (None: not timed)


def _summary(r: Row) -> EstimatorSummary:
    runs = r.runs
    det = [x["detection_delay_ms"] for x in runs if x["detected"] and not x["false_detection"]]
    rel = [x["reaction_to_release_ms"] for x in runs if x["reaction_to_release_ms"] is not None]
    th = r.thresholds
    return EstimatorSummary(
        estimator=r.estimator,
        threshold=r.threshold,
        floor=list(th.floor),
        accel_gain=list(th.accel_gain),
        velocity_gain=list(th.velocity_gain),
        collisions=len(runs),
        detected=len(det),
        false_detections_in_collision_runs=sum(1 for x in runs if x["false_detection"]),
        detection_delay_ms_median=float(np.median(det)) if det else None,
        detection_delay_ms_max=float(max(det)) if det else None,
        max_force_N_median=float(np.median([x["max_contact_force_N"] for x in runs])),
        max_force_N_max=float(max(x["max_contact_force_N"] for x in runs)),
        braked_peak_N_max=max((x["braked_peak_N"] for x in runs if x["braked_peak_N"] is not None), default=None),
        release_ms_median=float(np.median(rel)) if rel else None,
        release_ms_max=float(max(rel)) if rel else None,
        **r.free,
    )


def write(out: str | Path, summary: list[EstimatorSummary], rows: list[Row], fitted: dict) -> Path:
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    flat = [{k: (json.dumps(v) if isinstance(v, list) else v) for k, v in asdict(row).items()} for row in summary]
    write_csv(out / "estimators.csv", flat)
    write_csv(
        out / "runs.csv", [{"estimator": r.estimator, "threshold": r.threshold, **x} for r in rows for x in r.runs]
    )
    (out / "thresholds.json").write_text(json.dumps(fitted, indent=2, default=json_default) + "\n")
    (out / "estimators.md").write_text(markdown_table(summary) + "\n")
    return out


def markdown_table(summary: list[EstimatorSummary], cycle: bool = True) -> str:
    """The comparison table; ``cycle``: with the column of the controller cycle's median time."""

    def f(v, d=1):
        return "-" if v is None else f"{v:.{d}f}"

    def floats(v):
        return ", ".join(f"{x:.2f}" for x in v)

    head = ["estimator", "threshold", "floor (N, N, Nm)", "detected", "delay median / max (ms)"]
    head += ["max force median / max (N)", "braked bound max (N)", "release median / max (ms)"]
    head += ["F^ RMS free (N, N, Nm)", "false alarms / min"] + (["cycle median (us)"] if cycle else [])
    body = [
        [
            r.estimator,
            r.threshold,
            floats(r.floor),
            f"{r.detected}/{r.collisions}",
            f"{f(r.detection_delay_ms_median, 0)} / {f(r.detection_delay_ms_max, 0)}",
            f"{f(r.max_force_N_median)} / {f(r.max_force_N_max)}",
            f(r.braked_peak_N_max),
            f"{f(r.release_ms_median, 0)} / {f(r.release_ms_max, 0)}",
            floats(r.F_hat_rms),
            f"{r.false_alarms_per_min:.2f}",
        ]
        + ([f(r.cycle_us_median, 0)] if cycle else [])
        for r in summary
    ]
    return "\n".join(table(head, body))
