"""ISO/TS 15066 speed limiting of a planned task (``[motion] body_region``): every robot point at or
below the Annex A.3.2 permitted speed, checked here with the physics written out: the point's
reflected mass along its velocity 1 / (n^T J_c M_x^-1 J_c^T n), the reduced mass with the region's
effective mass, v_max = F_transient / sqrt(mu k) with the region's figures read from the shipped
table, on denser points than the cap itself watches."""

from __future__ import annotations

import tomllib
from pathlib import Path

import numpy as np
import pytest

import parasafe
from parasafe.experiments.build import build, plan_task
from parasafe.experiments.scenario import load_scenario
from parasafe.model.robot import Robot
from parasafe.sim.builder import PLATFORM_COLLISION_RADIUS

TABLE = tomllib.loads((Path(parasafe.__file__).parent / "data" / "iso_ts_15066.toml").read_text())


def largest_share(robot: Robot, task, region: str) -> float:
    """max over the task (every 1 ms) and the robot's points (72 on the platform's rim, 21 along each
    link) of the point's speed over its permitted speed."""
    r = TABLE[region]
    F, k, m_H = r["transient_N"], r["spring_N_per_mm"] * 1e3, r["effective_mass_kg"]
    worst = 0.0
    for t in np.arange(task.start_time, task.end_time, 1e-3):
        x, xd, _ = task.at(t)
        q = robot.inverse_kinematics(x)
        M_inv = np.linalg.inv(robot.mass_matrix(q, x))
        Js = []
        for a in np.linspace(0, 2 * np.pi, 72, endpoint=False):  # the rim, in the platform frame
            Js.append(robot.platform_point_jacobian(x, PLATFORM_COLLISION_RADIUS * np.array([np.cos(a), np.sin(a)])))
        for chain in (1, 2, 3):
            for link in (1, 2):  # a point's velocity on a rigid link is affine in its place s along it
                J0, J1 = (robot.contact_jacobian(q, x, chain, link, s) for s in (0.0, 1.0))
                Js += [J0 + s * (J1 - J0) for s in np.linspace(0.05, 1.0, 20)]
        for J in Js:
            v = J @ xd
            speed = np.linalg.norm(v)
            if speed < 1e-9:
                continue
            g = J.T @ (v / speed)
            m_R = 1.0 / (g @ M_inv @ g)
            mu = m_R * m_H / (m_R + m_H)
            worst = max(worst, speed / (F / np.sqrt(mu * k)))
    return worst


@pytest.mark.slow
def test_a_capped_task_keeps_every_point_at_or_below_the_permitted_speed():
    """The shipped 1.5 m/s lower-arm collision names the lower arm: uncapped, the platform's rim would
    move at up to 1.09 of its permitted speed; capped, no point exceeds it, and the cap costs no more
    than 2 % of the permitted speed (it aims 0.995 of it)."""
    sc = load_scenario("lower_arm_collision_1.5")
    assert sc.motion.body_region == "lower_arm_wrist"
    robot = parasafe.load_robot()
    uncapped = sc.replace(motion={"body_region": None}).motion.plan()
    assert largest_share(robot, uncapped, "lower_arm_wrist") > 1.05
    task, cap = plan_task(sc, robot)
    assert cap is not None and cap.capped and cap.share > 1.05
    share = largest_share(robot, task, "lower_arm_wrist")
    assert 0.98 < share <= 1.0, share
    assert cap.speed_m_s == pytest.approx(1.5 * cap.factor) and cap.speed_m_s < 1.5


def test_a_task_within_the_permitted_speed_is_not_capped():
    """At 1.0 m/s the lower arm permits every point's speed (1.39 m/s for the platform's ~4 kg): the
    task is the one planned without a body region."""
    sc = load_scenario("lower_arm_collision_1.0")
    task, cap = plan_task(sc, parasafe.load_robot())
    assert cap is not None and not cap.capped and cap.share < 0.8 and cap.factor == 1.0
    free = sc.replace(motion={"body_region": None}).motion.plan()
    assert task.duration == free.duration and np.allclose(task.at(0.3)[1], free.at(0.3)[1])


def test_the_cap_says_so_in_a_warning_line_and_in_the_metrics():
    setup = build(load_scenario("lower_arm_collision_1.5"), warn=False)
    lines = [w for w in setup.warnings if "body_region" in w]
    assert len(lines) == 1 and "\n" not in lines[0] and "capped from 1.5 to" in lines[0]
    assert setup.speed_cap is not None and setup.speed_cap.as_dict()["capped"] is True


def test_a_region_without_transient_contact_cannot_be_capped_for():
    """ISO/TS 15066 permits no transient contact with the face: no speed limit makes one acceptable."""
    sc = load_scenario("lower_arm_collision_1.0").replace(motion={"body_region": "face"})
    with pytest.raises(parasafe.ConfigError, match="motion.body_region.*no transient contact"):
        plan_task(sc, parasafe.load_robot())
