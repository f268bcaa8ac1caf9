"""``parasafe calibrate``: corrections and thresholds fitted on free-motion logs of a robot whose friction is
20 % above its robot file lower the false-alarm rate on new motions; calibration that does nothing fails."""

from pathlib import Path

import numpy as np
import pytest
from typer.testing import CliRunner

import parasafe
from parasafe.cli import app
from parasafe.control.detection import ThresholdSettings, noise_level
from parasafe.control.estimators import EstimatorSettings
from parasafe.errors import ConfigError
from parasafe.experiments.calibrate import Calibration, calibrate, read_calibration
from parasafe.sim.settings import ParameterPerturbation
from parasafe.studies.estimators import StudySettings, false_alarms, free_run, random_motions

ESTIMATOR = EstimatorSettings(kind="kalman")
MOTIONS = StudySettings(speed_range=(0.1, 0.8))


def _logs(motions, error: ParameterPerturbation, calibration=None):
    return [free_run(ESTIMATOR, m, model_error=error, calibration=calibration) for m in motions]


@pytest.fixture(scope="module")
def calibrated():
    """Thresholds designed on a perfect model (calibrated on logs of a twin without model error),
    then a robot with 20 % more friction than its file (one robot: one draw of the per-joint error,
    scaled by 1.2), calibrated on five of its own free motions."""
    robot = parasafe.load_robot()
    design = calibrate(
        _logs(random_motions(5, 1, MOTIONS), ParameterPerturbation.none()), robot, ESTIMATOR, corrections=False
    )
    real = ParameterPerturbation(seed=21, friction_scale=1.2)
    cal = calibrate(_logs(random_motions(5, 2, MOTIONS), real), robot, ESTIMATOR)
    return robot, design, real, cal


@pytest.mark.slow
def test_calibration_identifies_the_extra_friction(calibrated):
    """The active joints' Coulomb friction dominates what the model misses; its identified factors
    are the twin's true ones (robot file x draw x 1.2) to within 10 %."""
    robot, _, real, cal = calibrated
    true, nominal = real.apply(robot.params)
    truth = true.active_coulomb / nominal.active_coulomb
    np.testing.assert_allclose(cal.friction_scale["active_coulomb"], truth, rtol=0.1)
    assert abs(cal.inertia_scale - 1.0) <= 0.05  # the masses are off by +-5 % at random, not systematically


@pytest.mark.slow
def test_calibration_lowers_the_false_alarm_rate_on_new_motions(calibrated, tmp_path):
    """On five new motions of the same robot: the design thresholds with the robot file's model raise
    false alarms; the calibrated model (the scenario's ``calibration`` file) and thresholds raise
    fewer. Were the calibration to leave model and thresholds as they were, both counts would be
    equal and the test would fail."""
    robot, design, real, cal = calibrated
    new = random_motions(5, 3, MOTIONS)
    path = tmp_path / "calibration.toml"
    path.write_text(cal.to_toml())
    before = sum(false_alarms(lg, design.thresholds) for lg in _logs(new, real))
    after = sum(false_alarms(lg, cal.thresholds) for lg in _logs(new, real, path))
    assert before > 0, "the design thresholds must be too tight for this robot, or the test shows nothing"
    assert after < before, (before, after)


@pytest.mark.slow
def test_calibrate_command_writes_a_file_that_reads_back(tmp_path, calibrated):
    robot, *_ = calibrated
    logs = []
    for i, m in enumerate(random_motions(3, 4, MOTIONS)):
        log = free_run(ESTIMATOR, m)
        path = tmp_path / f"run{i}" / "log.npz"
        path.parent.mkdir()
        np.savez(path, **log)
        logs.append(str(path.parent))
    out = tmp_path / "calibration.toml"
    res = CliRunner().invoke(app, ["calibrate", *logs, "--out", str(out), "--estimator", "kalman"])
    assert res.exit_code == 0, res.output
    cal = read_calibration(out)
    assert cal.estimator == "kalman"
    assert np.all(np.asarray(cal.thresholds.floor) > 0)
    # the calibrated noise: the margin (1.5) x the largest the online monitor reaches on the logs' F_hat
    expected = 1.5 * np.max([noise_level(np.load(f"{p}/log.npz")["F_hat"], 1e-3) for p in logs], axis=0)
    np.testing.assert_allclose(cal.thresholds.noise, expected, atol=1e-4)
    assert np.all(np.asarray(cal.thresholds.noise) > 0)
    assert cal.apply(robot.params).m_platform == pytest.approx(robot.params.m_platform * cal.inertia_scale)


def test_calibrate_rejects_a_log_without_the_arrays_it_needs(tmp_path):
    path = tmp_path / "log.npz"
    np.savez(path, t=np.arange(100) * 1e-3, tau=np.zeros((100, 3)))
    res = CliRunner().invoke(app, ["calibrate", str(path), "--out", str(tmp_path / "c.toml")])
    assert res.exit_code == 2
    assert "missing in the log" in res.output and "q_est" in res.output


def test_a_scenario_names_a_calibration_file(tmp_path, calibrated):
    """controller.calibration (relative to the scenario file) gives the controller the file's model
    corrections and thresholds; keys of the scenario still override them; a file fitted for another
    estimator, or none at the path, is refused with file, key and value."""
    from parasafe.experiments.build import controller_settings, robot_models
    from parasafe.experiments.scenario import load_scenario

    robot, _, _, cal = calibrated
    (tmp_path / "cal.toml").write_text(cal.to_toml())
    path = tmp_path / "run.toml"
    path.write_text('calibration = "cal.toml"\n[controller.estimator]\nkind = "kalman"\n')
    sc = load_scenario(path)
    th = controller_settings(sc).detection.thresholds
    np.testing.assert_allclose(th.floor, cal.thresholds.floor, rtol=1e-5)
    np.testing.assert_allclose(th.accel_gain, cal.thresholds.accel_gain, rtol=1e-5)
    _, nominal = robot_models(
        sc.replace({"twin.perturbation.mass": 0.0, "twin.perturbation.inertia": 0.0, "twin.perturbation.friction": 0.0})
    )
    np.testing.assert_allclose(
        nominal.active_coulomb, robot.params.active_coulomb * cal.friction_scale["active_coulomb"], rtol=1e-5
    )
    floor = controller_settings(
        sc.replace({"controller.detection.thresholds.floor": [9.0, 9.0, 0.9]})
    ).detection.thresholds.floor
    assert floor == (9.0, 9.0, 0.9)
    with pytest.raises(parasafe.ParasafeError, match="fitted for the kalman estimator"):
        controller_settings(sc.replace({"controller.estimator.kind": "fusion"}))
    path.write_text('calibration = "none.toml"\n[controller.estimator]\nkind = "kalman"\n')
    with pytest.raises(parasafe.ConfigError, match="'calibration'"):
        load_scenario(path)


def test_a_robots_log_reads_without_any_of_the_twins_arrays(tmp_path):
    """The documented log format (docs/results.md, log.npz) as a robot's logger writes it: only the
    controller's own arrays, its own mode names; rows outside "task" are not used; a bad array is
    named with its file."""
    from parasafe.experiments.robot_log import ARRAYS, read_log

    n = 200
    arrays = {k: np.zeros((n,) if cols is None else (n, cols)) for k, (cols, _, _) in ARRAYS.items()}
    arrays["t"] = np.arange(n) * 1e-3
    mode = np.zeros(n, int)
    mode[150:] = 1
    path = tmp_path / "robot.npz"
    np.savez(path, **arrays, mode=mode, modes=np.array(["task", "hold"]))
    log = read_log(path)
    assert len(log) == n and log.task.sum() == 150 and log.source == str(path)
    np.savez(path, **{**arrays, "tau": np.zeros((n, 2))})
    with pytest.raises(parasafe.ConfigError, match=r"robot\.npz.*tau"):
        read_log(path)
    np.savez(path, **arrays, mode=mode + 5)
    with pytest.raises(parasafe.ConfigError, match="mode"):
        read_log(path)


def _calibration_file(tmp_path, **edits) -> Path:
    """A calibration file as `parasafe calibrate` writes it, with the lines ``edits`` (key = value) replaced."""
    cal = Calibration(
        "kalman",
        1.1,
        {"active_viscous": (1.2, 0.9, 1.0)},
        {},
        ThresholdSettings(floor=(2.0, 2.5, 0.3), accel_gain=(0.1, 0.1, 0.01), velocity_gain=(1.0, 1.0, 0.1)),
        10,
        ["a"],
        [1.0, 1.0, 0.1],
        [1.0, 1.0, 0.1],
        1.5,
    )
    lines = cal.to_toml().splitlines()
    for key, value in edits.items():
        lines = [f"{key} = {value}" if line.split(" = ")[0] == key else line for line in lines]
    path = tmp_path / "calibration.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def test_a_calibration_file_reads_back_and_a_bad_value_is_named(tmp_path):
    cal = read_calibration(_calibration_file(tmp_path))
    assert cal.friction_scale == {"active_viscous": (1.2, 0.9, 1.0)} and cal.thresholds.floor == (2.0, 2.5, 0.3)
    # a hand-edited file: a NaN or negative factor or threshold never reaches the controller
    for key, value in (
        ("active_viscous_scale", "[1.2, nan, 1]"),
        ("active_viscous_scale", "[1.2, -0.5, 1]"),
        ("active_viscous_scale", "[1.2, 1]"),
        ("floor", "[2, -1, 0.3]"),
        ("velocity_gain", "[1, nan, 0.1]"),
    ):
        with pytest.raises(ConfigError) as exc:
            read_calibration(_calibration_file(tmp_path, **{key: value}))
        assert key in exc.value.key and str(tmp_path) in str(exc.value), (key, value, exc.value)
