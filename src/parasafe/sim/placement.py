"""Place an obstacle where a body of the robot passes during a planned motion, and check it.

Works on the kinematics only (no physics): the motion is the planned platform
trajectory, the robot follows it through inverse kinematics.
"""

from __future__ import annotations

import numpy as np

from ..control.trajectory import PlannedTrajectory
from ..errors import InputError
from ..model.geometry import point_segment_distance
from ..model.robot import Robot
from ..model.validation import as_number, as_vector, check_chain
from .builder import LINK_RADIUS, PLATFORM_COLLISION_RADIUS

CLEARANCE = 1e-4  # m: the obstacle starts just out of contact


def _pose(motion: PlannedTrajectory, at: float) -> tuple[np.ndarray, np.ndarray]:
    """Pose and velocity at fraction ``at`` of the motion's duration."""
    if not isinstance(motion, PlannedTrajectory):
        raise InputError(f"motion must be a PlannedTrajectory (control.trajectory), got {motion!r}")
    at = as_number(at, "at (fraction of the motion's duration)", low=0, high=1)
    p, v, _ = motion.at(motion.start_time + at * motion.duration)
    return p, v


def place_collision(
    robot: Robot,
    motion: PlannedTrajectory,
    body: str,
    radius: float,
    chain: int = 1,
    link: int = 1,
    s: float = 0.5,
    at: float = 0.5,
) -> np.ndarray:
    """Centre (2,) of an obstacle of ``radius`` that ``body`` ("platform" or "link") touches at
    fraction ``at`` of the motion's duration, approached along that body's velocity there."""
    radius = as_number(radius, "radius (m)", low=0, low_open=True)
    x, xd = _pose(motion, at)
    q = robot.inverse_kinematics(x)
    if body == "platform":
        v = xd[:2]
        if np.linalg.norm(v) < 1e-9:
            raise InputError(f"the platform does not move at at={at}; choose another fraction")
        n = v / np.linalg.norm(v)
        return x[:2] + (PLATFORM_COLLISION_RADIUS + radius + CLEARANCE) * n
    if body != "link":
        raise InputError(f"body must be 'platform' or 'link', got {body!r}")
    point = robot.contact_point(q, x, chain, link, s)
    v = robot.contact_jacobian(q, x, chain, link, s) @ xd
    if link == 1:
        axis = point - robot.base_joints()[chain - 1]
    else:
        axis = point - robot.elbows(q)[chain - 1]
    if np.linalg.norm(axis) < 1e-9:  # s = 0: use the whole link's direction
        tip = robot.contact_point(q, x, chain, link, 1.0)
        axis = tip - point
    axis = axis / np.linalg.norm(axis)
    normal = np.array([-axis[1], axis[0]])
    vn = float(normal @ v)
    if abs(vn) < 1e-6:
        raise InputError(
            f"chain {chain} link {link} at s={s} moves along its own axis at at={at}; no obstacle can be hit there"
        )
    return point + np.sign(vn) * (LINK_RADIUS + radius + CLEARANCE) * normal


def place_clamping(
    robot: Robot, motion: PlannedTrajectory, chain: int, radius: float, at: float = 0.5
) -> tuple[np.ndarray, np.ndarray]:
    """(centre (2,), pad directions (2, 2)) of an object in the elbow wedge of ``chain`` that link 1
    and link 2 both touch at fraction ``at`` of the motion: the centre is at distance
    (radius + link radius) from both link axes; the pads face link 1 and link 2."""
    chain = check_chain(chain)
    radius = as_number(radius, "radius (m)", low=0, low_open=True)
    x, _ = _pose(motion, at)
    q = robot.inverse_kinematics(x)
    A = robot.base_joints()[chain - 1]
    B = robot.elbows(q)[chain - 1]
    C = robot.coupling_joints(q)[chain - 1]
    e1, e2 = (A - B) / np.linalg.norm(A - B), (C - B) / np.linalg.norm(C - B)
    # inward normals of the two link axes (pointing into the wedge between them)
    n1 = np.array([-e1[1], e1[0]])
    n1 = n1 if n1 @ e2 > 0 else -n1
    n2 = np.array([-e2[1], e2[0]])
    n2 = n2 if n2 @ e1 > 0 else -n2
    r = radius + LINK_RADIUS + CLEARANCE
    return B + np.linalg.solve(np.array([n1, n2]), np.array([r, r])), np.array([-n1, -n2])


def elbow_closing_goal(robot: Robot, start: np.ndarray, chain: int, length: float) -> np.ndarray:
    """(3,) the goal of a straight platform translation of ``length`` (m) from ``start`` that closes
    chain ``chain``'s elbow while its link 1 stays nearly still: the direction in the null space of
    the qa row of J_qx at the start (qa does not move, to first order), signed so that qp grows. An
    object against link 1 is then squeezed by link 2 (a clamping)."""
    chain = check_chain(chain)
    start = as_vector(start, 3, "start pose [x m, y m, phi rad]")
    J = robot.jacobian_q_x(robot.inverse_kinematics(start), start)
    a, p = J[3 * (chain - 1), :2], J[3 * (chain - 1) + 1, :2]
    d = np.array([-a[1], a[0]]) / np.linalg.norm(a)
    if p @ d < 0:
        d = -d
    return start + as_number(length, "length (m)", low=0, low_open=True) * np.array([d[0], d[1], 0.0])


def body_gaps(robot: Robot, x: np.ndarray, centre: np.ndarray, radius: float) -> dict[str, float]:
    """Surface gap (m, negative = overlap) between an obstacle (centre (2,) m, radius m) and every
    robot body at pose x (3,): the platform disc and each link's capsule."""
    x = as_vector(x, 3, "x")
    centre = as_vector(centre, 2, "centre (m)")
    radius = as_number(radius, "radius (m)", low=0, low_open=True)
    q = robot.inverse_kinematics(x)
    A, B, C = robot.base_joints(), robot.elbows(q), robot.coupling_joints(q)
    gaps = {"platform": float(np.linalg.norm(centre - x[:2]) - PLATFORM_COLLISION_RADIUS - radius)}
    for i in range(3):
        gaps[f"chain{i + 1}_link1"] = point_segment_distance(centre, A[i], B[i]) - LINK_RADIUS - radius
        gaps[f"chain{i + 1}_link2"] = point_segment_distance(centre, B[i], C[i]) - LINK_RADIUS - radius
    return gaps


def first_contact(robot: Robot, motion: PlannedTrajectory, centre, radius: float, dt: float = 1e-3):
    """(time (s), [bodies touching]) of the first contact along the motion, sampled every dt (s),
    or (None, []) if none."""
    centre = as_vector(centre, 2, "centre (m)")
    dt = as_number(dt, "dt (s)", low=0, low_open=True)
    if not isinstance(motion, PlannedTrajectory):
        raise InputError(f"motion must be a PlannedTrajectory (control.trajectory), got {motion!r}")
    t = motion.start_time
    while t <= motion.start_time + motion.duration + dt:
        touching = [b for b, g in body_gaps(robot, motion.at(t)[0], centre, radius).items() if g <= 0]
        if touching:
            return t, touching
        t += dt
    return None, []
