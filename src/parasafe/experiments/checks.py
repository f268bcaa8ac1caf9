"""Checks of a scenario before it runs: reject what cannot run, warn about what will not show what was asked.

Rejections raise ConfigError naming the scenario file, the key and its value (as written in the
file); warnings are one line each. The planned motion is checked with the kinematics only (no
physics): the inverse kinematics of the robot along the task, and the supervisor's own limits
(``Supervisor.state_violation`` with the controller's ``SupervisorSettings``), so that a motion
the supervisor would stop is refused before it starts.
"""

from __future__ import annotations

import numpy as np

from .. import _core
from ..control.core_config import supervisor_config
from ..control.supervisor import Fault, SupervisorSettings, core_trip_message
from ..control.trajectory import PlannedTrajectory
from ..errors import ConfigError, ParasafeError
from ..model.robot import Robot
from ..sim.builder import LINK_RADIUS, PLATFORM_COLLISION_RADIUS
from ..sim.placement import body_gaps
from .scenario import Scenario

# Radius (m) of a base joint's motor housing, as drawn by sim.builder: an obstacle overlapping it
# stands inside the robot's base.
BASE_JOINT_RADIUS = 0.04
PATH_CHECK_DT = 2e-3  # s between checked poses of the planned task
SPEED_REACHED = 0.99  # the task "reaches" the requested speed if its peak is within 1 % of it


def _pose(x: np.ndarray) -> str:
    return f"x = {x[0]:.4f} m, y = {x[1]:.4f} m, phi = {np.rad2deg(x[2]):.2f} deg"


def check_start(scenario: Scenario, robot: Robot) -> None:
    """The robot (the twin's geometry) can stand at motion.start."""
    try:
        robot.inverse_kinematics(scenario.start)
    except ParasafeError as exc:
        value = scenario.file_value("motion.start")
        raise ConfigError(scenario.source, "motion.start", value, f"the robot cannot stand there ({exc})") from None


def check_path(scenario: Scenario, robot: Robot, task: PlannedTrajectory, limits: SupervisorSettings) -> None:
    """Every pose of the planned task, every PATH_CHECK_DT s and at its end, has inverse
    kinematics and is inside the supervisor's limits (workspace, singularities, joint limits,
    chain distance), judged on ``robot`` (the controller's model, as the supervisor does)."""
    sup = _core.Supervisor(robot.core, supervisor_config(limits))
    times = np.append(np.arange(task.start_time, task.end_time, PATH_CHECK_DT), task.end_time)
    for t in times:
        x = task.at(t)[0]
        if t == task.start_time:
            key, where = "motion.start", "at motion.start"
        else:
            key = "motion.goal"
            where = "at the goal" if t == task.end_time else f"{t - task.start_time:.3f} s into the task, at {_pose(x)}"
        try:
            q = robot.inverse_kinematics(x)
            st = robot.update(q[0::3], np.zeros(3), x_guess=x)
        except ParasafeError as exc:
            problem = f"the planned motion leaves the workspace {where}: no inverse kinematics ({exc})"
            raise ConfigError(scenario.source, key, scenario.file_value(key), problem) from None
        fault, trip = sup.state_violation(st.core)
        if fault != _core.Fault.NONE:
            reason, message = Fault[fault.name], core_trip_message(trip)
            problem = f"the planned motion {where} is beyond the supervisor's limits ({reason}: {message})"
            raise ConfigError(scenario.source, key, scenario.file_value(key), problem)


def planned_peak_speed(task: PlannedTrajectory, dt: float = 1e-3) -> float:
    """m/s, the largest platform speed |xd_d[:2]| of the planned task (sampled every dt s)."""
    times = np.arange(task.start_time, task.end_time + dt, dt)
    return float(max((np.linalg.norm(task.at(t)[1][:2]) for t in times), default=0.0))


def speed_warnings(scenario: Scenario, task: PlannedTrajectory) -> list[str]:
    """A warning if the task's planned peak speed stays below motion.speed (path too short for
    the limits, or the rotation limits bind first)."""
    m = scenario.motion
    length = float(np.hypot(*(np.asarray(m.goal[:2]) - np.asarray(m.start[:2]))))
    if length == 0.0:
        return []  # a pure rotation: motion.speed does not apply
    peak = planned_peak_speed(task)
    if peak >= SPEED_REACHED * m.speed:
        return []
    return [
        f"motion.speed = {m.speed:g} m/s is not reached: the planned task peaks at {peak:.3f} m/s on its "
        f"{length:.3f} m path (max_acceleration {m.max_acceleration:g} m/s^2, max_jerk {m.max_jerk:g} m/s^3, "
        f"max_rotation_speed {m.max_rotation_speed:g} rad/s)"
    ]


def contact_warnings(scenario: Scenario, planned) -> list[str]:
    """A warning if the planned motion never touches the obstacle."""
    if planned.time_s is not None:
        return []
    ob = scenario.required_obstacle("the contact check")
    where = f"at [{ob.position[0]:g}, {ob.position[1]:g}] m" if ob.position is not None else f"placed at at = {ob.at:g}"
    return [f"the {ob.kind} obstacle {where} is never touched on the planned motion (the run has no contact)"]


def check_obstacle_position(scenario: Scenario, robot: Robot, position, radius: float) -> None:
    """Reject an explicit ``obstacle.position`` the robot cannot meet: inside (overlapping) a base
    joint's motor, or beyond any reach of the robot's bodies (every body of chain i stays within
    l1_i + l2_i + max(link radius, platform radius + platform collision radius) of base joint A_i).
    Raises ConfigError naming the file, ``obstacle.position`` and its value."""

    def rejected(problem: str) -> ConfigError:
        return ConfigError(scenario.source, "obstacle.position", scenario.file_value("obstacle.position"), problem)

    p = robot.params
    A = robot.base_joints()
    dist = np.linalg.norm(A - np.asarray(position, float), axis=1)
    for i in range(3):
        if dist[i] < BASE_JOINT_RADIUS + radius:
            raise rejected(
                f"inside the base: overlaps the base joint of chain {i + 1} at {np.round(A[i], 4).tolist()} m "
                f"(motor radius {BASE_JOINT_RADIUS} m + obstacle radius {radius} m)"
            )
    reach = p.l1 + p.l2 + np.maximum(LINK_RADIUS, p.platform_radius + PLATFORM_COLLISION_RADIUS)
    if np.all(dist - radius > reach):
        raise rejected(
            f"out of reach: {np.round(dist, 3).tolist()} m from the base joints, beyond the robot's "
            f"reach of {np.round(reach, 3).tolist()} m"
        )


def check_start_overlap(scenario: Scenario, robot: Robot, position, radius: float) -> None:
    """Reject an obstacle (explicit or placed on the motion) that overlaps a robot body at the
    start pose: the run would begin with the robot inside it (a clamped object placed where the
    elbow is more open than at the start, an object too large for the gap)."""
    gaps = body_gaps(robot, scenario.start, np.asarray(position, float), radius)
    inside = {b: g for b, g in gaps.items() if g < 0}
    if not inside:
        return
    ob = scenario.required_obstacle("the start-overlap check")
    what = ", ".join(f"{b} by {-g * 1e3:.1f} mm" for b, g in inside.items())
    if ob.position is not None:
        key, where = "obstacle.position", "the obstacle"
    else:
        key = "obstacle.at"
        where = f"the {'clamped object' if ob.kind == 'clamping' else 'obstacle'} placed at this fraction of the motion"
    raise ConfigError(
        scenario.source,
        key,
        scenario.file_value(key) if key == "obstacle.position" else ob.at,
        f"{where} overlaps {what} at the start pose (motion.start): the run would begin with the robot inside it",
    )
