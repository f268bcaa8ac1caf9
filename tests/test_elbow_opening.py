"""The elbow-opening step (contact.elbow_opening): it opens the clamped chain's elbow by the asked angle
with the whole platform pose, link 1 turning away from the object, inside the supervisor's limits."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from helpers import central_difference
from parasafe.contact.clamping import clamping_angle_gradient
from parasafe.contact.elbow_opening import LEVERS, constraints, linear_step, opening_step, within
from parasafe.control.settings import ReactionSettings, SupervisorSettings

MARGINS = SupervisorSettings().margins()  # the supervisor's limits (|phi| <= 40 deg)
CLEARANCE = ReactionSettings().clearance


def test_clamping_angle_gradient_matches_finite_differences(robot, poses):
    """d q_cl,i / d x over all three platform coordinates against central differences of
    pi - qp_i(IK(x)), every chain."""
    for x, q in poses[:25]:
        J = robot.jacobian_q_x(q, x)
        fd = central_difference(lambda xx: np.pi - robot.inverse_kinematics(xx)[1::3], x, h=1e-7)
        for chain in (1, 2, 3):
            np.testing.assert_allclose(clamping_angle_gradient(J, chain), fd[chain - 1], rtol=1e-5, atol=1e-6)


def _faces(robot, q, chain):
    """Per link, the points at the levers from the elbow and the normal pointing into the elbow."""
    A, B = robot.base_joints()[chain - 1], robot.elbows(q)[chain - 1]
    C = robot.coupling_joints(q)[chain - 1]
    e1, e2 = (A - B) / np.linalg.norm(A - B), (C - B) / np.linalg.norm(C - B)
    cross = e1[0] * e2[1] - e1[1] * e2[0]
    n1 = np.sign(cross) * np.array([-e1[1], e1[0]])
    n2 = -np.sign(cross) * np.array([-e2[1], e2[0]])
    return [(B + lever * e, n) for e, n in ((e1, n1), (e2, n2)) for lever in LEVERS]


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_the_opening_step_increases_q_cl_and_moves_both_links_off_the_object(robot, poses, chain):
    """From every pose where a step fits the limits: the exact clamping angle at the target grows by
    at least the asked 5 deg, link 1 turns away from the object about its base joint, the faces of
    link 1 and link 2 between 3 and 15 cm from the elbow move off an object that stays where it was
    (the points they held move out of the elbow along its normals), and the target is inside the
    supervisor's limits."""
    angle = np.deg2rad(5.0)
    m = MARGINS
    done = 0
    for x, q in poses[:40]:
        step = opening_step(robot, q, x, chain, angle, clearance=0.005, margins=m)
        if step.target is None:
            continue
        q1 = robot.inverse_kinematics(step.target)
        i = chain - 1
        opened = (np.pi - q1[3 * i + 1]) - (np.pi - q[3 * i + 1])
        assert opened == pytest.approx(step.opening)
        if not step.notes:
            done += 1
            assert opened >= 0.99 * angle
        else:  # halved to fit the limits: still an opening
            assert opened > 0
        assert -np.sign(np.sin(q[3 * i + 1])) * (q1[3 * i] - q[3 * i]) > 0  # link 1 turns away
        # every face point held the object before: after the step the link lies outside it
        faces0 = _faces(robot, q, chain)
        for link, k in ((1, 0), (1, 1), (2, 2), (2, 3)):
            P0, n0 = faces0[k]
            base = robot.base_joints()[i] if link == 1 else robot.elbows(q1)[i]
            tip = robot.elbows(q1)[i] if link == 1 else robot.coupling_joints(q1)[i]
            u = (tip - base) / np.linalg.norm(tip - base)
            normal = np.array([-u[1], u[0]])
            normal *= np.sign(normal @ n0)  # the link's new inward normal, on the side of the object
            assert (P0 - base) @ normal > 0.0, (chain, link, k)  # the old face point is inside the new elbow
        assert within(robot, step.target, m) is None
    assert done >= 30


def test_the_linear_step_is_the_shortest_one_that_meets_every_constraint(robot, poses):
    """The linearised step solves min |dx|_W s.t. rows dx >= rhs (opening, both faces at both
    levers): it meets every constraint, and no random feasible step is shorter. The opening
    constraint alone (g . dx >= dq) is met by W^-1 g dq / (g W^-1 g), which turns link 1 towards
    the object or pushes link 2's face into it somewhere: the face constraints matter."""
    w = np.array([1.0, 1.0, 0.107**2])
    rng = np.random.default_rng(0)
    dq, clearance = 0.05, 0.003
    violated_alone = 0
    for x, q in poses[:10]:
        for chain in (1, 2, 3):
            rows, rhs = constraints(robot, q, x, chain, dq, clearance)
            dx = linear_step(robot, q, x, chain, dq, clearance, w)
            assert np.all(rows @ dx >= rhs - 1e-12)
            norm = dx @ (w * dx)
            for _ in range(200):
                other = dx + rng.normal(size=3) * np.array([0.02, 0.02, 0.2])
                if np.all(rows @ other >= rhs):
                    assert other @ (w * other) >= norm - 1e-15
            g = rows[0]
            alone = g / w * dq / (g @ (g / w))
            violated_alone += bool(np.any(rows[1:] @ alone < rhs[1:]))
    assert violated_alone >= 15


def test_a_step_that_would_leave_the_workspace_is_halved_or_refused(robot):
    """Near the workspace limit the step is shortened until its whole path stays inside, and says so."""
    x = np.array([0.0, 0.0, np.deg2rad(38.0)])
    q = robot.inverse_kinematics(x)
    for chain in (1, 2, 3):
        step = opening_step(robot, q, x, chain, np.deg2rad(20.0), clearance=CLEARANCE, margins=MARGINS)
        if step.target is not None:
            assert abs(step.target[2]) <= MARGINS.workspace_phi == np.deg2rad(40.0)
            assert within(robot, step.target, MARGINS) is None
        assert step.notes or step.opening == pytest.approx(np.deg2rad(20.0), rel=0.01)


# the planner's limits: the supervisor's and the step's bounds (control.planner.ReactivePlanner.margins)
BOUNDS = ReactionSettings()
BOUNDED = dataclasses.replace(
    MARGINS, step_length_max=BOUNDS.elbow_opening_step_max, step_rotation_max=BOUNDS.elbow_opening_rotation_max
)
# a clamping of chain 3 near the workspace's corner, where the unbounded step asks for 197 mm
EDGE = (np.array([-0.204, -0.216, -0.163]), 3)


def test_the_step_stays_within_its_bounds_on_the_same_straight_path(robot, poses):
    """Near the workspace's corner the unbounded step (the stated 3 deg, 8 mm clearance) asks for more
    than 1.5 x the length bound; bounded, it is cut to the bounds on the same straight path (parallel
    to the unbounded step), still opens the elbow with link 1 turning away, and stays inside the
    limits. At every random pose and chain the bounded step's translation and rotation stay within
    the bounds (ReactionSettings.elbow_opening_step_max, elbow_opening_rotation_max)."""
    L, R = BOUNDS.elbow_opening_step_max, BOUNDS.elbow_opening_rotation_max
    angle, clearance = BOUNDS.elbow_opening_angle, BOUNDS.clearance
    x, chain = EDGE
    q = robot.inverse_kinematics(x)
    free = opening_step(robot, q, x, chain, angle, clearance, MARGINS)
    cut = opening_step(robot, q, x, chain, angle, clearance, BOUNDED)
    assert free.target is not None and cut.target is not None
    d_free, d_cut = free.target - x, cut.target - x
    assert np.hypot(*d_free[:2]) > 1.5 * L
    assert np.hypot(*d_cut[:2]) <= L * (1 + 1e-12) and abs(d_cut[2]) <= R * (1 + 1e-12)
    np.testing.assert_allclose(d_cut / np.linalg.norm(d_cut), d_free / np.linalg.norm(d_free), atol=1e-12)
    assert 0.0 < cut.opening < free.opening and cut.link1_away > 0.0
    assert within(robot, cut.target, MARGINS) is None
    cut_somewhere = 0
    for x, q in poses[:40]:
        for chain in (1, 2, 3):
            step = opening_step(robot, q, x, chain, angle, clearance, BOUNDED)
            if step.target is None:
                continue
            d = step.target - x
            assert np.hypot(*d[:2]) <= L * (1 + 1e-12) and abs(d[2]) <= R * (1 + 1e-12), (x, chain)
            cut_somewhere += bool(np.isclose(np.hypot(*d[:2]), L) or np.isclose(abs(d[2]), R))
    assert cut_somewhere > 0
