"""Operational-space dynamics, eq. (4): M_x, C_x, g_x, friction, and their physical meaning."""

from __future__ import annotations

import numpy as np
import pytest

from helpers import central_difference, random_poses, rel_err
from parasafe.model.robot import Robot


def rot(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def frictionless(robot, gravity=(0.0, 0.0, 0.0)) -> Robot:
    z = np.zeros(3)
    return Robot(
        robot.params.with_changes(
            active_viscous=z, active_coulomb=z, passive_viscous=z, passive_coulomb=z, gravity=list(gravity)
        )
    )


def random_velocity(rng, v=0.3, w=1.5):
    return np.array([*rng.uniform(-v, v, 2), rng.uniform(-w, w)])


def bodies(p, q, x):
    """Centres of mass (3 chains x 2 links, then the platform) and absolute angles, computed from
    the robot parameters and the joint angles alone (docs/design.md conventions)."""
    q3 = q.reshape(3, 3)
    a = np.asarray(p.base_position_angle)
    A = np.column_stack([p.base_radius * np.cos(a), p.base_radius * np.sin(a)])
    th1 = p.base_frame_angle + q3[:, 0]
    th2 = th1 + q3[:, 1]
    u1 = np.column_stack([np.cos(th1), np.sin(th1)])
    u2 = np.column_stack([np.cos(th2), np.sin(th2)])
    B = A + p.l1[:, None] * u1
    com1 = A + p.c1[:, None] * u1
    com2 = B + p.c2[:, None] * u2
    return com1, com2, x[:2], th1, th2, x[2]


def kinetic_energy_from_bodies(robot, x, xd, h=1e-6):
    """0.5 sum (m v^2 + I w^2) over all links and the platform, with the body velocities from
    central differences of their positions and angles along x + t xd."""
    p = robot.params
    s_plus = bodies(p, robot.inverse_kinematics(x + h * xd), x + h * xd)
    s_minus = bodies(p, robot.inverse_kinematics(x - h * xd), x - h * xd)
    v = [(a - b) / (2 * h) for a, b in zip(s_plus, s_minus)]
    v1, v2, vP, w1, w2, wP = v
    T = 0.5 * np.sum(p.m1 * np.sum(v1**2, axis=1) + p.i1 * w1**2)
    T += 0.5 * np.sum(p.m2 * np.sum(v2**2, axis=1) + p.i2 * w2**2)
    T += 0.5 * (p.m_platform * vP @ vP + p.i_platform * wP**2)
    return T


def mass_at(robot, x):
    return robot.mass_matrix(robot.inverse_kinematics(x), x)


# ------------------------------------------------------------------------- mass matrix
def test_mass_matrix_symmetric_positive_definite(robot, poses):
    assert len(poses) >= 200
    for x, q in poses:
        M = robot.mass_matrix(q, x)
        assert M.shape == (3, 3)
        np.testing.assert_allclose(M, M.T, rtol=0, atol=1e-14)
        eig = np.linalg.eigvalsh(M)
        assert eig[0] > 0
        # bounded below by the platform alone (the legs only add energy)
        assert eig[0] >= min(robot.params.m_platform, robot.params.i_platform) * (1 - 1e-12)


def test_effective_mass_at_home(robot):
    M = robot.mass_matrix(robot.home_q, robot.home_x)
    np.testing.assert_allclose(np.diag(M), [3.91, 3.90, 0.052], rtol=0.01)
    d = np.sqrt(np.diag(M))
    coupling = np.abs(M / np.outer(d, d) - np.eye(3))
    assert np.max(coupling) < 0.05  # nearly diagonal


def test_mass_matrix_matches_kinetic_energy_of_all_bodies(robot, poses):
    rng = np.random.default_rng(21)
    for x, q in poses[:50]:
        xd = random_velocity(rng)
        T_model = 0.5 * xd @ robot.mass_matrix(q, x) @ xd
        T_bodies = kinetic_energy_from_bodies(robot, x, xd)
        assert abs(T_model - T_bodies) <= 1e-6 * T_bodies


# ------------------------------------------------------------------------ Coriolis
def test_mass_matrix_derivative_is_c_plus_c_transpose(robot, poses):
    rng = np.random.default_rng(22)
    h = 1e-6
    for x, q in poses[:50]:
        xd = random_velocity(rng)
        M_dot = (mass_at(robot, x + h * xd) - mass_at(robot, x - h * xd)) / (2 * h)
        C = robot.coriolis_matrix(q, x, xd)
        assert rel_err(C + C.T, M_dot) <= 1e-5


def test_coriolis_vector_satisfies_lagranges_equations(robot, poses):
    """c_x = C_x xd = M_dot xd - 0.5 [xd^T (dM/dx_k) xd]_k, both terms by finite differences of M_x."""
    rng = np.random.default_rng(23)
    h = 1e-6
    for x, q in poses[:30]:
        xd = random_velocity(rng)
        M_dot = (mass_at(robot, x + h * xd) - mass_at(robot, x - h * xd)) / (2 * h)
        dT_dx = central_difference(lambda xx: 0.5 * xd @ mass_at(robot, xx) @ xd, x, h=h)
        c_expected = M_dot @ xd - dT_dx
        c = robot.coriolis_matrix(q, x, xd) @ xd
        assert np.linalg.norm(c - c_expected) <= 1e-5 * np.linalg.norm(c_expected)


def test_coriolis_is_linear_in_velocity(robot, poses):
    rng = np.random.default_rng(24)
    x, q = poses[3]
    xd = random_velocity(rng)
    np.testing.assert_allclose(
        robot.coriolis_matrix(q, x, 2.5 * xd), 2.5 * robot.coriolis_matrix(q, x, xd), rtol=1e-12, atol=1e-15
    )
    np.testing.assert_array_equal(robot.coriolis_matrix(q, x, np.zeros(3)), 0.0)


# ------------------------------------------------------------ energy and power balance
def simulate(robot, x0, xd0, F_m, T=0.2, dt=1e-3):
    """RK4 on [x, xd, work of F_m] with the model's forward dynamics."""
    F_m = np.asarray(F_m, dtype=float)

    def f(s):
        x, xd = s[:3], s[3:6]
        xdd = robot.forward_dynamics(robot.inverse_kinematics(x), x, xd, F_m)
        return np.concatenate([xd, xdd, [xd @ F_m]])

    s = np.concatenate([x0, xd0, [0.0]])
    for _ in range(int(round(T / dt))):
        k1 = f(s)
        k2 = f(s + 0.5 * dt * k1)
        k3 = f(s + 0.5 * dt * k2)
        k4 = f(s + dt * k3)
        s = s + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    return s[:3], s[3:6], s[6]


def kinetic_energy(robot, x, xd):
    return 0.5 * xd @ mass_at(robot, x) @ xd


def test_free_motion_conserves_kinetic_energy(robot):
    ideal = frictionless(robot)
    rng = np.random.default_rng(31)
    for x0, _ in random_poses(ideal, 3, seed=32, xy=0.08, phi_deg=10.0):
        xd0 = random_velocity(rng, v=0.2, w=0.8)
        T0 = kinetic_energy(ideal, x0, xd0)
        x1, xd1, _ = simulate(ideal, x0, xd0, np.zeros(3))
        assert np.linalg.norm(x1[:2] - x0[:2]) > 0.01  # it really moved
        assert abs(kinetic_energy(ideal, x1, xd1) - T0) <= 1e-6 * T0


def test_power_balance_under_constant_force(robot):
    """d/dt KE = xd . F_m: the kinetic energy gained equals the work done by F_m."""
    ideal = frictionless(robot)
    F_m = np.array([4.0, -3.0, 0.05])
    x0, xd0 = np.array([0.01, 0.02, 0.05]), np.array([0.05, 0.0, -0.2])
    T0 = kinetic_energy(ideal, x0, xd0)
    x1, xd1, work = simulate(ideal, x0, xd0, F_m)
    gained = kinetic_energy(ideal, x1, xd1) - T0
    assert work > 0.05
    assert abs(gained - work) <= 1e-6 * abs(work)
    # the instantaneous form at the start: xd^T M xdd + 0.5 xd^T M_dot xd = xd . F_m
    q0 = ideal.inverse_kinematics(x0)
    xdd = ideal.forward_dynamics(q0, x0, xd0, F_m)
    h = 1e-6
    M_dot = (mass_at(ideal, x0 + h * xd0) - mass_at(ideal, x0 - h * xd0)) / (2 * h)
    power = xd0 @ ideal.mass_matrix(q0, x0) @ xdd + 0.5 * xd0 @ M_dot @ xd0
    assert abs(power - xd0 @ F_m) <= 1e-6 * abs(xd0 @ F_m)


def test_friction_dissipates_energy(robot):
    x0, xd0 = np.zeros(3), np.array([0.2, -0.1, 0.5])
    q0 = robot.inverse_kinematics(x0)
    assert xd0 @ robot.friction(q0, x0, xd0) > 0
    x1, xd1, _ = simulate(robot, x0, xd0, np.zeros(3), T=0.05, dt=5e-4)
    assert kinetic_energy(robot, x1, xd1) < kinetic_energy(robot, x0, xd0)


def test_forward_dynamics_solves_equation_of_motion(robot, poses):
    rng = np.random.default_rng(33)
    for x, q in poses[:20]:
        xd, F_m, F_ext = random_velocity(rng), rng.normal(size=3), rng.normal(size=3)
        xdd = robot.forward_dynamics(q, x, xd, F_m, F_ext)
        lhs = (
            robot.mass_matrix(q, x) @ xdd
            + robot.coriolis_matrix(q, x, xd) @ xd
            + robot.gravity(q, x)
            + robot.friction(q, x, xd)
        )
        np.testing.assert_allclose(lhs, F_m + F_ext, atol=1e-10)


# ----------------------------------------------------------------------------- gravity
def test_gravity_is_zero_on_the_horizontal_bench(robot, poses):
    assert robot.params.gravity[:2].tolist() == [0.0, 0.0]
    for x, q in poses[:50]:
        np.testing.assert_array_equal(robot.gravity(q, x), 0.0)


def potential_energy(robot, x, g_plane):
    p = robot.params
    com1, com2, P, *_ = bodies(p, robot.inverse_kinematics(x), x)
    return -(np.sum(p.m1 * (com1 @ g_plane)) + np.sum(p.m2 * (com2 @ g_plane)) + p.m_platform * (P @ g_plane))


@pytest.mark.parametrize("gravity", [(3.0, -4.0, -8.0), (0.0, -9.81, 0.0), (-1.0, 0.5, -9.7)])
def test_gravity_is_gradient_of_potential_energy(robot, poses, gravity):
    tilted = Robot(robot.params.with_changes(gravity=list(gravity)))
    g_plane = np.asarray(gravity[:2])
    for x, q in poses[:30]:
        g_x = tilted.gravity(q, x)
        grad = central_difference(lambda xx: potential_energy(tilted, xx, g_plane), x)
        assert rel_err(g_x, grad) <= 1e-6


# ---------------------------------------------------------------------------- friction
def joint_friction(p, qd, smoothing):
    """(9,) friction torque per joint [qa, qp, qc]*3 from the robot file; coupling joints are frictionless."""
    qd3 = qd.reshape(3, 3)
    tau = np.zeros((3, 3))
    tau[:, 0] = p.active_viscous * qd3[:, 0] + p.active_coulomb * np.tanh(qd3[:, 0] / smoothing)
    tau[:, 1] = p.passive_viscous * qd3[:, 1] + p.passive_coulomb * np.tanh(qd3[:, 1] / smoothing)
    return tau.reshape(9)


@pytest.mark.parametrize("smoothing", [0.02, 1e-6])
def test_friction_virtual_power(robot, poses, smoothing):
    rng = np.random.default_rng(41)
    for x, q in poses[:50]:
        xd = random_velocity(rng)
        J = robot.jacobian_q_x(q, x)
        qd = J @ xd
        tau = joint_friction(robot.params, qd, smoothing)
        F = robot.friction(q, x, xd, smoothing=smoothing)
        np.testing.assert_allclose(F, J.T @ tau, rtol=1e-12, atol=1e-14)
        assert xd @ F == pytest.approx(qd @ tau, rel=1e-12)
        assert xd @ F > 0


def test_friction_default_smoothing_and_zero_velocity(robot, poses):
    x, q = poses[0]
    xd = np.array([0.1, 0.05, -0.3])
    np.testing.assert_array_equal(robot.friction(q, x, xd), robot.friction(q, x, xd, smoothing=0.02))
    np.testing.assert_array_equal(robot.friction(q, x, np.zeros(3)), 0.0)


# ------------------------------------------------------------- motor torques <-> wrench
def test_motor_torques_and_platform_force_are_inverse(robot, poses):
    rng = np.random.default_rng(51)
    for x, q in poses[:50]:
        F = rng.normal(size=3) * [10.0, 10.0, 1.0]
        tau = robot.motor_torques(q, x, F)
        np.testing.assert_allclose(robot.platform_force(q, x, tau), F, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(
            robot.motor_torques(q, x, robot.platform_force(q, x, tau)), tau, rtol=1e-10, atol=1e-12
        )
        # same power on both sides: tau . qa_dot = F . xd
        qad = rng.normal(size=3)
        xd = robot.jacobian_x_qa(q, x) @ qad
        assert tau @ qad == pytest.approx(F @ xd, rel=1e-10, abs=1e-12)


def test_update_agrees_with_individual_calls(robot, poses):
    x, q = poses[7]
    qd_a = np.array([0.2, -0.1, 0.3])
    st = robot.update(q[0::3], qd_a, q_guess=q)
    np.testing.assert_allclose(st.x, x, atol=1e-12)
    np.testing.assert_allclose(st.xd, robot.jacobian_x_qa(q, x) @ qd_a, rtol=1e-12)
    np.testing.assert_allclose(st.M, robot.mass_matrix(q, x), rtol=1e-10)
    np.testing.assert_allclose(st.C, robot.coriolis_matrix(q, x, st.xd), rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(st.F_fr, robot.friction(q, x, st.xd), rtol=1e-10)
    np.testing.assert_array_equal(st.g, 0.0)
    assert st.fk_iterations <= 10
