"""``parasafe soak --bridge``: the soak's contact episodes across the bridge (docs/protocol.md, "The soak
over the bridge": why one bridged run per episode), each beside its lock-step twin.

The episodes are drawn with the lock-step soak's settings and seeded generator (``Soak.random_task``,
``Soak.place``), each task from where the previous one was planned to end (the lock-step soak starts
from where the robot measured itself, so the two soaks of one seed draw different episodes). Each
becomes a scenario file (the obstacle at its explicit position, the soak's seed: one model error for
the whole soak) and runs across the bridge (``experiments.bridged.run_bridged``: twin server and
compiled controller as two processes at wall-clock time) and in lock-step (``build(scenario).run()``,
the reference). Every episode starts from rest with a fresh observer; ``minutes`` counts the
wall-clock sessions (the episodes' durations), not the start-ups or the lock-step runs.

Written: soak.json (the summary and every episode, the lock-step soak's keys where they mean the
same) and bridge.json (the deadline statistics over all the episodes' controller cycles, each
episode's ``bridge.merge.bridge_summary``).
"""

from __future__ import annotations

import json
import shutil
import tempfile
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..bridge.control import read_records
from ..bridge.faults import BridgeFaults
from ..bridge.merge import percentiles
from ..config import json_default
from ..errors import InputError, ParasafeError
from ..experiments.bridged import run_bridged
from ..experiments.build import Setup, build
from ..experiments.metrics import RunMetrics
from .soak import (
    EpisodeCounts,
    Soak,
    SoakSettings,
    floor_share,
    ideal_estimate,
    task_record,
    threshold_floor,
    with_progress,
)

DETECTION_TOLERANCE_S = 2e-3  # bridged vs lock-step detection and release times
FORCE_TOLERANCE = 0.10  # bridged vs lock-step largest contact force, relative
MISSED_FRACTION_TARGET = 1e-3  # missed deadlines over all controller cycles
MISSED_RUN_TARGET = 2  # longest run of missed deadlines ("never 3 in a row")
JITTER_P99_TARGET_US = 100.0  # cycle start jitter, p99


@dataclass(frozen=True)
class BridgeSoakSettings:
    soak: SoakSettings = field(default_factory=SoakSettings)  # minutes: wall-clock sessions (module docstring)
    hold_s: float = 0.6  # s after the task's tail: the robot holds (the lock-step soak's extension, fixed)
    faults: BridgeFaults = field(default_factory=BridgeFaults)

    def __post_init__(self) -> None:
        if not (np.isfinite(self.hold_s) and self.hold_s >= 0):
            raise InputError(f"hold_s must be >= 0 s, got {self.hold_s!r}")


def _toml(v) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return repr(float(v))  # exact: the bridged and the lock-step run read the same numbers


def scenario_toml(raw: dict) -> str:
    """A scenario's file form (nested dicts as TOML tables)."""
    lines: list[str] = []

    def table(d: dict, prefix: str) -> None:
        for k, v in d.items():
            if not isinstance(v, dict):
                lines.append(f"{k} = {_toml(v)}")
        for k, v in d.items():
            if isinstance(v, dict):
                lines.append(f"\n[{prefix}{k}]")
                table(v, f"{prefix}{k}.")

    table(raw, "")
    return "\n".join(lines) + "\n"


def _outcome(m: RunMetrics, log: dict, estimator, eps_r: np.ndarray, detectable_margin: float) -> dict:
    """An episode's figures from a run's metrics and log (as the lock-step soak's episode)."""
    touched = m.contact_start_s is not None
    visible = floor_share(ideal_estimate(log["F_true"], estimator), eps_r)
    return {
        "touched": touched,
        "visible_ratio": round(visible, 3),
        "detectable": touched and visible >= detectable_margin,
        "detected": m.detected,
        "false_detection": m.false_detection,
        "contact_start_s": m.contact_start_s,
        "detection_s": m.detection_s,
        "detection_delay_ms": m.detection_delay_ms,
        "reaction": m.reaction,
        "release_s": m.release_s,
        "released": bool(m.released) if touched else None,
        "reaction_to_release_ms": m.reaction_to_release_ms,
        "max_contact_force_N": m.max_contact_force_N,
        "zero_g": m.zero_g_triggered,
        "fault": m.fault,
        "rest_probes": m.rest_probes,
        "rest_probes_free": m.rest_probes_free,
    }


def differences(bridged: dict, lockstep: dict) -> dict:
    """Bridged minus lock-step: detection and release times (ms), the largest force (relative), and
    whether each is within its target; a time one run has and the other not is a mismatch."""

    def dt_ms(key: str) -> float | None:
        a, b = bridged[key], lockstep[key]
        return None if a is None or b is None else round((a - b) * 1e3, 3)

    def same_time(key: str) -> bool:
        a, b = bridged[key], lockstep[key]
        if a is None or b is None:
            return a is None and b is None
        return abs(a - b) <= DETECTION_TOLERANCE_S + 1e-9

    fb, fl = bridged["max_contact_force_N"], lockstep["max_contact_force_N"]
    rel = None if not fl else round((fb - fl) / fl, 4)
    force_ok = abs(fb - fl) <= FORCE_TOLERANCE * max(fl, 1e-9) if fl else fb == fl
    return {
        "detection_ms": dt_ms("detection_s"),
        "release_ms": dt_ms("release_s"),
        "max_force_relative": rel,
        "detection_ok": same_time("detection_s"),
        "release_ok": same_time("release_s"),
        "force_ok": bool(force_ok),
    }


@dataclass(frozen=True)
class LockstepCounts:
    """The same episodes in lock-step: what the bridged counts are set against."""

    false_detections: int
    contacts_detectable: int
    contacts_detected: int
    contacts_released: int
    supervisor_trips: int

    @classmethod
    def of(cls, ls: list[dict]) -> LockstepCounts:
        """From the episodes' lock-step figures (``_outcome``)."""
        return cls(
            false_detections=sum(1 for x in ls if x["false_detection"]),
            contacts_detectable=sum(1 for x in ls if x["detectable"]),
            contacts_detected=sum(1 for x in ls if x["detectable"] and x["detected"]),
            contacts_released=sum(1 for x in ls if x["detectable"] and x["released"]),
            supervisor_trips=sum(1 for x in ls if x["fault"] is not None),
        )


@dataclass(frozen=True)
class Differences:
    """Bridged minus lock-step over the episodes (``differences`` of each): the largest, and the
    episodes beyond the targets."""

    max_detection_ms: float | None  # ms
    max_release_ms: float | None  # ms
    max_force_relative: float | None
    detection_mismatches: int
    release_mismatches: int
    force_mismatches: int
    mismatched_episodes: list[int]

    @classmethod
    def of(cls, eps: list[dict]) -> Differences:
        """From the episodes' records (their ``differences``)."""
        diffs = [e["differences"] for e in eps]

        def largest(key: str) -> float | None:
            return max((abs(d[key]) for d in diffs if d[key] is not None), default=None)

        oks = ("detection_ok", "release_ok", "force_ok")
        return cls(
            max_detection_ms=largest("detection_ms"),
            max_release_ms=largest("release_ms"),
            max_force_relative=largest("max_force_relative"),
            detection_mismatches=sum(1 for d in diffs if not d["detection_ok"]),
            release_mismatches=sum(1 for d in diffs if not d["release_ok"]),
            force_mismatches=sum(1 for d in diffs if not d["force_ok"]),
            mismatched_episodes=[e["episode"] for e in eps if not all(e["differences"][k] for k in oks)],
        )


@dataclass(frozen=True)
class BridgeSoakSummary(EpisodeCounts):
    """``parasafe soak --bridge``'s verdicts and figures: soak.json's ``summary`` (module docstring)."""

    bridge: bool  # always True: tells this summary from the lock-step soak's in soak.json
    minutes: float
    seed: int
    session_s: float  # s, the wall-clock sessions
    wall_s: float  # s
    draws_refused: list[str]
    supervisor_trips: int
    trips: list[dict]  # episode, reason of each
    lockstep: LockstepCounts
    differences: Differences
    deadlines: dict  # bridge.json's cycles, missed deadlines (fraction, longest run), jitter and compute percentiles
    watchdog_events: int
    settings: dict
    ok: bool  # no trip, every contact handled (EpisodeCounts.every_contact_handled)
    matches_lockstep: bool  # every episode within the targets of its lock-step run
    deadlines_ok: bool  # the deadline targets (MISSED_FRACTION_TARGET, MISSED_RUN_TARGET, JITTER_P99_TARGET_US)


class BridgeSoak:
    """State of one soak over the bridge; ``run()`` returns (summary, bridge statistics)."""

    def __init__(self, settings: BridgeSoakSettings = BridgeSoakSettings(), work: Path | None = None):
        self.s = settings
        # the lock-step soak's draws without its run: its twin (parked obstacles) places the contacts,
        # each task planned from rest at t = 0 (a scenario's clock) where the previous one ends
        self.soak = Soak(settings.soak)
        self.start = np.zeros(3)
        self.episodes: list[dict] = []
        self.bridges: list[dict] = []
        self.work = Path(work) if work is not None else Path(tempfile.mkdtemp(prefix="parasafe-soak-bridge-"))
        self.own_work = work is None
        self.jitter_ns: list[np.ndarray] = []
        self.compute_ns: list[np.ndarray] = []
        self.session_s = 0.0
        self.rejected: list[str] = []  # draws the scenario checks refused (drawn again)

    def _draw(self, k: int, path: Path) -> tuple[dict, dict, Setup]:
        """Episode ``k`` written to ``path`` and built: (scenario file form, draw, setup), drawn again
        while the scenario checks refuse it (at most 100 times)."""
        soak, s = self.soak, self.s.soak
        for _ in range(100):
            goal, speed, task = soak.random_task(self.start)
            placed = soak.place(task) if soak.rng.random() < s.contact_probability else None
            raw = {key: value for key, value in soak.scenario.raw.items() if key not in ("name", "obstacle")}
            raw["duration"] = float(task.duration + s.tail_s + self.s.hold_s)
            raw["motion"] = {**raw.get("motion", {}), "start": list(self.start), "goal": list(goal), "speed": speed}
            if placed is not None:
                raw["obstacle"] = {**soak.scenario.raw["obstacle"], "position": list(placed["position"])}
            path.write_text(scenario_toml(raw))
            try:
                setup = build(path, warn=False)
            except ParasafeError as exc:  # a placement the scenario checks refuse (e.g. touching at the start)
                self.rejected.append(str(exc).replace(str(path), f"episode {k}"))
                continue
            draw = {"start": self.start, "goal": goal, "speed": speed, "placed": placed}
            self.start = goal  # the next task starts where this one was planned to end
            return raw, draw, setup
        raise InputError(f"episode {k}: 100 draws in a row refused by the scenario checks: {self.rejected[-1]}")

    def episode(self, k: int) -> dict:
        s = self.s.soak
        path = self.work / f"soak_bridge_{s.seed}_{k:04d}.toml"
        raw, draw, setup = self._draw(k, path)
        eps_r = threshold_floor(setup.controller.settings)
        estimator = setup.controller.estimator
        ref = setup.run()  # the lock-step twin of the episode
        run_dir = self.work / f"episode_{k:04d}"
        try:
            res, bridge = run_bridged(path, run_dir, self.s.faults, keep_parts=True)
            records = read_records(run_dir / "control")
        finally:
            shutil.rmtree(run_dir, ignore_errors=True)
        fresh = records[records["fresh"] == 1]
        self.jitter_ns.append(fresh["jitter_ns"])
        self.compute_ns.append(fresh["compute_ns"])
        self.session_s += float(raw["duration"])
        bridged = _outcome(res.metrics, res.log, estimator, eps_r, s.detectable_margin)
        lockstep = _outcome(ref.metrics, ref.log, estimator, eps_r, s.detectable_margin)
        stale = [e for e in bridge["controller_events"] if e["event"] == "fault"]
        self.bridges.append({"episode": k, **{key: v for key, v in bridge.items() if key != "controller_events"}})
        return {
            **task_record(k, draw["start"], draw["goal"], draw["speed"], float(raw["duration"]), draw["placed"]),
            **bridged,
            "lockstep": lockstep,
            "differences": differences(bridged, lockstep),
            "deadlines": {
                "cycles": bridge["cycles"],
                "missed": bridge["missed_deadlines"],
                "max_consecutive_missed": bridge["max_consecutive_missed"],
                "jitter_p99_us": (bridge["jitter_us"] or {}).get("p99"),
                "watchdog_events": bridge["watchdog_events"],
                # cycles the twin integrated without that cycle's command (late or lost): where a
                # bridged run can part from its lock-step run (docs/protocol.md, "Bridged against lock-step")
                "late_commands_s": [round(float(t), 3) for t in res.log["t"][res.log["command_ack"] != res.log["seq"]]],
                "controller_faults": [{"t": e["t"], "fault": e["fault"]} for e in stale],
            },
        }

    def run(self, progress: Callable[[float, float], object] | None = None) -> tuple[BridgeSoakSummary, dict]:
        total = self.s.soak.minutes * 60.0
        wall0 = time.perf_counter()
        k = 0
        try:
            while self.session_s < total - 1e-9:
                self.episodes.append(self.episode(k))
                k += 1
                if progress is not None:
                    progress(min(self.session_s, total), total)
        finally:
            if self.own_work:
                shutil.rmtree(self.work, ignore_errors=True)
        wall = time.perf_counter() - wall0
        bridge = self.bridge_statistics()
        return self.summary(wall, bridge), bridge

    def bridge_statistics(self) -> dict:
        """bridge.json: the deadline statistics over every episode's fresh controller cycles
        (percentiles of the recorded per-cycle values, exact rather than the loop's histogram
        bins), the packets summed, the watchdog events and controller faults with their episode,
        and each episode's own ``bridge_summary``."""
        b = self.bridges
        cycles = sum(int(x["cycles"] or 0) for x in b)
        missed = sum(int(x["missed_deadlines"] or 0) for x in b)
        jitter = np.concatenate(self.jitter_ns) * 1e-3 if self.jitter_ns else np.zeros(0)
        compute = np.concatenate(self.compute_ns) * 1e-3 if self.compute_ns else np.zeros(0)
        kinds = ("lost", "late", "duplicated", "corrupt", "reordered")
        packets = {key: sum(int(x["packets"][key] or 0) for x in b) for key in kinds}
        return {
            "episodes": len(b),
            "session_s": round(self.session_s, 3),
            "cycles": cycles,
            "missed_deadlines": missed,
            "missed_deadlines_fraction": missed / cycles if cycles else None,
            "max_consecutive_missed": max((int(x["max_consecutive_missed"] or 0) for x in b), default=None),
            "deadline_us": b[0]["deadline_us"] if b else None,
            "jitter_us": percentiles(jitter),
            "compute_us": percentiles(compute),
            "packets": packets,
            "watchdog_events": [{"episode": x["episode"], **e} for x in b for e in x["watchdog_events"]],
            "controller_faults": [
                {"episode": e["episode"], **f} for e in self.episodes for f in e["deadlines"]["controller_faults"]
            ],
            "faults_injected": self.s.faults.as_dict(),
            "per_episode": b,
        }

    def summary(self, wall: float, bridge: dict) -> BridgeSoakSummary:
        eps = self.episodes
        trips = [{"episode": e["episode"], "reason": e["fault"]} for e in eps if e["fault"] is not None]
        counts = EpisodeCounts.of(eps)
        differences = Differences.of(eps)
        keys = (
            "cycles",
            "missed_deadlines",
            "missed_deadlines_fraction",
            "max_consecutive_missed",
            "jitter_us",
            "compute_us",
        )
        deadlines: dict[str, Any] = {key: bridge[key] for key in keys}
        p99 = deadlines["jitter_us"]["p99"]
        return BridgeSoakSummary(
            **asdict(counts),
            bridge=True,
            minutes=self.s.soak.minutes,
            seed=self.s.soak.seed,
            session_s=round(self.session_s, 3),
            wall_s=round(wall, 2),
            draws_refused=self.rejected,
            supervisor_trips=len(trips),
            trips=trips,
            lockstep=LockstepCounts.of([e["lockstep"] for e in eps]),
            differences=differences,
            deadlines=deadlines,
            watchdog_events=len(bridge["watchdog_events"]),
            settings={**self.s.soak.as_dict(), "hold_s": self.s.hold_s, "faults": self.s.faults.as_dict()},
            ok=not trips and counts.every_contact_handled,
            matches_lockstep=not differences.mismatched_episodes,
            deadlines_ok=bool(
                deadlines["cycles"]
                and deadlines["missed_deadlines_fraction"] <= MISSED_FRACTION_TARGET
                and deadlines["max_consecutive_missed"] <= MISSED_RUN_TARGET
                and p99 is not None
                and p99 <= JITTER_P99_TARGET_US
            ),
        )


def bridge_soak(
    minutes: float = 10.0,
    seed: int = 0,
    out: str | Path | None = None,
    show: bool = True,
    faults: BridgeFaults = BridgeFaults(),
    **settings,
) -> tuple[BridgeSoakSummary, dict, list[dict]]:
    """Run a soak of ``minutes`` wall-clock minutes of bridged sessions; writes ``out``/soak.json
    (summary and episodes) and ``out``/bridge.json. Returns (summary, bridge statistics, the
    episodes' records)."""
    s = BridgeSoakSettings(soak=SoakSettings(minutes=minutes, seed=seed, **settings), faults=faults)
    runner = BridgeSoak(s)
    summary, bridge = with_progress(
        runner.run, "soak over the bridge (session s)", round(minutes * 60.0, 1), show, lambda done: round(done, 1)
    )
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "soak.json").write_text(
            json.dumps({"summary": summary.as_dict(), "episodes": runner.episodes}, indent=2, default=json_default)
            + "\n"
        )
        (out / "bridge.json").write_text(json.dumps(bridge, indent=2, default=json_default) + "\n")
    return summary, bridge, runner.episodes
