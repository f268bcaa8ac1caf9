"""The bridge as two processes at wall-clock time (``parasafe run --bridge``): the run directory,
the lock-step equivalence, and each injected fault on a short scenario (0.6 s), with the C++
stand-in cycle (``--stand-in``): the loop, the link and the watchdogs on their own, whose
deadlines a Python cycle does not hold on a loaded machine (tests/test_bridge_controller.py)."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

from parasafe.bridge.control import stand_in_cycle
from parasafe.bridge.faults import parse_faults
from parasafe.bridge.lockstep import run_lockstep
from parasafe.bridge.settings import DriveSettings, PdSettings
from parasafe.cli import app
from parasafe.experiments.bridged import run_bridged
from parasafe.experiments.build import build, robot_models
from parasafe.experiments.scenario import load_scenario
from parasafe.model.robot import Robot

# make test runs the wall-clock tests alone, after the rest; under xdist they share one worker: two
# bridged runs at once put four real-time threads on the two cores, and a stall of a few ms trips
# the stale rule
pytestmark = [pytest.mark.slow, pytest.mark.wall_clock, pytest.mark.xdist_group("wall_clock")]

SCENARIO = """description = "bridge test: a short free motion"
duration = 0.6
seed = 3

[motion]
start = [0.0, -0.1, 0.0]
goal = [0.0, 0.0, 0.0]
speed = 0.25
"""
ATTEMPTS = 3  # runs of a wall-clock test before it calls the machine too loaded to tell
BRIDGE_KEYS = {"cycles", "missed_deadlines", "missed_deadlines_fraction", "max_consecutive_missed", "jitter_us",
               "compute_us", "packets", "watchdog_events"}  # fmt: skip


@pytest.fixture(scope="module")
def scenario_file(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("bridge") / "bridge_free_motion.toml"
    path.write_text(SCENARIO)
    return path


def bridged(scenario_file: Path, out: Path, *faults: str):
    res, b = run_bridged(scenario_file, out, parse_faults(faults), keep_parts=True, stand_in=True)
    records = np.fromfile(out / "control" / "records.bin", dtype=_record_dtype())
    return res.log, b, records


def _record_dtype():
    from parasafe.bridge.control import RECORD_DTYPE

    return RECORD_DTYPE


def applied_rows(log: dict) -> np.ndarray:
    """Rows whose torque came from a controller command (not the brake, not before the first)."""
    return np.nonzero((log["command_seq"] > 0) & ~log["braking"])[0]


def test_a_bridged_run_writes_the_run_directory_and_rejects_corrupt_packets(scenario_file, tmp_path):
    """5 % of the packets of each direction get a bit flipped: every one is rejected and counted
    by its receiver, and every torque the twin applied is, bit for bit, one the controller sent.
    A run whose drives braked before 500 cycles (three commands in a row missing: corrupt ones and
    late ones of a stall of this shared machine) shows too few applied torques to tell, and is run
    again, at most ATTEMPTS times."""
    stalls = []
    for attempt in range(ATTEMPTS):
        out = tmp_path / f"run{attempt}"
        log, b, records = bridged(scenario_file, out, "corrupt=5%")
        brakes = [e for e in b["watchdog_events"] if e["event"] == "brake"]
        if not brakes or brakes[0]["cycle"] > 500:
            break
        stalls.append({**brakes[0], "missed_deadlines": b["missed_deadlines"], "late": b["packets"]["late"]})
    else:
        pytest.fail(f"the drives braked before 500 cycles in all {ATTEMPTS} runs (stalls): {stalls}")
    for f in ("metrics.json", "log.npz", "contact.png", "bridge.json"):
        assert (out / f).is_file(), f
    assert BRIDGE_KEYS <= set(b)
    for key in ("jitter_us", "compute_us"):
        assert set(b[key]) == {"median", "p99", "p99.9", "max"}
        assert 0 <= b[key]["median"] <= b[key]["p99"] <= b[key]["p99.9"] <= b[key]["max"]
    assert {"lost", "late", "duplicated", "corrupt"} <= set(b["packets"])
    twin = json.loads((out / "twin" / "twin.json").read_text())
    injected_m, injected_c = twin["measurements_injected"]["corrupted"], twin["commands_injected"]["corrupted"]
    assert injected_m > 5 and injected_c > 5  # about 30 each of 600
    assert b["packets"]["measurements"]["corrupt"] == injected_m
    assert b["packets"]["commands"]["corrupt"] == injected_c
    assert b["packets"]["corrupt"] == injected_m + injected_c
    # the controller numbers its commands 1, 2, ... one per cycle: command s is record s - 1
    rows = applied_rows(log)
    assert len(rows) > 500
    sent = records["tau"][log["command_seq"][rows] - 1]
    np.testing.assert_array_equal(log["tau_cmd"][rows], sent)
    assert np.all(records["cycle"] == np.arange(len(records)))
    metrics = json.loads((out / "metrics.json").read_text())
    # a corrupt sample is a missing one: the cycle trips only by the stale rule, on the fourth cycle
    # of a run of missing samples (5 % corrupt alone: ~0.4 % of such runs; a stall of this shared
    # machine of a few ms is one too), and then latches torque off
    events = b["controller_events"]
    faults = [e for e in events if e["event"] == "fault"]
    lost = {e["cycle"] for e in events if e["event"] == "measurements_lost"}
    assert all(f["fault"] == "stale_measurement" and f["cycle"] - 3 in lost for f in faults), (faults, lost)
    assert metrics["bridge"] is True and metrics["fault"] == (faults[0]["fault"] if faults else None)
    trip = faults[0]["cycle"] if faults else len(records)
    assert len(log["t"]) == 600 and np.all(records["mode"][:trip] == 0) and np.all(records["mode"][trip:] == 5)


def test_the_twin_brakes_three_cycles_after_the_controller_dies(scenario_file, tmp_path):
    """The controller is killed (SIGKILL) at 0.3 s: the third cycle without a command engages the
    drives' brake, tau = clip(-D qd_a) on the drives' own velocity, held to the end of the run.
    Before the first irregular cycle (a command late or missing) the bridged run equals the
    lock-step run of the same cycle bit for bit."""
    log, b, records = bridged(scenario_file, tmp_path / "run", "kill-controller=0.3")
    assert b["controller"] is None  # killed before it could write control.json
    assert 0.3 <= records["t"][-1] < 0.45  # it died where it was told to
    (brake,) = b["watchdog_events"]
    assert brake["event"] == "brake" and brake["missing_cycles"] == 3
    seq = log["command_seq"]
    last = int(np.nonzero(np.diff(seq) > 0)[0][-1] + 1)  # the last row (cycle) whose command was new
    # cycles last + 1, + 2 and + 3 had none: the third brakes, from its own sample on
    assert brake["cycle"] == last + 3
    braking = np.nonzero(log["braking"])[0]
    assert braking[0] == brake["cycle"] and braking[-1] == len(log["t"]) - 1  # held to the end
    assert np.all(np.diff(braking) == 1)
    D, lim = DriveSettings().brake_damping, 50.0
    np.testing.assert_array_equal(log["tau_cmd"][braking], np.clip(-D * log["qd_a"][braking], -lim, lim))
    # the lock-step reference: the same cycle, the twin and the loop in this process
    sc = load_scenario(scenario_file)
    _, nominal = robot_models(sc)
    cycle = stand_in_cycle(Robot(nominal), sc.motion.plan(), PdSettings(), 1e-3)
    ref, _, _ = run_lockstep(build(sc, warn=False).twin, cycle, sc.duration)
    regular = (log["command_ack"] == log["seq"]) & ~log["braking"]  # row k ran on the answer to sample k
    first_irregular = int(np.argmin(regular)) if not regular.all() else len(regular)
    assert first_irregular > 0
    k = first_irregular
    np.testing.assert_array_equal(log["x"][:k], ref["x"][:k])
    np.testing.assert_array_equal(log["tau"][:k], ref["tau"][:k])
    have = log["fresh"][:k]  # rows whose record reached the flight recorder before the kill
    assert have.sum() >= 0.9 * k
    np.testing.assert_array_equal(log["x_d"][:k][have], ref["x_d"][:k][have])
    np.testing.assert_array_equal(log["x_est"][:k][have], ref["x_est"][:k][have])


def test_the_controller_turns_its_torque_off_when_the_twin_falls_silent(scenario_file, tmp_path):
    """The twin falls silent at 0.3 s: the controller bridges max_stale_cycles (3) stale cycles
    and the next is its safe state (torque off, latched); after silence_timeout it ends. A stall
    of the machine of 4 ms before 0.3 s trips the same rule earlier (and latches): such a run says
    nothing of the twin's death and is run again, at most ATTEMPTS times."""
    stalls = []
    for attempt in range(ATTEMPTS):
        log, b, records = bridged(scenario_file, tmp_path / f"run{attempt}", "kill-twin=0.3")
        events = b["controller_events"]
        fault = [e for e in events if e["event"] == "fault"]
        if not fault or records["t"][fault[0]["cycle"]] >= 0.3:
            break
        stalls.append(fault[0])
    else:
        pytest.fail(f"the stale rule tripped before the twin died in all {ATTEMPTS} runs (stalls): {stalls}")
    assert b["twin"]["ended"] == "died" and b["controller"]["ended"] == "silent"
    assert len(fault) == 1 and fault[0]["fault"] == "stale_measurement"
    lost = [e["cycle"] for e in events if e["event"] == "measurements_lost"]
    assert fault[0]["cycle"] - 3 in lost  # the fourth cycle of a run without measurements
    silence = max(c for c in lost if c <= fault[0]["cycle"])
    assert records["t"][silence] >= 0.3 - 1e-3  # the run that the twin's death began
    trip = fault[0]["cycle"]
    np.testing.assert_array_equal(records["tau"][trip:], 0.0)
    assert np.all(records["mode"][trip:] == 5)  # safe_torque_off


def test_ten_percent_measurement_loss_is_bridged(scenario_file, tmp_path):
    """10 % of the measurements lost: each is counted and bridged with the last command; the
    twin's watchdog never fires (a command comes every cycle), and the cycle trips only where the
    stale rule says (the fourth cycle of a run of missing samples: 1 in 10^4 cycles at 10 %
    independent loss, or a stall of this machine)."""
    log, b, records = bridged(scenario_file, tmp_path / "run", "loss:measurements=10%")
    twin = b["packets"]["commands"]
    dropped = json.loads((tmp_path / "run" / "twin" / "twin.json").read_text())["measurements_injected"]["dropped"]
    assert 30 <= dropped <= 95  # binomial(600, 0.1): 60 +- 4.5 sigma
    meas = b["packets"]["measurements"]
    assert dropped - 2 <= meas["lost"] <= dropped  # a gap each (but a trailing one)
    assert meas["stale_cycles"] >= 0.8 * dropped  # a lost sample is a stale cycle, unless a late one covers it
    assert b["watchdog_events"] == [] and twin["corrupt"] == 0
    fresh = records["fresh"].astype(bool)
    stale = np.nonzero(~fresh & (records["mode"] == 0))[0]
    np.testing.assert_array_equal(records["tau"][stale], records["tau"][stale - 1])  # bridged
    faults = [e for e in b["controller_events"] if e["event"] == "fault"]
    lost = [e["cycle"] for e in b["controller_events"] if e["event"] == "measurements_lost"]
    for f in faults:
        assert f["cycle"] - 3 in lost


# ------------------------------------------------------------------------------------ bad input
def one_line_error(res) -> str:
    assert res.exit_code == 2, res.output
    lines = [line for line in res.output.strip().splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:"), res.output
    assert "Traceback" not in res.output
    return lines[0]


def test_bad_input_is_one_line_and_exit_status_2(scenario_file, tmp_path):
    runner = CliRunner()
    taken = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    taken.bind(("127.0.0.1", 0))
    port = taken.getsockname()[1]
    try:
        line = one_line_error(runner.invoke(app, ["serve-twin", str(scenario_file), "--port", str(port)]))
        assert f"udp://127.0.0.1:{port}" in line and "in use" in line
        line = one_line_error(
            runner.invoke(
                app, ["control", str(scenario_file), "--robot", f"udp://127.0.0.1:{port}", "--timeout", "0.3"]
            )
        )
        assert "no answer within 0.3 s" in line
    finally:
        taken.close()
    line = one_line_error(runner.invoke(app, ["control", str(scenario_file), "--robot", "udp://x:1", "--cpu", "999"]))
    assert "--cpu 999" in line
    line = one_line_error(runner.invoke(app, ["control", str(scenario_file), "--robot", "tcp://127.0.0.1:1"]))
    assert "expected udp://HOST:PORT" in line
    line = one_line_error(runner.invoke(app, ["run", str(tmp_path / "nosuch.toml"), "--bridge"]))
    assert "nosuch" in line
    line = one_line_error(runner.invoke(app, ["run", str(scenario_file), "--bridge", "--fault", "loss=lots"]))
    assert "loss=lots" in line
    line = one_line_error(runner.invoke(app, ["run", str(scenario_file), "--bridge", "--cpu", "999"]))
    assert "--cpu 999" in line
    line = one_line_error(runner.invoke(app, ["serve-twin", str(tmp_path / "nosuch.toml")]))
    assert "nosuch" in line
