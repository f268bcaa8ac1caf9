"""The typed scenario spec (SI, converted once at load), the one build path and the checks before running."""

from __future__ import annotations

import logging
import math
import shutil

import numpy as np
import pytest

import parasafe
from parasafe.control.supervisor import SupervisorSettings
from parasafe.experiments.build import (
    build,
    controller_settings,
    make_twin,
    obstacle_model,
    place_obstacle,
    robot_models,
    robot_params,
)
from parasafe.experiments.checks import planned_peak_speed
from parasafe.experiments.run import run
from parasafe.experiments.scenario import library, load_scenario, scenario_from_dict
from parasafe.model.params import default_robot_path
from parasafe.model.robot import Robot
from parasafe.sim.runner import ClosedLoop

DEG = math.pi / 180.0


# ------------------------------------------------------------------ units, converted once
def test_file_units_become_si_once_and_replace_takes_file_units():
    sc = scenario_from_dict(
        {
            "motion": {"start": [0.01, -0.05, 30.0], "goal": [0.0, 0.1, -12.0], "max_rotation_speed": 2.0},
            "obstacle": {"stiffness": 12.5, "anchor_stiffness": 40.0},
            "controller": {"stiffness": [1.5, 3.0, 60.0], "reaction": {"stiffness": 0.25, "opening_angle": 8.0}},
        }
    )
    assert sc.start == pytest.approx([0.01, -0.05, 30.0 * DEG])  # phi: deg in the file, rad in the API
    assert sc.goal[2] == pytest.approx(-12.0 * DEG)
    assert sc.motion.max_rotation_speed == 2.0  # rad/s in both
    assert sc.obstacle.stiffness == pytest.approx(12.5e3) and sc.obstacle.anchor_stiffness == pytest.approx(40e3)
    assert sc.controller.reaction.opening_angle == pytest.approx(8.0 * DEG)
    # the one mapping to the controller: N/m, Nm/rad, rad
    cs = controller_settings(sc)
    assert cs.stiffness == pytest.approx((1500.0, 3000.0, 60.0))
    assert cs.reaction.stiffness == pytest.approx(250.0) and cs.reaction.opening_angle == pytest.approx(8.0 * DEG)
    # replace works in file units and validates again; the file form is kept as written
    sc2 = sc.replace({"motion": {"goal": [0.0, 0.1, 45.0]}, "controller.reaction.stiffness": 2.0})
    assert sc2.goal[2] == pytest.approx(45.0 * DEG) and sc2.controller.reaction.stiffness == pytest.approx(2000.0)
    assert sc2.raw["motion"]["goal"] == [0.0, 0.1, 45.0] and sc2.raw["controller"]["reaction"]["stiffness"] == 2.0
    assert sc2.start == pytest.approx(sc.start)  # untouched keys unchanged
    with pytest.raises(parasafe.ConfigError, match="reaction.stiffness"):
        sc.replace({"controller.reaction.stiffness": -1.0})
    # the file form reads back to the same spec
    assert scenario_from_dict(sc.as_dict()) == sc
    assert sc.replace() == sc


def test_every_shipped_scenario_round_trips_through_its_file_form():
    for name in library():
        sc = load_scenario(name)
        again = scenario_from_dict(sc.as_dict(), source=sc.source, base_dir=sc.base_dir)
        assert again == sc, name


def test_default_controller_settings_are_the_controllers_own_defaults():
    """A scenario without [controller] keys runs the controller's own default numbers."""
    import dataclasses

    from parasafe.control.controller import ControllerSettings
    from parasafe.control.estimators import default_thresholds, resolve_kind

    cs, default = controller_settings(scenario_from_dict({})), ControllerSettings()
    assert cs.stiffness == pytest.approx(default.stiffness)
    # the controller's "auto" estimator is decided by the sensors; the twin carries a platform IMU
    kind = resolve_kind(default.estimator.kind, has_imu=True)
    assert cs.estimator == dataclasses.replace(default.estimator, kind=kind)
    assert cs.detection.thresholds == (default.detection.thresholds or default_thresholds(kind))
    for field in ("stiffness", "distance", "opening_angle", "start_from", "limits", "persist_s"):
        assert getattr(cs.reaction, field) == pytest.approx(getattr(default.reaction, field)), field
    assert cs.supervisor == default.supervisor


# ------------------------------------------------------------------ robot path relative to the scenario file
def test_robot_path_is_relative_to_the_scenario_file(tmp_path, monkeypatch):
    sub = tmp_path / "bench"
    sub.mkdir()
    shutil.copy(default_robot_path(), sub / "my_robot.toml")
    (sub / "s.toml").write_text('robot = "my_robot.toml"\n[controller.reaction]\nstrategy = "retraction"\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    sc = load_scenario(sub / "s.toml")
    assert sc.robot_file == sub / "my_robot.toml"
    assert robot_params(sc).source == str(sub / "my_robot.toml")
    (sub / "bad.toml").write_text('robot = "nowhere/my_robot.toml"\n')
    with pytest.raises(parasafe.ConfigError) as exc:
        load_scenario(sub / "bad.toml")
    assert exc.value.key == "robot" and exc.value.value == "nowhere/my_robot.toml"


# ------------------------------------------------------------------ rejected before running
def test_clamped_object_overlapping_the_robot_at_the_start_is_refused():
    """The elbow-closing motion of clamping_chain1 run backwards opens the elbow: the hand placed at
    half of it overlaps both links at the start. Built anyway (the pieces of the build path, without
    its check), the twin presses on it with tens of newtons in its first millisecond."""
    raw = {
        "motion": {"start": [0.1016, -0.0639, 0.0], "goal": [0.0, 0.0, 0.0], "speed": 0.05},
        "obstacle": {"kind": "clamping", "chain": 1, "at": 0.5},
        "controller": {"reaction": {"strategy": "retraction"}},
    }
    sc = scenario_from_dict(raw, source="reversed.toml")
    with pytest.raises(parasafe.ConfigError) as exc:
        build(sc)
    e = exc.value
    assert (e.file, e.key, e.value) == ("reversed.toml", "obstacle.at", 0.5)
    assert "chain1_link1" in e.problem and "start pose" in e.problem and "\n" not in str(e)
    true, _ = robot_models(sc)
    pos, pads = place_obstacle(sc, Robot(true), sc.motion.plan())
    twin = make_twin(sc, true, [obstacle_model(sc.obstacle, pos, pads)])
    twin.step(np.zeros(3))
    assert twin.contact().force[0] > 10.0
    # the shipped (elbow-closing) direction is accepted
    build(sc.replace(motion={"start": [0.0, 0.0, 0.0], "goal": [0.1016, -0.0639, 0.0]}), warn=False)


@pytest.mark.parametrize("goal", [[3.0, 0.0, 0.0], [0.0, 0.3, 0.0], [0.0, 0.0, 60.0]])
def test_a_task_beyond_the_workspace_is_refused_naming_the_goal(goal):
    sc = scenario_from_dict(
        {"motion": {"goal": goal}, "controller": {"reaction": {"strategy": "retraction"}}}, source="far.toml"
    )
    with pytest.raises(parasafe.ConfigError) as exc:
        build(sc)
    assert exc.value.key == "motion.goal" and exc.value.value == goal
    assert "\n" not in str(exc.value)


def test_the_workspace_check_uses_the_supervisors_limit():
    """Goals just inside and just outside the supervisor's |y| limit: accepted, refused."""
    lim = SupervisorSettings().workspace_xy
    base = {"motion": {"start": [0.0, 0.0, 0.0]}, "controller": {"reaction": {"strategy": "retraction"}}}
    build(scenario_from_dict({**base, "motion": {"start": [0, 0, 0], "goal": [0.0, lim - 0.005, 0.0]}}), warn=False)
    with pytest.raises(parasafe.ConfigError, match="workspace_limit"):
        build(scenario_from_dict({**base, "motion": {"start": [0, 0, 0], "goal": [0.0, lim + 0.005, 0.0]}}))


# ------------------------------------------------------------------ warned before running
def test_a_never_touched_obstacle_warns_and_its_iso_check_says_not_touched(caplog):
    sc = scenario_from_dict(
        {
            "name": "far_obstacle",
            "duration": 0.3,
            "motion": {"speed": 0.4},
            "obstacle": {"position": [-0.6, 0.0]},
            "controller": {"reaction": {"strategy": "retraction"}},
        }
    )
    with caplog.at_level(logging.WARNING, logger="parasafe"):
        res = run(sc)
    warned = [r.getMessage() for r in caplog.records if "never touched" in r.getMessage()]
    assert len(warned) == 1 and warned[0].startswith("far_obstacle: ") and "\n" not in warned[0]
    m = res.metrics
    assert m.contact_start_s is None and m.obstacle.planned_first_contact_s is None
    assert m.iso_ts_15066.status == "not touched" and m.iso_ts_15066.ok is None
    assert any("never touched" in w for w in m.warnings)


def test_an_unreachable_speed_warns_once_with_the_reached_peak(caplog):
    """1.5 m/s on the default 0.25 m path: speeding up to v and braking again takes
    v (v/a + a/j) of path with the default limits, more than 0.25 m; the warning gives the peak."""
    sc = scenario_from_dict({"motion": {"speed": 1.5}, "controller": {"reaction": {"strategy": "retraction"}}})
    m = sc.motion
    assert m.speed * (m.speed / m.max_acceleration + m.max_acceleration / m.max_jerk) > 0.25
    with caplog.at_level(logging.WARNING, logger="parasafe"):
        setup = build(sc)
    peak = planned_peak_speed(setup.task)
    assert peak < 0.99 * 1.5
    warned = [r.getMessage() for r in caplog.records if "not reached" in r.getMessage()]
    assert len(warned) == 1 and f"{peak:.3f} m/s" in warned[0]
    # a path long enough: no warning
    long = sc.replace(motion={"start": [0.0, -0.2, 0.0], "goal": [0.0, 0.2, 0.0]})
    assert build(long, warn=False).warnings == []


@pytest.mark.slow
def test_a_1_2_m_s_task_reaches_90_percent_of_it():
    """A 1.2 m/s task on a 0.4 m path reaches >= 90 % of the requested speed on the twin
    (the default limits reach it after 0.6 (0.1 + 0.06) = 0.096 m)."""
    sc = scenario_from_dict(
        {
            "duration": 0.7,
            "motion": {"start": [0.0, -0.2, 0.0], "goal": [0.0, 0.2, 0.0], "speed": 1.2},
            "controller": {"reaction": {"strategy": "retraction"}},
        }
    )
    m = run(sc).metrics
    assert m.warnings == ()
    assert m.peak_speed_m_s >= 0.9 * 1.2 and m.requested_speed_m_s == 1.2


# ------------------------------------------------------------------ one closed loop
def test_viewer_bench_and_runner_step_the_same_loop():
    """Setup.run, ClosedLoop.step (the bench) and the viewer's LiveRun give the same motion."""
    from parasafe.viz.viewer import LiveRun

    sc = load_scenario("platform_collision_0.25").replace(duration=0.05)
    a = build(sc, warn=False)
    log = a.run().log
    b = build(sc, warn=False).loop()
    for _ in range(50):
        b.step()
    live = LiveRun(sc, report=None)
    live.advance(0.05 - 1e-9, max_cycles=50)
    np.testing.assert_array_equal(a.twin.true_x(), b.twin.true_x())
    np.testing.assert_array_equal(a.twin.true_x(), live.twin.true_x())
    assert isinstance(b, ClosedLoop) and len(log["t"]) == 50


@pytest.mark.slow
def test_contact_point_speed_is_the_touched_points_velocity():
    """At the first contact of a link collision, the logged velocity of the touched point equals the
    finite difference of that material point's position over the neighbouring cycles (its fraction s
    along the link is fixed; the poses are the twin's true ones)."""
    sc = load_scenario("link2_collision_chain1_0.4")
    t_plan = build(sc, warn=False).planned.time_s
    res = run(sc.replace({"duration": round(t_plan + 0.02, 3), "controller.reaction.strategy": "none"}))
    log, m = res.log, res.metrics
    assert m.contact_body == "chain1_link2"
    robot = Robot(robot_models(sc)[0])
    k = int(np.searchsorted(log["t"], m.contact_start_s))
    q = robot.inverse_kinematics(log["x"][k])
    B, C = robot.elbows(q)[0], robot.coupling_joints(q)[0]
    s = float((log["contact_point"] - B) @ (C - B) / ((C - B) @ (C - B)))

    def point(i):
        qi = robot.inverse_kinematics(log["x"][i])
        return robot.contact_point(qi, log["x"][i], 1, 2, s)

    v_fd = (point(k + 1) - point(k - 1)) / (log["t"][k + 1] - log["t"][k - 1])
    np.testing.assert_allclose(log["contact_point_velocity"], v_fd, rtol=0.03, atol=2e-3)
    assert m.contact_point_speed_m_s == pytest.approx(np.linalg.norm(v_fd), rel=0.03)
    # the platform moves at the task's speed there; the point on link 2 at a different one
    assert m.peak_speed_m_s == pytest.approx(0.4, rel=0.1)


@pytest.mark.parametrize(
    "strategy, classifier, expected",
    [
        ("auto", "auto", "fnn"),  # Algorithm 1: the networks decide
        ("structure_opening", "auto", "oracle"),  # forced: the scenario's own chain
        ("retraction+structure_opening", "auto", "oracle"),
        ("structure_opening", "default", "fnn"),  # asked for explicitly
        ("retraction", "auto", None),  # needs no chain: no classifier at all
    ],
)
def test_a_forced_strategy_opens_the_scenarios_chain_unless_the_classifier_is_asked_for(strategy, classifier, expected):
    from parasafe.experiments.build import make_controller, robot_models

    sc = load_scenario("clamping_chain2_0.05").replace(
        {"controller.reaction.strategy": strategy, "classifier": classifier}
    )
    _, nominal = robot_models(sc)
    from parasafe.control.trajectory import hold

    ctl = make_controller(sc, parasafe.Robot(nominal), hold(sc.motion.start))
    clf = ctl.classifier
    if expected is None:
        assert clf is None
    elif expected == "oracle":
        assert clf.name == "oracle" and clf.chain == 2
    else:
        assert clf.name.startswith("fnn")
