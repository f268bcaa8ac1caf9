"""The scripts of scripts/ that author shipped files or measure what the docs quote still run, and
give what the repo ships and quotes (the ones that regenerate goldens and docs have their own
--check tests beside what they write)."""

from __future__ import annotations

import ast
import re
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from parasafe.control.settings import QuasiStaticSettings

ROOT = Path(__file__).resolve().parents[1]


def script(name: str, *args: str, timeout: float = 600.0) -> str:
    res = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / f"{name}.py"), *args],
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=ROOT,
    )
    assert res.returncode == 0, f"scripts/{name}.py {' '.join(args)}: exit {res.returncode}\n{res.stderr[-3000:]}"
    return res.stdout


def test_the_shipped_scenarios_are_what_make_scenarios_authors():
    script("make_scenarios", "--check")


def test_measure_rest_floor_measures_what_docs_clamping_quotes():
    """docs/clamping.md quotes the largest at-rest opening torque near a coupling joint over the
    shipped free motions, per estimator and noise; each stands above the floor at rest (the dwell,
    not the floor, keeps those moments from releasing), and the script states the settings' floor."""
    out = script("measure_rest_floor", "--noise", "1", "2", "--estimator", "auto", "momentum")
    line = re.compile(r"^(\S+)\s+(\w+)\s+([\d.]+)x noise: at rest (none|[-\d.]+ Nm) .*floor ([\d.]+) Nm$")
    rows = [line.match(s) for s in out.splitlines()]
    assert rows and all(rows), out
    assert {m[5] for m in rows} == {f"{QuasiStaticSettings().rest_torque_Nm:.3f}"}
    worst: dict[tuple[str, float], float] = {}
    for m in rows:
        if m[4] != "none":
            key = (m[2], float(m[3]))
            worst[key] = max(worst.get(key, -np.inf), float(m[4].split()[0]))
    doc = " ".join((ROOT / "docs" / "clamping.md").read_text().split())
    quoted = re.search(
        r"is ([\d.]+) Nm at 1x sensor noise and ([\d.]+) Nm at 2x with the default IMU fusion, "
        r"([\d.]+) / ([\d.]+) Nm with the paper's observer",
        doc,
    )
    assert quoted, "docs/clamping.md no longer quotes the at-rest readings"
    measured = [worst[("auto", 1.0)], worst[("auto", 2.0)], worst[("momentum", 1.0)], worst[("momentum", 2.0)]]
    assert measured == [float(q) for q in quoted.groups()]
    assert min(measured) > QuasiStaticSettings().rest_torque_Nm


def test_soak_episode_prints_a_free_motion_below_its_thresholds():
    """Episode 1 of the default soak is a contact-free motion: its row says no detection, and every
    printed cycle of its end has |F^_j| below eps_r_j."""
    out = script("soak_episode", "1", "--tail", "0.1", "--every", "10")
    row = ast.literal_eval(out.splitlines()[0])
    assert row["episode"] == 1 and row["obstacle"] is None
    assert row["detected"] is False and row["false_detection"] is False
    vec = re.compile(r"\[([^\]]*)\]")
    cycles = [line for line in out.splitlines() if re.match(r"^\d+\.\d+ \|", line)]
    assert len(cycles) >= 10, out
    for line in cycles:
        F, eps = (np.array(v.split(), float) for v in vec.findall(line)[:2])
        assert np.all(np.abs(F) < eps), line


def test_a_command_a_cycle_late_in_free_motion_moves_nothing():
    """One torque a cycle late 20 ms into the task (long before the contact at 0.88 s): the robot is
    off its path by at most a cycle's worth of one command, so the detection and the release are the
    same cycle and the largest force within 1 %."""
    out = script("late_command_lockstep", "platform_collision_0.25", "--rows", "20")
    cells = ([c.strip() for c in line.strip("|").split("|")] for line in out.splitlines()[2:])
    rows = {c[0]: c for c in cells}
    none, late = rows["none"], rows["20"]
    assert none[1] == late[1] and none[2] == late[2], out
    assert float(late[3]) == pytest.approx(float(none[3]), rel=0.01)


def test_contact_substeps_sees_what_the_run_logs():
    """The substeps of platform_collision_0.25 around its detection: every one at a cycle's end has
    the force the run's 1 kHz log records there, and a substep without a contact has no force."""
    from parasafe.experiments.run import run
    from parasafe.experiments.scenario import load_scenario

    out = script("contact_substeps", "platform_collision_0.25", "--from", "-0.002", "--to", "0.005")
    detection = float(re.search(r"detection at ([\d.]+) s", out)[1])
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in out.splitlines()[3:]]
    assert len(rows) >= 14, out
    log = run(load_scenario("platform_collision_0.25"), warn=False).log
    at_cycle_ends = 0
    for ms, force, contacts, _ in rows:
        t = detection + float(ms) / 1e3
        assert float(force) >= 0.0 and (int(contacts) > 0 or float(force) == 0.0), (ms, force, contacts)
        k = int(np.argmin(np.abs(log["t"] - t)))
        if abs(log["t"][k] - t) < 1e-6:
            assert float(force) == pytest.approx(float(log["f_contact"][k, 0]), abs=0.05), ms
            at_cycle_ends += 1
    assert at_cycle_ends >= 7


@pytest.mark.wall_clock
def test_bridge_vs_lockstep_runs_a_scenario_across_the_bridge():
    """The script's row for a collision: detected across the bridge, both forces measured. A run in
    which the drives braked or the controller tripped is the loaded machine's (the bridge's own
    tests' rule, tests/test_bridge_targets.py): it is run again, at most 3 times."""
    rows = []
    for _ in range(3):
        out = script("bridge_vs_lockstep", "--repeats", "1", "platform_collision_0.25")
        row = next(line for line in out.splitlines() if line.startswith("| platform_collision_0.25 |"))
        cells = [c.strip() for c in row.strip("|").split("|")]
        rows.append(row)
        if cells[6] == "none" and cells[7] == "none":  # no watchdog brake, no controller fault
            break
    else:
        pytest.fail("no run without a brake or a trip in 3: " + " ".join(rows))
    assert cells[2] != "-", f"the bridged run detected nothing: {row}"  # detection vs lock-step, ms
    bridged, lockstep = (float(f) for f in cells[4].split(" / "))
    assert lockstep > 0 and bridged > 0
