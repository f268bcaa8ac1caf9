"""The command line: runs by name, bad input gives one line and a non-zero exit status."""

import json
import os
import subprocess
import sys

import mujoco
import pytest
from typer.testing import CliRunner

from parasafe.cli import app

runner = CliRunner()


def test_scenarios_lists_the_library():
    res = runner.invoke(app, ["scenarios"])
    assert res.exit_code == 0
    assert "platform_collision_0.25" in res.output and "clamping_chain2_0.05" in res.output


def test_scenario_keys_with_defaults():
    res = runner.invoke(app, ["scenarios", "--keys"])
    assert res.exit_code == 0
    assert "controller.reaction.start_from" in res.output and "desired" in res.output


def test_run_by_name_writes_outputs(tmp_path):
    res = runner.invoke(app, ["run", "free_motion_0.25", "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output
    m = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert m["detected"] is False and m["scenario"] == "free_motion_0.25"


def test_run_set_changes_a_key_of_the_run_and_names_a_bad_one(tmp_path):
    """--set on one run: the collision under zero-g instead of its file's strategy (the reaction
    metrics.json records says so); an unknown key or a bad value is one line naming key and value,
    and --set with --bridge is refused (both processes read the file as it is)."""
    out = tmp_path / "o"
    res = runner.invoke(
        app, ["run", "platform_collision_0.25", "--set", "controller.reaction.strategy=zero_g", "--out", str(out)]
    )
    assert res.exit_code == 0, res.output
    m = json.loads((out / "metrics.json").read_text())
    assert m["strategy"] == "zero_g" and m["reaction"].startswith("zero_g"), (m["strategy"], m["reaction"])
    bad = runner.invoke(app, ["run", "free_motion_0.25", "--set", "controller.reaction.no_such_key=1"])
    assert bad.exit_code == 2 and "no_such_key" in bad.output
    value = runner.invoke(app, ["run", "free_motion_0.25", "--set", "controller.reaction.torque_margin=7"])
    assert value.exit_code == 2 and "torque_margin" in value.output and "7" in value.output
    bridged = runner.invoke(app, ["run", "free_motion_0.25", "--bridge", "--set", "duration=1"])
    assert bridged.exit_code == 2 and "--set" in bridged.output and "not with --bridge" in bridged.output


def test_bad_scenario_file_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[obstacle]\nstiffness = -5.0\n")
    # a real process: the exit status and stderr the user sees
    proc = subprocess.run(
        [sys.executable, "-m", "parasafe.cli", "run", str(bad)],
        capture_output=True,
        text=True,
        env={**os.environ, "COLUMNS": "200"},
    )
    assert proc.returncode == 2
    lines = [ln for ln in proc.stderr.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, proc.stderr
    assert "obstacle.stiffness" in lines[0] and "-5.0" in lines[0] and str(bad) in lines[0]
    assert "Traceback" not in proc.stderr


def test_unknown_scenario_exit_2():
    res = runner.invoke(app, ["run", "nope_not_here"])
    assert res.exit_code == 2


def test_version():
    import parasafe

    res = runner.invoke(app, ["--version"])
    assert res.exit_code == 0 and res.output.strip() == f"parasafe {parasafe.__version__}"


def test_show_prints_a_shipped_file_that_loads_as_the_same_scenario(tmp_path):
    from parasafe.experiments.scenario import library, load_scenario

    res = runner.invoke(app, ["scenarios", "--show", "clamping_chain2_0.05"])
    assert res.exit_code == 0
    assert res.output == library()["clamping_chain2_0.05"].read_text()
    copy = tmp_path / "clamping_chain2_0.05.toml"
    copy.write_text(res.output)
    assert load_scenario(copy) == load_scenario("clamping_chain2_0.05")
    assert runner.invoke(app, ["scenarios", "--show", "no_such"]).exit_code == 2


def test_check_prints_the_planned_contact_and_runs_nothing(tmp_path, monkeypatch):
    from parasafe.experiments.build import build
    from parasafe.experiments.scenario import load_scenario

    monkeypatch.chdir(tmp_path)
    res = runner.invoke(app, ["check", "link2_collision_chain3_0.4", "free_motion_0.25"])
    assert res.exit_code == 0, res.output
    planned = build(load_scenario("link2_collision_chain3_0.4"), warn=False).planned
    assert f"first contact at {planned.time_s:.3f} s: chain3_link2" in res.output
    assert "no obstacle" in res.output
    assert not (tmp_path / "out").exists()
    far = tmp_path / "far.toml"
    far.write_text("[motion]\ngoal = [3.0, 0.0, 0.0]\n")
    res = runner.invoke(app, ["check", str(far)])
    lines = [ln for ln in res.output.splitlines() if ln.strip()]
    assert res.exit_code == 2 and len(lines) == 1 and "motion.goal" in lines[0] and str(far) in lines[0]


def test_check_checks_every_file_and_names_file_and_key_of_each_bad_one(tmp_path):
    """Two bad files and a good one: both errors (file, key, value), the good one's plan, exit 2.
    A link placed where it moves along its own axis is refused naming obstacle.at."""
    along = tmp_path / "along.toml"
    shipped = runner.invoke(app, ["scenarios", "--show", "link1_collision_chain1_0.4"]).output
    along.write_text(shipped.replace("at = 0.5", "at = 0.0"))
    assert "at = 0.0" in along.read_text()
    slow = tmp_path / "slow.toml"
    slow.write_text("[motion]\nspeed = -1\n")
    res = runner.invoke(app, ["check", str(along), str(slow), "free_motion_0.25"])
    assert res.exit_code == 2
    errors = [ln for ln in res.output.splitlines() if ln.startswith("error:")]
    assert len(errors) == 2
    assert str(along) in errors[0] and "'obstacle.at' = 0.0" in errors[0] and "its own axis" in errors[0]
    assert str(slow) in errors[1] and "'motion.speed' = -1" in errors[1]
    assert "free_motion_0.25" in res.output and "2 of 3 scenarios cannot run" in res.output


@pytest.mark.parametrize("command", [["run", "free_motion_0.25", "free_motion_0.05"], ["reproduce"], ["robustness"]])
@pytest.mark.parametrize("workers", ["0", "-3"])
def test_workers_below_one_are_refused(command, workers, tmp_path):
    res = runner.invoke(app, [*command, "--workers", workers, "--out", str(tmp_path / "o")])
    assert res.exit_code == 2 and "--workers" in res.output
    assert not (tmp_path / "o").exists()


def test_parallel_map_refuses_workers_below_one():
    from parasafe.errors import InputError
    from parasafe.experiments.batch import parallel_map

    for bad in (0, -3, 1.5, True):
        with pytest.raises(InputError, match="workers"):
            parallel_map(abs, [1, 2], workers=bad, show=False)
    assert parallel_map(abs, [-1, -2], workers=1, show=False) == [1, 2]


def test_run_several_files_and_a_folder_writes_a_summary_of_their_metrics(tmp_path):
    import csv

    folder = tmp_path / "batch"
    folder.mkdir()
    (folder / "a.toml").write_text('duration = 0.2\n[controller.reaction]\nstrategy = "retraction"\n')
    (folder / "b.toml").write_text(
        'duration = 0.2\n[motion]\nspeed = 0.1\n[controller.reaction]\nstrategy = "retraction"\n'
    )
    out = tmp_path / "out"
    res = runner.invoke(app, ["run", str(folder), "free_motion_0.05", "--out", str(out), "--workers", "1"])
    assert res.exit_code == 0, res.output
    rows = list(csv.DictReader((out / "summary.csv").open()))
    assert [r["scenario"] for r in rows] == ["a", "b", "free_motion_0.05"]
    for r in rows:
        m = json.loads((out / r["scenario"] / "metrics.json").read_text())
        assert float(r["requested_speed_m_s"]) == m["requested_speed_m_s"]
        assert float(r["peak_speed_m_s"]) == m["peak_speed_m_s"]
        assert r["detected"] == str(m["detected"])
    assert float(rows[1]["requested_speed_m_s"]) == 0.1


def test_a_bad_file_in_a_batch_stops_it_before_any_run(tmp_path):
    (tmp_path / "ok.toml").write_text("duration = 0.2\n")
    (tmp_path / "bad.toml").write_text("[motion]\nspeed = -1.0\n")
    res = runner.invoke(
        app, ["run", str(tmp_path / "ok.toml"), str(tmp_path / "bad.toml"), "--out", str(tmp_path / "o")]
    )
    assert res.exit_code == 2 and "motion.speed" in res.output
    assert not (tmp_path / "o").exists()


def test_the_catch_all_does_not_hide_a_bug(monkeypatch):
    """A ValueError from inside (a bug, not bad input) keeps its traceback: no friendly line, no exit 2."""
    import parasafe.experiments.build as build_module

    def broken(*args, **kwargs):
        raise ValueError("an internal bug")

    monkeypatch.setattr(build_module, "build", broken)
    res = runner.invoke(app, ["check", "free_motion_0.25"])
    assert res.exit_code != 2 and isinstance(res.exception, ValueError)


def test_reproduce_prints_the_report_as_written_and_counts_its_runs_as_it_does(tmp_path, monkeypatch):
    """Markdown brackets are text, not Rich markup ("![...](fig8a_collision.png)" came out as
    "!(fig8a_collision.png)"); the last line counts the runs the report counts (figures + clamping)."""
    import parasafe.studies.reproduce as reproduce_module

    report = "![Fig. 8a](fig8a_collision.png)\n|F^| in [N, N, Nm]\n119 runs\n"

    def fake(out, quick, workers):
        out.mkdir(parents=True)
        (out / "report.md").write_text(report)
        return {"runs": 90, "clamping_runs": 29, "wall_time_s": 12.0}

    monkeypatch.setattr(reproduce_module, "reproduce", fake)
    res = runner.invoke(app, ["reproduce", "--out", str(tmp_path / "r")])
    assert res.exit_code == 0, res.output
    assert "![Fig. 8a](fig8a_collision.png)" in res.output and "[N, N, Nm]" in res.output
    assert "119 runs (90 figure runs, 29 clamping runs)" in res.output


def test_bench_reports_the_yardstick_and_marks_each_target_met_or_missed(tmp_path, monkeypatch):
    """What bench measured, beside the machine's yardstick; a target it misses says so, and
    --strict makes the miss the exit status."""
    import parasafe.studies.bench as bench_module

    def stats(median: float, p99: float) -> dict:
        return {"median": median, "p99": p99, "p99.9": 2 * p99, "max": 3 * p99, "n": 100}

    figures = {
        "reference_numpy_solve3_us": stats(4.0, 9.0),
        "model_update_us": stats(40.0, 90.0),
        "controller_cycle_us": stats(260.0, 450.0),  # above its 200 us target
        "core_cycle_us": stats(8.0, 12.0),  # 2 yardsticks: within its 3
        "elbow_opening_us": {"whole": stats(12.0, 27.0), "slice": stats(6.0, 8.0)},  # a figure of figures
        "twin_realtime_factor": 25.0,
    }
    asked: list[int | None] = []

    def fake(progress, with_reproduce, cycles):
        asked.append(cycles)
        return dict(figures)

    monkeypatch.setattr(bench_module, "run_bench", fake)
    res = runner.invoke(app, ["bench", "--no-reproduce", "--cycles", "5000", "--json", str(tmp_path / "b.json")])
    assert res.exit_code == 0, res.output
    assert asked == [5000]
    assert "median 4.0 us" in res.output and "targets missed: controller_cycle_us" in res.output
    assert "MISSED" in res.output and "65.0" in res.output  # 260 us = 65 yardsticks
    assert "elbow_opening_us whole" in res.output and "elbow_opening_us slice" in res.output
    assert "1350.0" in res.output  # the cycle's max (3 x 450 us), a column of its own
    written = json.loads((tmp_path / "b.json").read_text())
    assert written["targets_missed"] == ["controller_cycle_us"]
    # where and when: without the machine's load and CPU a run cannot be set beside another
    m = written["machine"]
    assert m["logical_cpus"] == os.cpu_count() and m["mujoco"] == mujoco.__version__
    assert m["load_average_1min"] >= 0 and m["load_average_1min_after"] >= 0 and m["date_utc"][:2] == "20"
    assert f"{m['logical_cpus']} logical CPUs" in res.output
    assert runner.invoke(app, ["bench", "--no-reproduce", "--cycles", "10"]).exit_code == 2  # below 100
    assert runner.invoke(app, ["bench", "--no-reproduce", "--strict"]).exit_code == 1
    assert "median <= 3 yardsticks" in res.output
    figures["controller_cycle_us"] = stats(150.0, 300.0)
    assert runner.invoke(app, ["bench", "--no-reproduce", "--strict"]).exit_code == 0
    figures["core_cycle_us"] = stats(16.0, 20.0)  # 4 yardsticks of this run's 4 us
    assert "targets missed: core_cycle_us" in runner.invoke(app, ["bench", "--no-reproduce"]).output


def test_bench_lockstep_times_every_cycle_of_its_runs():
    """The lock-step figures: one twin step timed per cycle of each run (the wrapper sees every
    step ClosedLoop makes), one MuJoCo step per cycle of the last run, and a factor of those runs."""
    from parasafe.studies.bench import bench_lockstep

    got = bench_lockstep(seconds=0.05, repeats=2)
    assert got["factor"] > 0
    assert got["twin_step_us"]["n"] == 2 * 50 and got["mujoco_step_us"]["n"] == 50
    for key in ("twin_step_us", "mujoco_step_us"):
        f = got[key]
        assert 0 < f["median"] <= f["p99"] <= f["p99.9"] <= f["max"]


def test_the_lock_step_bench_refuses_no_repeats_before_it_builds_anything():
    from parasafe.errors import InputError
    from parasafe.studies.bench import bench_lockstep

    with pytest.raises(InputError, match="repeats must be >= 1"):
        bench_lockstep(repeats=0)
