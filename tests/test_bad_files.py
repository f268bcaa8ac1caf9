"""Malformed robot and scenario files through the CLI: one line naming file, key and value, exit 2.

Every case is a real file given to ``parasafe run``; the error must name the file, the
offending key and its value, on one line, without a traceback.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from parasafe.cli import app
from parasafe.model.params import default_robot_path

RUN_FREE = '[controller.reaction]\nstrategy = "retraction"\n'  # no classifier needed before the check

# (id, scenario text, key named, value named); "{robot}" is replaced by a malformed robot file
SCENARIOS = [
    ("wrong type float", 'duration = "long"\n', "duration", "'long'"),
    ("wrong type vector", '[motion]\nstart = "origin"\n', "motion.start", "'origin'"),
    ("wrong type bool", '[twin.perturbation]\ngeometry = "yes"\n', "twin.perturbation.geometry", "'yes'"),
    ("vector length", "[motion]\ngoal = [0.0, 0.1]\n", "motion.goal", "[0.0, 0.1]"),
    ("unknown key", "[motion]\nspeeed = 0.2\n", "motion.speeed", "0.2"),
    ("unknown top-level key", 'colour = "red"\n', "colour", "'red'"),
    ("unknown table", "[camera]\nfov = 45\n", "camera", "{'fov': 45}"),
    ("NaN", "[controller.estimator]\ngain = nan\n", "controller.estimator.gain", "nan"),
    ("inf", "[motion]\nspeed = inf\n", "motion.speed", "inf"),
    (
        "NaN in vector",
        "[controller.detection.thresholds]\nfloor = [10.0, nan, 1.0]\n",
        "controller.detection.thresholds.floor",
        "nan",
    ),
    ("negative stiffness", "[obstacle]\nstiffness = -5.0\n", "obstacle.stiffness", "-5.0"),
    ("negative controller stiffness", "[controller]\nstiffness = [2.0, -2.0, 85.0]\n", "controller.stiffness", "-2.0"),
    ("zero mass scale", "[twin.perturbation]\nmass_scale = 0.0\n", "twin.perturbation.mass_scale", "0.0"),
    (
        "negative friction scale",
        "[twin.perturbation]\nfriction_scale = -0.5\n",
        "twin.perturbation.friction_scale",
        "-0.5",
    ),
    ("NaN inertia scale", "[twin.perturbation]\ninertia_scale = nan\n", "twin.perturbation.inertia_scale", "nan"),
    (
        "wrong type in a deep table",
        '[controller.reaction.limits]\njerk = "high"\n',
        "controller.reaction.limits.jerk",
        "'high'",
    ),
    (
        "unknown key in a sub-table",
        "[controller.supervisor]\nworkspace = 0.3\n",
        "controller.supervisor.workspace",
        "0.3",
    ),
    # an old key name (read until the next release) is named as the file writes it
    ("old key name", "[controller]\nobserver_gain = nan\n", "controller.observer_gain", "nan"),
    ("chain out of range", "[obstacle]\nchain = 4\n", "obstacle.chain", "4"),
    ("s out of range", '[obstacle]\nbody = "link"\ns = 1.5\n', "obstacle.s", "1.5"),
    ("bad choice", '[controller.reaction]\nstrategy = "teleport"\n', "controller.reaction.strategy", "'teleport'"),
    ("obstacle inside the base", "[obstacle]\nposition = [0.6877, 0.0]\n", "obstacle.position", "[0.6877, 0.0]"),
    ("obstacle overlapping a base joint", "[obstacle]\nposition = [-0.36, 0.6]\n", "obstacle.position", "[-0.36, 0.6]"),
    ("obstacle out of reach", "[obstacle]\nposition = [3.0, 0.0]\n", "obstacle.position", "[3.0, 0.0]"),
    (
        "obstacle inside the robot at the start",
        "[obstacle]\nposition = [0.0, -0.1]\n",
        "obstacle.position",
        "[0.0, -0.1]",
    ),
    ("start pose without inverse kinematics", "[motion]\nstart = [0.9, 0.0, 0.0]\n", "motion.start", "[0.9, 0.0, 0.0]"),
    (
        "start equals goal",
        "[motion]\nstart = [0.0, 0.1, 0.0]\ngoal = [0.0, 0.1, 0.0]\n",
        "motion.goal",
        "[0.0, 0.1, 0.0]",
    ),
    ("not TOML", "duration = = 2\n", "<file>", "not valid TOML"),
    ("robot file missing", 'robot = "no_such_robot.toml"\n', "robot", "'no_such_robot.toml'"),
]

ROBOT_EDITS = [  # (id, line to replace (prefix), replacement, key, value)
    ("robot wrong type", "link1_length", 'link1_length = "long"', "geometry.link1_length", "'long'"),
    ("robot NaN", "platform_mass", "platform_mass = nan", "inertia.platform_mass", "nan"),
    ("robot negative mass", "link1_mass", "link1_mass = -2.272", "inertia.link1_mass", "-2.272"),
    ("robot unknown key", "platform_mass", "platform_mass = 0.642\ncolour = 1", "inertia.colour", "1"),
    ("robot elbow", "elbow", "elbow = [1, 2, 1]", "geometry.elbow", "[1.0, 2.0, 1.0]"),
    ("robot limits order", "active_deg", "active_deg = [150.0, -150.0]", "limits.active_deg", "[150.0, -150.0]"),
    ("robot missing key", "torque", "", "limits.torque", "None"),
    ("robot com beyond link", "link2_com", "link2_com = 0.9", "inertia.link2_com", "0.9"),
    # link 1 far longer than link 2: no chain can fold back to the platform, not even at home
    (
        "robot geometry without inverse kinematics",
        "link1_length",
        "link1_length = 2.0",
        "geometry.link1_length / link2_length",
        "[2.0, 0.62002]",
    ),
]


def _robot_file(tmp_path: Path, prefix: str, replacement: str) -> Path:
    lines = default_robot_path().read_text().splitlines()
    out, done = [], False
    for line in lines:
        if not done and line.split("=")[0].strip() == prefix:
            out.append(replacement)
            done = True
        else:
            out.append(line)
    assert done, prefix
    path = tmp_path / "robot.toml"
    path.write_text("\n".join(out) + "\n")
    return path


def _check_one_line(output: str, file: Path, key: str, value: str) -> str:
    lines = [ln for ln in output.strip().splitlines() if ln.strip()]
    assert len(lines) == 1, output
    line = lines[0]
    assert "Traceback" not in output
    assert line.startswith("error:"), line
    assert str(file) in line, f"file {file} not named: {line}"
    assert f"'{key}'" in line, f"key {key} not named: {line}"
    assert value in line, f"value {value} not named: {line}"
    return line


@pytest.mark.parametrize("text,key,value", [c[1:] for c in SCENARIOS], ids=[c[0] for c in SCENARIOS])
def test_malformed_scenario_file(tmp_path, text, key, value):
    path = tmp_path / "bad.toml"
    path.write_text(text + (RUN_FREE if "[controller.reaction]" not in text else ""))
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2, res.output
    _check_one_line(res.output, path, key, value)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("prefix,replacement,key,value", [c[1:] for c in ROBOT_EDITS], ids=[c[0] for c in ROBOT_EDITS])
def test_malformed_robot_file(tmp_path, prefix, replacement, key, value):
    robot = _robot_file(tmp_path, prefix, replacement)
    path = tmp_path / "scenario.toml"
    path.write_text(f'robot = "{robot}"\n' + RUN_FREE)
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "o")])
    assert res.exit_code == 2, res.output
    _check_one_line(res.output, robot, key, value)


def test_valid_explicit_obstacle_position_runs(tmp_path):
    """The position check rejects only what cannot be: an obstacle in the platform's path runs."""
    path = tmp_path / "ok.toml"
    path.write_text("duration = 0.3\n[motion]\nspeed = 0.4\n[obstacle]\nposition = [0.0, 0.2]\n" + RUN_FREE)
    res = CliRunner().invoke(app, ["run", str(path), "--out", str(tmp_path / "o")])
    assert res.exit_code == 0, res.output


def test_obstacle_inside_the_base_from_a_real_process(tmp_path):
    """The exit status and stderr a user sees (a real process, not the in-process runner)."""
    bad = tmp_path / "inside_base.toml"
    bad.write_text("[obstacle]\nposition = [0.6877, 0.0]\n" + RUN_FREE)
    proc = subprocess.run(
        [sys.executable, "-m", "parasafe.cli", "run", str(bad)],
        capture_output=True,
        text=True,
        env={**os.environ, "COLUMNS": "200"},
    )
    assert proc.returncode == 2
    line = _check_one_line(proc.stderr, bad, "obstacle.position", "[0.6877, 0.0]")
    assert "base joint of chain 1" in line


def test_error_line_prints_values_literally(capsys):
    """A value that looks like Rich markup (``[bold]``, ``[np.float64(..)]``) is printed as it is."""
    import typer

    from parasafe.cli import _friendly
    from parasafe.errors import ConfigError

    @_friendly
    def fails():
        raise ConfigError("robot.toml", "geometry.name", "[bold]x[/bold]", "a problem")

    with pytest.raises(typer.Exit) as info:
        fails()
    assert info.value.exit_code == 2
    err = capsys.readouterr().err
    assert "'[bold]x[/bold]'" in err, err
