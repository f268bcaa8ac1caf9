"""Kinematics of the planar 3-RRR model: IK/FK, Jacobians, singularities, input validation."""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.optimize import brentq

import parasafe
from helpers import central_difference, random_poses, rel_err
from parasafe.model.geometry import wrap

DEG = np.pi / 180.0
JAC_TOL = 1e-6


def rot(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def base_joints(p):
    a = np.asarray(p.base_position_angle)
    return np.column_stack([p.base_radius * np.cos(a), p.base_radius * np.sin(a)])


def platform_joints_local(p):
    b = np.asarray(p.platform_angle)
    return np.column_stack([p.platform_radius * np.cos(b), p.platform_radius * np.sin(b)])


def chain_joints(p, x, i, stretched=False):
    """Independent closed-form IK of chain i (0-based) from docs/design.md's conventions.
    ``stretched`` forces qp_i = 0 (the leg pointing straight at its coupling joint)."""
    A, b = base_joints(p)[i], platform_joints_local(p)[i]
    l1, l2 = p.l1[i], p.l2[i]
    d = x[:2] + rot(x[2]) @ b - A
    if stretched:
        qp = 0.0
    else:
        cos_qp = (d @ d - l1**2 - l2**2) / (2 * l1 * l2)
        qp = p.elbow[i] * np.arccos(cos_qp)
    th1 = np.arctan2(d[1], d[0]) - np.arctan2(l2 * np.sin(qp), l1 + l2 * np.cos(qp))
    return np.array([wrap(th1 - p.base_frame_angle[i]), qp, wrap(x[2] - th1 - qp)])


# --------------------------------------------------------------------------- home pose
def test_home_pose_matches_bench_facts(robot):
    q = robot.inverse_kinematics([0.0, 0.0, 0.0])
    np.testing.assert_allclose(np.rad2deg(q[0::3]), [25.52, 25.96, 24.38], atol=0.01)
    np.testing.assert_allclose(np.rad2deg(q[1::3]), [122.31, 121.78, 124.61], atol=0.01)
    np.testing.assert_array_equal(robot.home_q, q)
    np.testing.assert_array_equal(robot.home_x, np.zeros(3))


def test_home_pose_orientation_identity(robot):
    """phi = psi_i + qa_i + qp_i + qc_i for every chain (docs/design.md)."""
    q = robot.home_q.reshape(3, 3)
    phi = robot.params.base_frame_angle + q.sum(axis=1)
    np.testing.assert_allclose(wrap(phi), 0.0, atol=1e-14)


def test_inverse_kinematics_matches_independent_chain_formula(robot, poses):
    for x, q in poses[:50]:
        expected = np.concatenate([chain_joints(robot.params, x, i) for i in range(3)])
        np.testing.assert_allclose(wrap(q - expected), 0.0, atol=1e-12)


def test_sampler_respects_its_contract(robot, poses):
    assert len(poses) == 200
    for x, q in poses:
        assert np.all(np.abs(x[:2]) <= 0.15) and abs(x[2]) <= 20 * DEG
        assert np.min(np.abs(np.sin(q[1::3]))) > 0.2
        assert np.all(robot.active_limit_margin(q) >= 0)
        assert np.all(np.sign(q[1::3]) == robot.params.elbow)


# ------------------------------------------------------------------ forward kinematics
def test_ik_then_fk_round_trip(robot):
    rng = np.random.default_rng(7)
    b = platform_joints_local(robot.params)
    psi = np.asarray(robot.params.base_frame_angle)
    worst_x, worst_gap, worst_it = 0.0, 0.0, 0
    samples = random_poses(robot, 1000, seed=2024)
    for x, q in samples:
        q_guess = q + rng.uniform(-5.0, 5.0, 9) * DEG
        xf, qf, it = robot.forward_kinematics_full(q[0::3], q_guess=q_guess)
        worst_x = max(worst_x, np.max(np.abs(xf - x)))
        worst_it = max(worst_it, it)
        # loop closure: serial coupling joints meet the platform's, orientation identity holds
        gap = np.max(np.linalg.norm(robot.coupling_joints(qf) - (xf[:2] + b @ rot(xf[2]).T), axis=1))
        ang = np.max(np.abs(wrap(psi + qf.reshape(3, 3).sum(axis=1) - xf[2])))
        worst_gap = max(worst_gap, gap, ang)
        np.testing.assert_allclose(wrap(qf - q), 0.0, atol=1e-9)
        np.testing.assert_array_equal(qf[0::3], q[0::3])
    assert len(samples) >= 1000
    assert worst_x <= 1e-9
    assert worst_it <= 10
    assert worst_gap <= 1e-12
    # the short API agrees with the full one
    x, q = samples[0]
    np.testing.assert_array_equal(
        robot.forward_kinematics(q[0::3], q_guess=q), robot.forward_kinematics_full(q[0::3], q_guess=q)[0]
    )


def test_fk_from_a_pose_guess(robot, poses):
    rng = np.random.default_rng(3)
    for x, q in poses[:100]:
        x_guess = x + np.array([*rng.uniform(-0.01, 0.01, 2), rng.uniform(-2, 2) * DEG])
        np.testing.assert_allclose(robot.forward_kinematics(q[0::3], x_guess=x_guess), x, atol=1e-9)


def test_fk_unreachable_qa_raises_convergence_error(robot):
    for qa_deg in ([90.0, 90.0, 90.0], [150.0, -150.0, 0.0], [-60.0, -60.0, -60.0]):
        with pytest.raises(parasafe.ConvergenceError, match="qa="):
            robot.forward_kinematics(np.deg2rad(qa_deg))
    assert issubclass(parasafe.ConvergenceError, ValueError)


def test_fk_far_guess_raises_convergence_error(robot):
    with pytest.raises(parasafe.ConvergenceError):
        robot.forward_kinematics(robot.home_q[0::3], x_guess=[3.0, 3.0, 0.0])


def test_fk_other_working_mode_raises(robot):
    """Active joints of the same pose in working mode (-1, +1, +1): the loops close, but with a
    negative elbow in chain 1, which the robot file's working mode (+1, +1, +1) forbids."""
    flipped = parasafe.Robot(robot.params.with_changes(elbow=[-1.0, 1.0, 1.0]))
    q_flipped = flipped.inverse_kinematics([0.0, 0.0, 0.0])
    assert q_flipped[1] < 0
    for kw in (dict(x_guess=[0.0, 0.0, 0.0]), dict(q_guess=q_flipped)):
        with pytest.raises(parasafe.ConvergenceError, match="working mode"):
            robot.forward_kinematics(q_flipped[0::3], **kw)
    # the flipped robot itself solves it
    np.testing.assert_allclose(flipped.forward_kinematics(q_flipped[0::3], q_guess=q_flipped), 0.0, atol=1e-12)


def _lower_jacobian_det(robot, q, x):
    return np.linalg.det(robot.jacobian_q_x(q, x)[0::3])


def test_fk_other_assembly_mode_raises(robot):
    """The home qa has a second solution in the same working mode (all elbows positive), at
    phi ~ 102 deg on the far side of a type-II singularity. A far guess leads Newton there; the
    solver must refuse it rather than return a pose the robot is not in."""
    with pytest.raises(parasafe.ConvergenceError, match="assembly mode"):
        robot.forward_kinematics(robot.home_q[0::3], x_guess=[0.0, 0.0, np.pi])


def test_fk_never_returns_a_bad_pose(robot):
    """From arbitrary guesses the solver either raises or returns a finite pose that closes the
    loops, in the robot's working and assembly mode."""
    rng = np.random.default_rng(11)
    home_sign = np.sign(_lower_jacobian_det(robot, robot.home_q, robot.home_x))
    returned = raised = 0
    for _ in range(300):
        qa = robot.home_q[0::3] + rng.uniform(-40, 40, 3) * DEG
        x_guess = np.array([*rng.uniform(-0.5, 0.5, 2), rng.uniform(-np.pi, np.pi)])
        try:
            x, q, it = robot.forward_kinematics_full(qa, x_guess=x_guess)
        except (parasafe.ConvergenceError, parasafe.SingularityError):
            raised += 1
            continue
        returned += 1
        assert np.all(np.isfinite(x)) and np.all(np.isfinite(q)) and it <= 10
        np.testing.assert_allclose(robot.inverse_kinematics(x), q, atol=1e-9)
        assert np.sign(_lower_jacobian_det(robot, q, x)) == home_sign
    assert returned > 20 and raised > 20


# --------------------------------------------------------------------------- Jacobians
def test_jacobian_q_x_matches_finite_differences(robot, poses):
    for x, q in poses[:40]:
        J = robot.jacobian_q_x(q, x)
        assert J.shape == (9, 3)
        J_fd = central_difference(robot.inverse_kinematics, x, angles=np.ones(9, bool))
        assert rel_err(J, J_fd) <= JAC_TOL


def test_jacobian_x_qa_matches_finite_differences(robot, poses):
    for x, q in poses[:40]:
        J = robot.jacobian_x_qa(q, x)
        assert J.shape == (3, 3)
        J_fd = central_difference(lambda qa: robot.forward_kinematics(qa, q_guess=q), q[0::3])
        assert rel_err(J, J_fd) <= JAC_TOL


def test_jacobian_x_qa_is_inverse_of_active_rows(robot, poses):
    for x, q in poses:
        J_xqa = robot.jacobian_x_qa(q, x)
        np.testing.assert_allclose(J_xqa, np.linalg.inv(robot.jacobian_q_x(q, x)[0::3]), rtol=1e-10, atol=1e-10)


def test_jacobian_q_x_dot_matches_finite_differences(robot, poses):
    rng = np.random.default_rng(5)
    h = 1e-6
    for x, q in poses[:40]:
        xd = np.array([*rng.uniform(-0.4, 0.4, 2), rng.uniform(-2.0, 2.0)])
        Jd = robot.jacobian_q_x_dot(q, x, xd)
        xp, xm = x + h * xd, x - h * xd
        Jd_fd = (
            robot.jacobian_q_x(robot.inverse_kinematics(xp), xp) - robot.jacobian_q_x(robot.inverse_kinematics(xm), xm)
        ) / (2 * h)
        assert rel_err(Jd, Jd_fd) <= JAC_TOL
    np.testing.assert_array_equal(robot.jacobian_q_x_dot(q, x, np.zeros(3)), 0.0)


@pytest.mark.parametrize("chain", [1, 2, 3])
@pytest.mark.parametrize("link", [1, 2])
@pytest.mark.parametrize("s", [0.0, 0.35, 1.0])
def test_contact_jacobian_matches_finite_differences(robot, poses, chain, link, s):
    for x, q in poses[:8]:
        J = robot.contact_jacobian(q, x, chain, link, s)
        assert J.shape == (2, 3)
        J_fd = central_difference(lambda xx: robot.contact_point(robot.inverse_kinematics(xx), xx, chain, link, s), x)
        if link == 1 and s == 0.0:  # the base joint does not move
            np.testing.assert_array_equal(J, 0.0)
            np.testing.assert_allclose(J_fd, 0.0, atol=1e-9)
        else:
            assert rel_err(J, J_fd) <= JAC_TOL


@pytest.mark.parametrize("chain,link,s", [(1, 1, 0.7), (2, 2, 0.2), (3, 2, 1.0), (3, 1, 0.5)])
def test_contact_jacobian_qa_matches_finite_differences(robot, poses, chain, link, s):
    def point(qa, q_guess):
        xx, qq, _ = robot.forward_kinematics_full(qa, q_guess=q_guess)
        return robot.contact_point(qq, xx, chain, link, s)

    for x, q in poses[:10]:
        J = robot.contact_jacobian_qa(q, x, chain, link, s)
        assert J.shape == (2, 3)
        J_fd = central_difference(lambda qa: point(qa, q), q[0::3])
        assert rel_err(J, J_fd) <= JAC_TOL


def test_contact_point_landmarks(robot, poses):
    """s = 0 / 1 of link 1 are the base joint and the elbow, of link 2 the elbow and the coupling joint."""
    A = base_joints(robot.params)
    for x, q in poses[:20]:
        B, C = robot.elbows(q), robot.coupling_joints(q)
        for i in range(3):
            np.testing.assert_allclose(robot.contact_point(q, x, i + 1, 1, 0.0), A[i], atol=1e-14)
            np.testing.assert_allclose(robot.contact_point(q, x, i + 1, 1, 1.0), B[i], atol=1e-14)
            np.testing.assert_allclose(robot.contact_point(q, x, i + 1, 2, 0.0), B[i], atol=1e-14)
            np.testing.assert_allclose(robot.contact_point(q, x, i + 1, 2, 1.0), C[i], atol=1e-14)
            mid = robot.contact_point(q, x, i + 1, 2, 0.25)
            np.testing.assert_allclose(mid, B[i] + 0.25 * (C[i] - B[i]), atol=1e-14)
        np.testing.assert_allclose(np.linalg.norm(B - A, axis=1), robot.params.l1, rtol=1e-13)
        np.testing.assert_allclose(np.linalg.norm(C - B, axis=1), robot.params.l2, rtol=1e-13)


def test_platform_point_jacobian_matches_finite_differences(robot):
    rng = np.random.default_rng(9)
    for _ in range(20):
        x = np.array([*rng.uniform(-0.15, 0.15, 2), rng.uniform(-np.pi, np.pi)])
        r = rng.uniform(-0.2, 0.2, 2)
        J = robot.platform_point_jacobian(x, r)
        J_fd = central_difference(lambda xx: robot.platform_point(xx, r), x)
        assert rel_err(J, J_fd) <= JAC_TOL
        np.testing.assert_allclose(robot.platform_point(x, r), x[:2] + rot(x[2]) @ r, atol=1e-15)


def test_elbow_angle_gradient_is_d_qp_d_phi(robot, poses):
    for x, q in poses[:40]:
        grad = robot.elbow_angle_gradient(q, x)
        assert grad.shape == (3,)

        def qp_of_phi(phi):
            return robot.inverse_kinematics([x[0], x[1], phi[0]])[1::3]

        grad_fd = central_difference(qp_of_phi, x[2:3])[:, 0]
        assert rel_err(grad, grad_fd) <= JAC_TOL


def test_coupling_joints_are_platform_points(robot, poses):
    b = platform_joints_local(robot.params)
    for x, q in poses[:50]:
        C = robot.coupling_joints(q)
        assert C.shape == (3, 2)
        np.testing.assert_allclose(C, x[:2] + b @ rot(x[2]).T, atol=1e-13)


def test_clamping_angle_is_pi_minus_elbow(robot, poses):
    x, q = poses[0]
    np.testing.assert_allclose(robot.clamping_angles(q), np.pi - q[1::3])
    np.testing.assert_allclose(robot.type1_measure(q), np.abs(np.sin(q[1::3])))


# ------------------------------------------------------------------------ singularities
def _stretch_direction(robot):
    """Chain 1's base-to-coupling direction at home, and the platform displacement t* along it
    at which leg 1 is exactly stretched (|C_1 - A_1| = l1 + l2, phi = 0)."""
    p = robot.params
    v = platform_joints_local(p)[0] - base_joints(p)[0]
    u = v / np.linalg.norm(v)
    t_star = (p.l1[0] + p.l2[0]) - np.linalg.norm(v)
    return u, t_star


def test_type1_measure_vanishes_when_leg_is_stretched(robot):
    """Moving the platform away from the centre along chain 1's leg drives |sin qp_1| to 0."""
    u, t_star = _stretch_direction(robot)
    assert 0.5 < t_star < 0.7  # ~0.62 m towards -x
    ts = t_star * (1 - np.logspace(-1, -10, 10))
    measures = [robot.type1_measure(robot.inverse_kinematics([*(t * u), 0.0]))[0] for t in ts]
    assert np.all(np.diff(measures) < 0) and measures[-1] < 1e-4
    # the Jacobian blows up like 1 / sin(qp_1) on the way
    norms = [np.linalg.norm(robot.jacobian_q_x(robot.inverse_kinematics([*(t * u), 0.0]), [*(t * u), 0.0])) for t in ts]
    assert np.all(np.diff(norms) > 0) and norms[-1] > 1e3 * norms[0]
    with pytest.raises(parasafe.SingularityError, match="chain 1"):
        robot.inverse_kinematics([*((t_star - 1e-13) * u), 0.0])
    with pytest.raises(parasafe.WorkspaceError, match="chain 1"):
        robot.inverse_kinematics([*((t_star + 1e-6) * u), 0.0])


def test_stretched_leg_raises_singularity_error(robot):
    u, t_star = _stretch_direction(robot)
    x = np.array([*(t_star * u), 0.0])
    q = np.concatenate(
        [
            chain_joints(robot.params, x, 0, stretched=True),
            chain_joints(robot.params, x, 1),
            chain_joints(robot.params, x, 2),
        ]
    )
    assert q[1] == 0.0
    # the configuration is a valid, closed one: serial coupling joints meet the platform
    np.testing.assert_allclose(robot.coupling_joints(q), x[:2] + platform_joints_local(robot.params), atol=1e-12)
    for call in (
        lambda: robot.jacobian_q_x(q, x),
        lambda: robot.mass_matrix(q, x),
        lambda: robot.contact_jacobian(q, x, 2, 2, 0.5),
        lambda: robot.elbow_angle_gradient(q, x),
        lambda: robot.coriolis_matrix(q, x, [0.1, 0.0, 0.0]),
    ):
        with pytest.raises(parasafe.SingularityError, match="type-I singularity of chain 1"):
            call()
    assert issubclass(parasafe.SingularityError, ValueError)


def test_type2_singularity_raises(robot):
    """Rotating the platform about the centre reaches a parallel (type-II) singularity near
    phi = 49 deg, where det(d qa / d x) changes sign; locate it and check J_xqa refuses it."""

    def det_at(phi):
        x = np.array([0.0, 0.0, phi])
        return _lower_jacobian_det(robot, robot.inverse_kinematics(x), x)

    assert det_at(40 * DEG) * det_at(55 * DEG) < 0
    phi_s = brentq(det_at, 40 * DEG, 55 * DEG, xtol=1e-15, rtol=4 * np.finfo(float).eps)
    x = np.array([0.0, 0.0, phi_s])
    q = robot.inverse_kinematics(x)
    assert robot.type2_measure(q, x) < 1e-6
    assert robot.type2_measure(robot.home_q, robot.home_x) > 0.5
    for call in (
        lambda: robot.jacobian_x_qa(q, x),
        lambda: robot.motor_torques(q, x, [1.0, 0.0, 0.0]),
        lambda: robot.contact_jacobian_qa(q, x, 1, 2, 0.5),
    ):
        with pytest.raises(parasafe.SingularityError, match="type-II"):
            call()
    robot.jacobian_q_x(q, x)  # legs are fine: the serial Jacobian exists


# ------------------------------------------------------------------------ bad input
def _bad_vectors(n):
    ok = [0.0] * n
    nan, inf, ninf = list(ok), list(ok), list(ok)
    nan[0], inf[-1], ninf[n // 2] = np.nan, np.inf, -np.inf
    return {
        "too short": ok[:-1],
        "too long": ok + [0.0],
        "2-D": [ok],
        "scalar": 0.0,
        "NaN": nan,
        "inf": inf,
        "-inf": ninf,
        "text": "abc",
        "None": None,
    }


def _calls(robot):
    q, x = robot.home_q, robot.home_x
    return {
        "inverse_kinematics x": (lambda v: robot.inverse_kinematics(v), "x", 3),
        "forward_kinematics qa": (lambda v: robot.forward_kinematics(v), "qa", 3),
        "forward_kinematics q_guess": (lambda v: robot.forward_kinematics(q[0::3], q_guess=v), "q_guess", 9),
        "forward_kinematics x_guess": (lambda v: robot.forward_kinematics(q[0::3], x_guess=v), "x_guess", 3),
        "jacobian_q_x q": (lambda v: robot.jacobian_q_x(v, x), "q", 9),
        "jacobian_q_x x": (lambda v: robot.jacobian_q_x(q, v), "x", 3),
        "jacobian_x_qa x": (lambda v: robot.jacobian_x_qa(q, v), "x", 3),
        "jacobian_q_x_dot xd": (lambda v: robot.jacobian_q_x_dot(q, x, v), "xd", 3),
        "mass_matrix q": (lambda v: robot.mass_matrix(v, x), "q", 9),
        "coriolis_matrix xd": (lambda v: robot.coriolis_matrix(q, x, v), "xd", 3),
        "friction xd": (lambda v: robot.friction(q, x, v), "xd", 3),
        "motor_torques F_m": (lambda v: robot.motor_torques(q, x, v), "F_m", 3),
        "platform_force tau_a": (lambda v: robot.platform_force(q, x, v), "tau_a", 3),
        "forward_dynamics F_ext": (lambda v: robot.forward_dynamics(q, x, np.zeros(3), np.zeros(3), v), "F_ext", 3),
        "platform_point r_local": (lambda v: robot.platform_point(x, v), "r_local", 2),
        "coupling_joints q": (lambda v: robot.coupling_joints(v), "q", 9),
        "check_joint_limits q": (lambda v: robot.check_joint_limits(v), "q", 9),
    }


def test_bad_input_raises_input_error_naming_the_argument(robot):
    checked = 0
    optional = {"q_guess", "x_guess", "F_ext"}  # None means "not given" there
    for label, (call, name, n) in _calls(robot).items():
        for kind, value in _bad_vectors(n).items():
            if kind == "None" and name in optional:
                continue
            with pytest.raises(parasafe.InputError) as info:
                call(value)
            assert re.match(rf"{name}\b", str(info.value)), (label, kind, str(info.value))
            checked += 1
    assert checked == 17 * 9 - len(optional)
    assert issubclass(parasafe.InputError, ValueError)


@pytest.mark.parametrize(
    "chain,link,s,name",
    [
        (0, 1, 0.5, "chain"),
        (4, 2, 0.5, "chain"),
        ("1", 1, 0.5, "chain"),
        (1, 0, 0.5, "link"),
        (1, 3, 0.5, "link"),
        (1, 1, -0.1, "s"),
        (1, 1, 1.5, "s"),
        (1, 1, np.nan, "s"),
        (1, 1, "mid", "s"),
    ],
)
def test_bad_chain_link_s(robot, chain, link, s, name):
    for call in (robot.contact_point, robot.contact_jacobian, robot.contact_jacobian_qa):
        with pytest.raises(parasafe.InputError, match=rf"^{name}\b"):
            call(robot.home_q, robot.home_x, chain, link, s)


def test_q_and_x_that_do_not_close_the_loops_are_rejected(robot):
    with pytest.raises(parasafe.InputError, match="close the kinematic loops"):
        robot.jacobian_q_x(robot.home_q, [0.01, 0.0, 0.0])
    with pytest.raises(parasafe.InputError, match="close the kinematic loops"):
        robot.mass_matrix(robot.home_q, [0.0, 0.0, 0.01])


@pytest.mark.parametrize("x", [[0.6, 0.0, 0.0], [0.0, -0.8, 0.0], [-0.7, 0.2, 0.3], [2.0, 2.0, 0.0]])
def test_pose_outside_workspace_raises_workspace_error(robot, x):
    with pytest.raises(parasafe.WorkspaceError, match=r"x=\[.*outside the workspace: chain [123]"):
        robot.inverse_kinematics(x)
    assert issubclass(parasafe.WorkspaceError, ValueError)


# ------------------------------------------------------------------------ joint limits
@pytest.mark.parametrize("chain", [1, 2, 3])
@pytest.mark.parametrize("qa_deg", [150.5, -151.0, 179.0])
def test_active_joint_beyond_limit_raises(robot, chain, qa_deg):
    q = robot.home_q.copy()
    q[3 * (chain - 1)] = qa_deg * DEG
    with pytest.raises(parasafe.WorkspaceError, match=rf"active joint {chain} at {qa_deg:.2f} deg"):
        robot.check_joint_limits(q)
    assert robot.active_limit_margin(q)[chain - 1] < 0


def test_active_joint_inside_limits_passes(robot):
    q = robot.home_q.copy()
    q[0::3] = np.deg2rad([149.9, -149.9, 0.0])
    robot.check_joint_limits(q)
    np.testing.assert_allclose(robot.active_limit_margin(q), np.deg2rad([0.1, 0.1, 150.0]), atol=1e-12)
    robot.check_joint_limits(robot.home_q)
