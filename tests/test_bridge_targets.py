"""The compiled controller across the bridge at wall-clock time against its lock-step run: shipped
contact scenarios detected and released within 2 ms of the lock-step run with the largest force
within 10 %, measurement loss bridged without a false detection, and ``parasafe soak --bridge``.

A wall-clock run on a shared machine can miss deadlines. Where that makes the twin's drives brake
(3 cycles without a command) or the controller trip on stale measurements (4 cycles without one),
the run no longer is the scenario the lock-step run ran. Such a run is inconclusive if it came
before the release and is run again (conclusive_run); after ATTEMPTS inconclusive runs the test
fails and its message carries each run's deadline statistics, so such a failure says it was the
machine and how much. make test runs these tests alone, after the rest of the suite."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from parasafe.cli import app
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario
from parasafe.studies.bridge_soak import DETECTION_TOLERANCE_S, FORCE_TOLERANCE

# make test runs wall-clock tests alone, after the rest; under xdist, one worker runs them all
# (tests/test_bridge_processes.py: two at once put four real-time threads on the two cores)
pytestmark = [pytest.mark.slow, pytest.mark.wall_clock, pytest.mark.xdist_group("wall_clock")]


ATTEMPTS = 3  # wall-clock runs of the loss test before it calls the machine too loaded to tell


def run_cli_bridged(name: str, out: Path, *faults: str) -> tuple[dict, dict]:
    args = ["run", name, "--bridge", "--out", str(out)] + [a for f in faults for a in ("--fault", f)]
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    return json.loads((out / "metrics.json").read_text()), json.loads((out / "bridge.json").read_text())


def deadline_trouble(b: dict, lost_runs_trip: bool = False, after_s: float | None = None) -> str | None:
    """What kept a bridged run from being the scenario's run (a brake or a controller fault), with
    the deadline statistics; None if neither happened. ``lost_runs_trip``: a stale trip on the
    fourth cycle of a run of lost measurements is the supervisor's rule, not trouble (the caller
    says so only for a run with nothing to show, a free motion). ``after_s``: what happens after
    this robot time (s) does not count (the run has shown what it is for); before it any trip is
    trouble. A loaded machine's late
    packets count as lost too: a stale trip 1 ms into a collision, before its detection, is the
    machine's, and the run is tried again."""
    lost = {e["cycle"] for e in b["controller_events"] if e["event"] == "measurements_lost"}
    excused = lost_runs_trip
    stale = [
        e
        for e in b["controller_events"]
        if e["event"] == "fault"
        and not (excused and e["fault"] == "stale_measurement" and e["cycle"] - 3 in lost)
        and (after_s is None or e["t"] <= after_s)
    ]
    brakes = [e for e in b["watchdog_events"] if after_s is None or e["t"] <= after_s]
    if not brakes and not stale:
        return None
    return (
        f"the machine missed deadlines: watchdog {b['watchdog_events']}, controller faults {stale}; "
        f"missed {b['missed_deadlines']} of {b['cycles']} (longest run {b['max_consecutive_missed']}), "
        f"jitter {b['jitter_us']} us, compute {b['compute_us']} us, twin jitter {b['twin']['jitter_us']} us, "
        f"packets late {b['packets']['late']}"
    )


def late_commands(out: Path) -> list[float]:
    """Robot times (s) of the cycles the twin integrated without that cycle's command (it held
    the previous torque: the command was late or lost)."""
    log = np.load(out / "log.npz")
    return [round(float(t), 3) for t in log["t"][log["command_ack"] != log["seq"]]]


def conclusive_run(name: str, tmp_path: Path, *faults: str) -> tuple[dict, dict, Path]:
    """A bridged run of ``name`` that is the scenario's run up to its release: a brake or a
    controller fault after the release leaves what the tests check intact (the run has shown
    detection, reaction and release); one before it (or in a run without a release) makes the run
    inconclusive. Run again, at most ATTEMPTS times; fail with every attempt's deadline
    statistics if none was conclusive."""
    troubles = []
    for attempt in range(ATTEMPTS):
        out = tmp_path / f"run{attempt}"
        m, b = run_cli_bridged(name, out, *faults)
        after = m["release_s"] if m["released"] else None
        # a contact run not released has shown nothing yet: any trip before its release is trouble
        free = load_scenario(name).obstacle is None
        trouble = deadline_trouble(b, lost_runs_trip=bool(faults) and free, after_s=after)
        if trouble is None:
            return m, b, out
        troubles.append(trouble)
    pytest.fail(f"no conclusive run in {ATTEMPTS}: " + " | ".join(troubles))


# A collision (retraction) and a clamping (elbow opening, classified at p_clamping 0.95). Not
# clamping_chain1_0.4: its classifier says 0.48 against the 0.5 decision, so one command applied a
# cycle late, even before the contact, changes the reaction and moves the release by ~50 ms (the
# same late command in lock-step does the same: docs/protocol.md, "Bridged against lock-step").
@pytest.mark.parametrize("name", ["platform_collision_0.25", "clamping_chain3_0.4"])
def test_a_bridged_contact_matches_its_lockstep_run(name, tmp_path):
    ref = build(load_scenario(name), warn=False).run().metrics.to_json()  # as metrics.json has it
    assert ref["detected"] and ref["released"] and not ref["false_detection"]  # the reference is a contact
    m, b, out = conclusive_run(name, tmp_path)
    late = f"commands late or lost at {late_commands(out)} s; missed deadlines {b['missed_deadlines']}"
    assert m["controller"] == "the compiled cycle (src/core/controller.cpp)", m
    assert m["detected"] and not m["false_detection"] and m["released"], (m, late)
    assert m["fault_s"] is None or m["fault_s"] > m["release_s"], (m, late)
    assert abs(m["detection_s"] - ref["detection_s"]) <= DETECTION_TOLERANCE_S + 1e-9, (m["detection_s"], ref, late)
    assert abs(m["release_s"] - ref["release_s"]) <= DETECTION_TOLERANCE_S + 1e-9, (m["release_s"], ref, late)
    f, f_ref = m["max_contact_force_N"], ref["max_contact_force_N"]
    assert abs(f - f_ref) <= FORCE_TOLERANCE * f_ref, (f, f_ref, late)
    assert m["reaction"] == ref["reaction"], late


@pytest.mark.parametrize("name", ["free_motion_0.25", "platform_collision_0.25"])
def test_ten_percent_measurement_loss_neither_detects_falsely_nor_misses(name, tmp_path):
    """10 % of the measurements lost (seeded): each a stale cycle the controller bridges with its
    last command. A free motion is never detected, a collision is detected and released. (Commands
    lost at 10 % make the drives' 3-cycle watchdog brake about once a second, 0.1^3 per cycle: by
    design, not a loss the controller can bridge; tests/test_bridge_processes.py covers the brake.)"""
    # A lost measurement's stale cycle sends its command after the loop's read timeout, so on a
    # loaded machine three lost in a row can reach the drives late and brake them. The seeded loss
    # drops 4 in a row at 1.077-1.080 s: the supervisor's stale rule trips there (safe torque off),
    # after this collision's release.
    m, b, _ = conclusive_run(name, tmp_path, "loss:measurements=10%")
    lost = b["packets"]["measurements"]["lost"]
    assert 100 <= lost <= 300, b["packets"]  # binomial(2000, 0.1): 200 +- 7 sigma
    assert not m["false_detection"], m
    if name.startswith("free_motion"):
        assert not m["detected"] and m["contact_start_s"] is None, m
    else:
        assert m["detected"] and m["released"], m
        assert m["fault_s"] is None or m["fault_s"] > m["release_s"], m


def test_soak_over_the_bridge_writes_its_report(tmp_path):
    """Seed 1's first episodes: a link contact, a free motion, a platform contact (6 s of sessions)."""
    out = tmp_path / "soak"
    res = CliRunner().invoke(app, ["soak", "--bridge", "--minutes", "0.1", "--seed", "1", "--out", str(out)])
    report = json.loads((out / "soak.json").read_text())
    bridge = json.loads((out / "bridge.json").read_text())
    s, episodes = report["summary"], report["episodes"]
    # the verdict of the exit status is the report's
    assert res.exit_code == (0 if s["ok"] and s["matches_lockstep"] else 1), res.output
    assert s["bridge"] is True and s["session_s"] >= 6.0 and len(episodes) == s["episodes"] >= 3
    assert sum(e["duration_s"] for e in episodes) == pytest.approx(s["session_s"], abs=1e-2)
    assert s["contacts_placed"] >= 2 and s["contact_free_episodes"] >= 1
    for e in episodes:
        assert {"detection_ms", "release_ms", "max_force_relative", "detection_ok"} <= set(e["differences"])
        assert {"detected", "released", "max_contact_force_N", "false_detection"} <= set(e["lockstep"])
        assert e["deadlines"]["cycles"] > 0.9 * e["duration_s"] * 1e3
    assert s["contacts_detected"] == sum(1 for e in episodes if e["detectable"] and e["detected"])
    # bridge.json: every episode's controller cycles, and their deadline statistics
    assert bridge["episodes"] == len(episodes) and len(bridge["per_episode"]) == len(episodes)
    assert bridge["cycles"] == sum(e["deadlines"]["cycles"] for e in episodes)
    assert bridge["missed_deadlines"] == sum(e["deadlines"]["missed"] for e in episodes)
    j = bridge["jitter_us"]
    assert 0 <= j["median"] <= j["p99"] <= j["p99.9"] <= j["max"]


def test_soak_takes_faults_only_over_the_bridge():
    res = CliRunner().invoke(app, ["soak", "--minutes", "0.01", "--fault", "loss=10%"])
    assert res.exit_code == 2 and res.output.strip() == "error: --fault: only with --bridge", res.output
