"""Elbow opening: the platform step that opens a clamped chain's elbow with the whole pose, both links
moving away from the object.

The paper's structure opening (eq. 17-20) turns the platform only; on the bench |d qp_i / d phi|
<= 0.2 rad/rad, so 5 deg of rotation open the elbow by less than 1 deg, while link 1 turns by
about as much and may press harder on the object. The clamping angle q_cl,i = pi - qp_i depends
on all three platform coordinates (``contact.clamping.clamping_angle_gradient``: g = d q_cl,i /
d x, the negated qp_i row of J_qx). The step here is the shortest platform step dx that

    opens the elbow:                       g . dx >= dq                      (the stated angle)
    moves each link's face off the object: -n_k . J_P(k, l) dx >= c            for link k = 1, 2
                                            and l in ``LEVERS`` (m from the elbow)

with n_k the normal of link k pointing into the elbow (towards the other link) and J_P(k, l)
the Jacobian (eq. 3b) of the point of link k at l from the elbow. Opening the angle alone is not
enough: turning link 1 away moves the elbow, and with it link 2's face *towards* an object in the
elbow (by l1 dqa_i cos q_cl,i: 13 mm for 2.5 deg of link 1 at a 58 deg elbow, measured as 54 N
on a fixed hand). A rigid link's normal speed is linear along it, so the two levers bound the
whole stretch between them: the object may sit anywhere there.

The metric |dx|_W, W = diag(1, 1, r_p^2), measures a rotation by how far it moves the coupling
joints (platform radius r_p), so metres and radians combine. The quadratic programme is solved
exactly by enumerating active sets (at most three of the five constraints bind in 3-D: every
feasible candidate is a minimum-norm solution of some of them, the optimum is the shortest
feasible one). The step is built from such solutions in increments of ``INCREMENT`` (2 deg) of opening,
each at the pose reached, and the straight path to the target is checked against the
supervisor's limits (``Margins``); a step that would leave them is halved until it does not.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from itertools import combinations

import numpy as np

from ..errors import ParasafeError
from ..model.robot import Robot
from .clamping import clamping_angle_gradient

PATH_SAMPLES = 4  # points checked along the straight path to the target (the target included)
MAX_HALVINGS = 6  # a step halved this often (1/64 of dq) and still outside the limits: no step
INCREMENT = np.deg2rad(2.0)  # rad of opening per linearised increment of the step
# m from the elbow: the stretch of both links where the object may sit. An object of radius r
# touches the links of an elbow with clamping angle q_cl at (r + link radius) / tan(q_cl / 2) from
# it: 5 cm for an 8 mm finger in a 58 deg elbow, 7 cm for a 40 mm hand, 15 cm for a 55 mm one.
LEVERS = (0.05, 0.15)


@dataclass(frozen=True)
class Margins:
    """The limits a reaction must stay inside: the supervisor's trip values
    (``control.settings.SupervisorSettings.margins()`` makes them)."""

    type1_min: float  # |sin qp_i| of every chain
    type2_min: float  # normalised type-II measure
    joint_limit_margin: float  # rad inside the active joint limits
    workspace_xy: float  # m, |x|, |y|
    workspace_phi: float  # rad, |phi|
    chain_distance_min: float  # m between links of different chains

    def with_room(self) -> Margins:
        """These limits tightened by room for the tracking error of a fast reaction (a target right at
        a limit trips the supervisor when the robot overshoots it): 90 % of the workspace, 3 deg
        more joint margin, 25 % more singularity distance, 1 cm more between chains."""
        return Margins(
            type1_min=1.25 * self.type1_min,
            type2_min=1.25 * self.type2_min,
            joint_limit_margin=self.joint_limit_margin + np.deg2rad(3.0),
            workspace_xy=0.9 * self.workspace_xy,
            workspace_phi=0.9 * self.workspace_phi,
            chain_distance_min=self.chain_distance_min + 0.01,
        )


@dataclass
class OpeningStep:
    """The result: ``target`` None when no step within the limits opens the elbow."""

    target: np.ndarray | None  # (3,) platform pose
    opening: float  # rad, exact q_cl,i(target) - q_cl,i(now)
    link1_away: float  # rad, how far link 1 turns away from the object about its base joint (exact)
    notes: list[str] = field(default_factory=list)


def _min_norm(rows: np.ndarray, rhs: np.ndarray, w: np.ndarray) -> np.ndarray:
    """argmin |dx|_W subject to rows dx = rhs (W = diag(w)): dx = W^-1 R^T (R W^-1 R^T)^-1 rhs."""
    Rw = rows / w
    return Rw.T @ np.linalg.solve(rows @ Rw.T, rhs)


def min_norm_with_inequalities(rows: np.ndarray, rhs: np.ndarray, w: np.ndarray) -> np.ndarray | None:
    """argmin |dx|_W subject to rows dx >= rhs (rows (m, 3)), by active-set enumeration; None if no
    subset of at most three constraints gives a feasible point."""
    best, best_norm = None, np.inf
    m = len(rows)
    for k in range(1, min(3, m) + 1):
        for S in combinations(range(m), k):
            R = rows[list(S)]
            if np.linalg.matrix_rank(R) < k:
                continue
            dx = _min_norm(R, rhs[list(S)], w)
            norm = float(dx @ (w * dx))
            if norm < best_norm and np.all(rows @ dx >= rhs - 1e-12 * (1.0 + np.abs(rhs))):
                best, best_norm = dx, norm
    return best


def constraints(
    robot: Robot, q: np.ndarray, x: np.ndarray, chain: int, angle: float, clearance: float
) -> tuple[np.ndarray, np.ndarray]:
    """(rows (5, 3), rhs (5,)) of the linearised step at (q, x): the opening, then each link's face
    at each lever (module docstring)."""
    J = robot.jacobian_q_x(q, x)
    i = chain - 1
    A, B, C = robot.base_joints()[i], robot.elbows(q)[i], robot.coupling_joints(q)[i]
    l1, l2 = float(np.linalg.norm(A - B)), float(np.linalg.norm(C - B))
    e1, e2 = (A - B) / l1, (C - B) / l2
    cross = e1[0] * e2[1] - e1[1] * e2[0]
    n1 = np.sign(cross) * np.array([-e1[1], e1[0]])  # into the elbow: towards link 2
    n2 = -np.sign(cross) * np.array([-e2[1], e2[0]])  # into the elbow: towards link 1
    rows, rhs = [clamping_angle_gradient(J, chain)], [angle]
    for link, n, length in ((1, n1, l1), (2, n2, l2)):
        for lever in LEVERS:
            s = 1.0 - lever / length if link == 1 else lever / length
            rows.append(-(n @ robot.contact_jacobian(q, x, chain, link, s)))  # eq. (3b)
            rhs.append(clearance)
    return np.array(rows), np.array(rhs)


def linear_step(
    robot: Robot, q: np.ndarray, x: np.ndarray, chain: int, angle: float, clearance: float, w: np.ndarray
) -> np.ndarray | None:
    """dx (3,) of the linearised problem at (q, x), or None if its constraints cannot all be met."""
    rows, rhs = constraints(robot, q, x, chain, angle, clearance)
    return min_norm_with_inequalities(rows, rhs, w)


def within(robot: Robot, x: np.ndarray, m: Margins) -> str | None:
    """None when pose x is inside every limit of ``m``, else what it violates (the supervisor's
    measures, control.supervisor.check_state)."""
    if abs(x[0]) > m.workspace_xy or abs(x[1]) > m.workspace_xy or abs(x[2]) > m.workspace_phi:
        return "workspace"
    try:
        q = robot.inverse_kinematics(x)
    except ParasafeError:
        return "no inverse kinematics"
    if np.any(robot.active_limit_margin(q) < m.joint_limit_margin):
        return "joint limit"
    if robot.type1_measure(q).min() < m.type1_min:
        return "type-I singularity"
    if robot.type2_measure(q, x) < m.type2_min:
        return "type-II singularity"
    if robot.chain_distance(q) < m.chain_distance_min:
        return "self-collision"
    return None


def _followed_step(
    robot: Robot, x: np.ndarray, chain: int, angle: float, clearance: float, w: np.ndarray
) -> np.ndarray:
    """The step built in increments of at most INCREMENT of opening, each the linear solution at the
    pose reached so far (on this bench a 5 deg opening takes 10-15 deg of rotation, over which the
    first-order solution is off by a factor of two). Raises ParasafeError off the workspace or
    where the constraints cannot be met."""
    xi = np.array(x, float)
    q0 = robot.inverse_kinematics(xi)
    whole = linear_step(robot, q0, xi, chain, angle, clearance, w)
    if whole is None:
        raise ParasafeError("no step opens the elbow with both links moving off the object")
    # as many increments as the whole step opens the elbow (the faces may ask for more than dq)
    opening = float(clamping_angle_gradient(robot.jacobian_q_x(q0, xi), chain) @ whole)
    n = max(1, int(np.ceil(max(angle, opening) / INCREMENT)))
    for _ in range(n):
        dx = linear_step(robot, robot.inverse_kinematics(xi), xi, chain, angle / n, clearance / n, w)
        if dx is None:
            raise ParasafeError("no step opens the elbow with both links moving off the object")
        xi = xi + dx
    return xi - x


def opening_step(
    robot: Robot,
    q: np.ndarray,
    x: np.ndarray,
    chain: int,
    angle: float,
    clearance: float,
    margins: Margins,
) -> OpeningStep:
    """The platform pose that opens chain ``chain``'s (1..3) clamping angle by at least ``angle``
    (rad > 0) from the configuration (q, x), each link's face between the levers moving off the
    object by at least ``clearance`` (m), on a straight path inside ``margins`` with
    room (``Margins.with_room``)."""
    q, x = np.asarray(q, float), np.asarray(x, float)
    margins = margins.with_room()
    i = chain - 1
    r_p = float(np.mean(robot.params.platform_radius))
    w = np.array([1.0, 1.0, r_p**2])
    sign = np.sign(np.sin(q[3 * i + 1]))
    notes: list[str] = []
    for _ in range(MAX_HALVINGS + 1):
        bad: str | None  # why the step is refused, None: it is not
        try:
            dx = _followed_step(robot, x, chain, angle, clearance, w)
        except ParasafeError as exc:
            bad = str(exc) if "both links" in str(exc) else "no inverse kinematics"
        else:
            bad = next(
                (
                    why
                    for s in np.linspace(1.0, 1.0 / PATH_SAMPLES, PATH_SAMPLES)
                    if (why := within(robot, x + s * dx, margins))
                ),
                None,
            )
        if bad is None:
            target = x + dx
            q1 = robot.inverse_kinematics(target)
            opened = (np.pi - q1[3 * i + 1]) - (np.pi - q[3 * i + 1])
            return OpeningStep(target, float(opened), float(-sign * (q1[3 * i] - q[3 * i])), notes)
        notes.append(f"elbow opening by {np.rad2deg(angle):.2f} deg leaves the limits ({bad}): halved")
        angle, clearance = 0.5 * angle, 0.5 * clearance
    return OpeningStep(None, 0.0, 0.0, notes + ["no elbow opening inside the limits"])
