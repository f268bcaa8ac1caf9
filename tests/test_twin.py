"""The MuJoCo twin's physics, specified against the model and against closed-form mechanics.

What the tests show: model and twin agree (mass
matrix, free motion), the loops stay closed, the reported contact force is the
obstacle's physical spring force, impacts peak at v sqrt(k m), a clamping is a
two-sided squeeze, and obstacles are placed where the intended body meets them.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from helpers import random_poses, rel_err
from parasafe.control.impedance import impedance_force
from parasafe.control.trajectory import plan_point_to_point
from parasafe.experiments.build import build
from parasafe.experiments.run import run
from parasafe.experiments.scenario import library, load_scenario
from parasafe.model.params import RobotParams
from parasafe.model.robot import Robot
from parasafe.sim.builder import LINK_RADIUS, PLATFORM_COLLISION_RADIUS, TIMESTEP
from parasafe.sim.obstacles import PAPER_FIXTURE, Obstacle
from parasafe.sim.placement import body_gaps, first_contact, place_clamping, place_collision
from parasafe.sim.twin import CONTROL_DT, Twin

DT = CONTROL_DT
TIMESTEP_FINE = TIMESTEP / 2


# ----------------------------------------------------------------- helpers
def frictionless(p: RobotParams) -> RobotParams:
    z = np.zeros(3)
    return p.with_changes(active_viscous=z, active_coulomb=z, passive_viscous=z, passive_coulomb=z)


def robot_dofs(twin: Twin) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dof addresses of qa_i, qp_i and of the platform (x, y, phi), looked up by joint name."""
    dof = lambda name: int(twin.model.joint(name).dofadr[0])  # noqa: E731
    return (
        np.array([dof(f"qa{i}") for i in (1, 2, 3)]),
        np.array([dof(f"qp{i}") for i in (1, 2, 3)]),
        np.array([dof(n) for n in ("px", "py", "pphi")]),
    )


def set_platform_velocity(twin: Twin, robot: Robot, xd0) -> None:
    """Give the (resting) twin the platform velocity xd0 with joint rates q_dot = J_qx xd0, eq. (1)."""
    qa, qp, xs = robot_dofs(twin)
    x = twin.true_x()
    qd = robot.jacobian_q_x(robot.inverse_kinematics(x), x) @ np.asarray(xd0, float)
    twin.data.qvel[qa], twin.data.qvel[qp], twin.data.qvel[xs] = qd[0::3], qd[1::3], xd0
    mujoco.mj_forward(twin.model, twin.data)


def leg_rows(J: np.ndarray) -> np.ndarray:
    """The (qa_i, qp_i) rows of J_qx, (6, 3), in the order of Twin.joint_mass_matrix()."""
    return J.reshape(3, 3, 3)[:, :2, :].reshape(6, 3)


def twin_free_motion(params, x0, xd0, torque, n_cycles, timestep=None, integrator=None):
    """(n, 6) twin states [x, xd] at the end of every 1 kHz cycle under the torques torque(t_k),
    and the largest loop-closure error. timestep/integrator default to the shipped twin (Twin.step)."""
    twin = Twin(params, x0=x0)
    set_platform_velocity(twin, Robot(params), xd0)
    m, d = twin.model, twin.data
    if timestep is not None:
        m.opt.timestep = timestep
    if integrator is not None:
        m.opt.integrator = integrator
    out, closure = np.zeros((n_cycles, 6)), 0.0
    for k in range(n_cycles):
        tau = torque(k * DT)
        if timestep is None and integrator is None:
            twin.step(tau)
        else:
            d.ctrl[:] = tau
            mujoco.mj_step(m, d, nstep=int(round(DT / m.opt.timestep)))
        out[k] = np.concatenate([twin.true_x(), twin.true_xd()])
        closure = max(closure, twin.loop_closure_error())
    return out, closure


def forward_dynamics(robot: Robot, x, xd, tau) -> np.ndarray:
    """x_dd of eq. (4) by Robot.forward_dynamics, F_m = J_xqa^-T tau."""
    q = robot.inverse_kinematics(x)
    return robot.forward_dynamics(q, x, xd, robot.platform_force(q, x, tau))


def forward_dynamics_fast(robot: Robot, x, xd, tau) -> np.ndarray:
    """The same eq. (4) from one compiled model update (Robot.update: FK, J_xqa, M_x, C_x, g_x,
    F_fr,x), ~30x faster; test_fast_forward_dynamics_is_forward_dynamics checks it is the same."""
    qd_a = robot.jacobian_q_x(robot.inverse_kinematics(x), x)[0::3] @ xd
    st = robot.update_unchecked(robot.inverse_kinematics(x)[0::3], qd_a, np.asarray(x, float))
    F_m = np.linalg.solve(st.J_xqa.T, tau)
    return np.linalg.solve(st.M, F_m - st.C @ st.xd - st.g - st.F_fr)


def model_free_motion(robot: Robot, x0, xd0, torque, n_cycles, h=TIMESTEP, rhs=forward_dynamics):
    """(n, 6) states of eq. (4), M_x xdd = F_m - C_x xd - g_x - F_fr,x with F_m = J_xqa^-T tau, by
    RK4 with step h; the torque is held over each 1 kHz cycle (zero-order hold, like the twin)."""

    def f(x, xd, tau):
        return xd, rhs(robot, x, xd, tau)

    x, xd = np.array(x0, float), np.array(xd0, float)
    out = np.zeros((n_cycles, 6))
    n_sub = int(round(DT / h))
    for k in range(n_cycles):
        tau = torque(k * DT)
        for _ in range(n_sub):
            k1 = f(x, xd, tau)
            k2 = f(x + h / 2 * k1[0], xd + h / 2 * k1[1], tau)
            k3 = f(x + h / 2 * k2[0], xd + h / 2 * k2[1], tau)
            k4 = f(x + h * k3[0], xd + h * k3[1], tau)
            x = x + h / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
            xd = xd + h / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        out[k] = np.concatenate([x, xd])
    return out


# ------------------------------------------------------- 1. mass matrix
def test_mass_matrix_of_the_model_equals_the_twins(robot):
    """M_x = J_tw^T M_q J_tw with M_q the twin's joint-space mass matrix (MuJoCo mj_fullM over
    [qa1, qp1, qa2, qp2, qa3, qp3, x, y, phi]) and J_tw = [qa, qp rows of J_qx; I3]: the twin's
    kinetic energy 1/2 q_dot^T M_q q_dot at q_dot = J_tw x_dot is the model's 1/2 x_dot^T M_x x_dot."""
    twin = Twin(robot.params)
    worst = 0.0
    for x, q in [(robot.home_x, robot.home_q)] + random_poses(robot, 12, seed=7):
        twin.reset(x)
        np.testing.assert_allclose(twin.true_q()[0::3], q[0::3], atol=1e-12)
        np.testing.assert_allclose(twin.true_q()[1::3], q[1::3], atol=1e-12)
        J_tw = np.vstack([leg_rows(robot.jacobian_q_x(q, x)), np.eye(3)])
        M_twin = J_tw.T @ twin.joint_mass_matrix() @ J_tw
        err = rel_err(robot.mass_matrix(q, x), M_twin)
        worst = max(worst, err)
        assert err <= 1e-6, (x, err)
    print(f"mass matrix: worst relative error {worst:.1e}")


# ------------------------------------------------------- 2. free motion
X0 = np.array([0.02, -0.03, 0.05])
XD0 = np.array([0.10, -0.05, 0.20])
N_FREE = 500  # 0.5 s


def torque_frictionless(t):
    """Smooth sinusoidal motor torques (Nm): the platform moves ~6 cm and ~0.2 rad in 0.5 s."""
    return np.array(
        [
            2.0 * np.sin(2 * np.pi * 2.0 * t),
            1.5 * np.sin(2 * np.pi * 3.0 * t + 1.0),
            -1.8 * np.sin(2 * np.pi * 2.5 * t + 0.5),
        ]
    )


def torque_friction(t):
    """3 Nm sinusoids from rest: about 5 Coulomb levels, with several velocity reversals per joint."""
    return 3.0 * np.array(
        [np.sin(2 * np.pi * 2.0 * t), 0.8 * np.sin(2 * np.pi * 2.6 * t + 1.0), -0.9 * np.sin(2 * np.pi * 2.3 * t + 0.5)]
    )


@pytest.fixture(scope="module")
def free_motion_frictionless(robot):
    p = frictionless(robot.params)
    model = model_free_motion(Robot(p), X0, XD0, torque_frictionless, N_FREE)
    twin, closure = twin_free_motion(p, X0, XD0, torque_frictionless, N_FREE)
    twin_fine, _ = twin_free_motion(p, X0, XD0, torque_frictionless, N_FREE, timestep=TIMESTEP_FINE)
    twin_rk4, closure_rk4 = twin_free_motion(
        p, X0, XD0, torque_frictionless, N_FREE, timestep=TIMESTEP_FINE, integrator=mujoco.mjtIntegrator.mjINT_RK4
    )
    return dict(
        model=model, twin=twin, twin_fine=twin_fine, twin_rk4=twin_rk4, closure=closure, closure_rk4=closure_rk4
    )


def test_free_motion_frictionless_twin_physics_equals_the_model(free_motion_frictionless):
    """Friction-free robot, 0.5 s under known torques, from a moving start (x0, xd0 set exactly).

    Integrated accurately (MuJoCo's RK4 at 0.25 ms; the model by RK4 at 0.5 ms, whose own
    truncation error is < 1e-12 against 1 ms steps), the twin's motion equals eq. (4): the only
    physical difference left is the soft loop closure (EQUALITY_SOLREF/SOLIMP), which keeps the
    loops closed to ~1e-7 m (asserted). The state therefore cannot differ by more than that
    order: bound 1e-7 m / 1e-7 rad on the pose and 1e-6 m/s, rad/s on the velocity
    (measured: 5e-10 and 9e-8)."""
    r = free_motion_frictionless
    e = np.abs(r["twin_rk4"] - r["model"]).max(axis=0)
    print(f"free motion, twin RK4 vs model: pose {e[:3]}, velocity {e[3:]}; closure {r['closure_rk4']:.1e} m")
    assert r["closure_rk4"] < 1e-6
    assert np.all(e[:3] <= 1e-7), e
    assert np.all(e[3:] <= 1e-6), e
    # the motion is not trivial: it moves centimetres and tenths of a radian
    excursion = np.abs(r["model"][:, :3] - X0).max(axis=0)
    assert excursion[0] > 0.03 and excursion[1] > 0.05 and excursion[2] > 0.1, excursion


def test_free_motion_frictionless_shipped_twin_differs_by_its_integrator_only(free_motion_frictionless):
    """The shipped twin (implicitfast, h = 0.5 ms) against the same model trajectory.

    Bound (derived): the semi-implicit Euler step v+ = v + h a, x+ = x + h v+ sums the velocity
    at the right end of each step, so its pose leads the exact one by the half step
    (h/2)(v(t) - v(0)) + O(h^2). Assert the pose error is that lead to within 10 % of
    (h/2) max|v - v0|, i.e. |e_x| <= 1.1 (h/2) max|v - v0| (measured: 2.2e-5 m, 5.2e-5 m, 2.1e-4 rad;
    the residual after removing the lead is <= 6.5 % of it). The velocity error is the integrator's
    discretisation error, estimated by halving the step (Richardson: for a method of order
    p >= 1, e(h) <= 2 |v_h - v_h/2| asymptotically; 1.25 x that bound is asserted, plus the
    1e-6 physical floor of the previous test). Measured 4.4e-6, 4.8e-6 m/s, 7.9e-5 rad/s, equal to
    the Richardson estimate: the error is first order in h."""
    r = free_motion_frictionless
    model, twin, fine = r["model"], r["twin"], r["twin_fine"]
    h = TIMESTEP
    dv = np.abs(model[:, 3:] - XD0)
    e_x = twin[:, :3] - model[:, :3]
    lead = h / 2 * (model[:, 3:] - XD0)
    scale = h / 2 * dv.max(axis=0)
    residual = np.abs(e_x - lead).max(axis=0)
    e = np.abs(twin - model).max(axis=0)
    richardson = 2.0 * np.abs(twin[:, 3:] - fine[:, 3:]).max(axis=0)
    print(
        f"shipped twin vs model: pose {e[:3]}, velocity {e[3:]}; lead residual/lead {residual / scale}; "
        f"Richardson velocity bound {richardson}; closure {r['closure']:.1e} m"
    )
    assert np.all(residual <= 0.1 * scale), (residual, scale)
    assert np.all(e[:3] <= 1.1 * scale), (e[:3], scale)
    assert np.all(e[3:] <= 1.25 * richardson + 1e-6), (e[3:], richardson)
    assert r["closure"] < 1e-6


def test_free_motion_with_friction_differs_by_the_coulomb_model_only(robot):
    """The bench's friction, 0.5 s from rest under 3 Nm sinusoids (several reversals per joint).

    The two Coulomb laws agree while a joint slides: MuJoCo's frictionloss then saturates at
    f_c and the model's f_c tanh(qd / 0.02 rad/s) is f_c to 1e-4 for |qd| > 0.1 rad/s. They
    differ only near zero velocity (stiction and MuJoCo's soft frictionloss, which switches
    sign ~1/b = 10 ms before the velocity crosses zero, b = 2 / (dmax * 0.02 s)), by at most
    2 f_c per joint. Bound (derived): the velocity error is at most the impulse of that
    mismatch, dV_k(t) = int_0^t sum_j |M_x^-1 J_j^T|_k 2 f_c,j [|qd_j| < 0.1 rad/s] dt (J_j the
    row of joint j in J_qx; the indicator from either trajectory), and the pose error at most
    its integral dX = int dV plus the integrator's half-step lead. Measured: e <= 36 % of the
    bound (1.1 mm, 1.4 mm, 7.5 mrad; 9 mm/s, 5 mm/s, 30 mrad/s). The friction model is right:
    the frictionless model misses the twin by far more than the model with friction does."""
    p = robot.params
    model_robot = Robot(p)
    n = N_FREE
    xd_zero = np.zeros(3)
    model = model_free_motion(model_robot, X0, xd_zero, torque_friction, n, rhs=forward_dynamics_fast)
    twin_sim = Twin(p, x0=X0)
    qa_dof, qp_dof, _ = robot_dofs(twin_sim)
    twin = np.zeros((n, 6))
    qd_twin = np.zeros((n, 6))
    for k in range(n):
        twin_sim.step(torque_friction(k * DT))
        twin[k] = np.concatenate([twin_sim.true_x(), twin_sim.true_xd()])
        qd_twin[k] = np.stack([twin_sim.data.qvel[qa_dof], twin_sim.data.qvel[qp_dof]], 1).reshape(-1)
    fc = np.stack([p.active_coulomb, p.passive_coulomb], 1).reshape(-1)  # (qa1, qp1, ..., qa3, qp3)
    band = 5 * 0.02
    rate = np.zeros((n, 3))
    for k in range(n):
        # the state before cycle k+1 is the one logged at the end of cycle k (start: at rest at X0)
        x, xd = (X0, xd_zero) if k == 0 else (model[k - 1, :3], model[k - 1, 3:])
        qdt = np.zeros(6) if k == 0 else qd_twin[k - 1]
        q = model_robot.inverse_kinematics(x)
        Jl = leg_rows(model_robot.jacobian_q_x(q, x))
        near = (np.abs(Jl @ xd) < band) | (np.abs(qdt) < band)
        G = np.abs(np.linalg.solve(model_robot.mass_matrix(q, x), Jl.T))
        rate[k] = G @ (2 * fc * near)
    dV = np.cumsum(rate, axis=0) * DT
    dX = np.cumsum(dV, axis=0) * DT + 1.1 * TIMESTEP / 2 * np.abs(model[:, 3:])
    err = np.abs(twin - model)
    ratio = np.concatenate([err[:, :3] / dX, err[:, 3:] / dV], axis=1).max(axis=0)
    no_friction = model_free_motion(Robot(frictionless(p)), X0, xd_zero, torque_friction, n, rhs=forward_dynamics_fast)
    err_nf = np.abs(twin - no_friction).max(axis=0)
    print(f"with friction: twin vs model {err.max(axis=0)}; error / bound {ratio}; frictionless model vs twin {err_nf}")
    assert np.all(ratio <= 1.0), ratio
    assert np.all(err.max(axis=0)[:3] < err_nf[:3] / 3), (err.max(axis=0), err_nf)
    assert np.abs(model[:, :3] - X0).max() > 0.01  # it does move


def test_fast_forward_dynamics_is_forward_dynamics(robot):
    """The compiled path used for the long friction run computes Robot.forward_dynamics exactly
    (sliding and near-zero joint velocities, with and without friction)."""
    rng = np.random.default_rng(3)
    for p in (robot.params, frictionless(robot.params)):
        r = Robot(p)
        for x, _ in random_poses(r, 20, seed=11):
            xd = rng.normal(0.0, 0.2, 3) * rng.choice([1.0, 0.01])
            tau = rng.normal(0.0, 3.0, 3)
            np.testing.assert_allclose(
                forward_dynamics_fast(r, x, xd, tau), forward_dynamics(r, x, xd, tau), rtol=1e-9, atol=1e-9
            )


# ------------------------------------------------------- 3. loop closure in motion
def test_loop_closure_during_a_fast_motion():
    """Shipped free_motion_0.42 (0.42 m/s peak): the twin's loops stay closed to < 0.1 mm.
    (Oracle classifier: the test is about the twin, not about trained weights.)"""
    res = run(load_scenario("free_motion_0.42").replace({"classifier": "oracle"}))
    log = res.log
    speed = np.linalg.norm(log["xd"][:, :2], axis=1)
    print(f"free_motion_0.42: peak speed {speed.max():.3f} m/s, max closure {log['closure'].max():.2e} m")
    assert speed.max() > 0.4
    assert log["closure"].max() < 1e-4
    assert log["f_contact"].size == 0 or np.all(log["f_contact"] == 0)


# ------------------------------------------------------- 4. quasi-static push
def test_quasi_static_push_contact_force_is_the_obstacle_spring_force(robot):
    """The impedance law (eq. 6, model state from Robot.update with the twin's true joint
    angles and velocities) drives the platform ~6 cm past a 10 N/mm obstacle and holds it: at
    rest the twin's contact force equals stiffness x deflection (obstacle_displacement) within
    1 % (measured 1e-8), at about 100 N, and the loops stay closed (< 0.1 mm) under it."""
    p = robot.params
    r, k = 0.02, 10.0
    n = np.array([0.0, 1.0])
    x0 = np.zeros(3)
    gap = 1e-3
    twin = Twin(
        p,
        [
            Obstacle(
                "collision",
                tuple(x0[:2] + (PLATFORM_COLLISION_RADIUS + r + gap) * n),
                r,
                mount="fixed",
                stiffness=k * 1e3,
            )
        ],
        x0=x0,
    )
    K, D_xi = np.array([2000.0, 2000.0, 85.0]), np.ones(3)
    # equilibrium: K (d - gap - delta) = k delta  ->  100 N at delta = 10 mm for d = gap + 10 mm (1 + k / K)
    depth = gap + 0.010 * (1 + k * 1e3 / K[0])
    qa_adr = [int(twin.model.joint(f"qa{i}").qposadr[0]) for i in (1, 2, 3)]
    x_guess, closure = x0.copy(), 0.0
    for i in range(1200):
        s = min(i * DT / 0.4, 1.0)
        x_d = x0.copy()
        x_d[:2] += depth * s * s * (3 - 2 * s) * n
        st = robot.update(twin.data.qpos[qa_adr], twin.true_qd_a(), x_guess=x_guess)
        x_guess = st.x
        twin.step(st.J_xqa.T @ impedance_force(st, K, D_xi, x_d, np.zeros(3), np.zeros(3)))
        closure = max(closure, twin.loop_closure_error())
    c = twin.contact()
    spring = k * 1e3 * twin.obstacle_displacement(0)
    err = np.linalg.norm(c.total[0] - spring) / np.linalg.norm(spring)
    print(
        f"push: contact {np.linalg.norm(c.total[0]):.3f} N, spring {np.linalg.norm(spring):.3f} N, "
        f"relative error {err:.1e}, closure {closure:.1e} m"
    )
    assert np.linalg.norm(twin.true_xd()) < 1e-3  # settled
    assert c.bodies and set(c.bodies) == {"platform"}
    assert 90.0 <= c.force[0] <= 115.0
    assert c.force[0] == pytest.approx(np.linalg.norm(c.total[0]))
    assert err <= 0.01
    assert closure < 1e-4


# ------------------------------------------- 4b. ground-truth wrench from MuJoCo alone
def test_loop_velocity_map_from_mujocos_constraints_is_eq_1(robot, poses):
    """MuJoCo's connect-equality Jacobian gives the leg velocities that keep the loops closed:
    G = [-A_legs^-1 A_x; I] must equal the (qa_i, qp_i) rows of J_qx (eq. 1) stacked on I."""
    twin = Twin(robot.params)
    for x, q in poses[:5]:
        twin.reset(x)
        expected = np.vstack([leg_rows(robot.jacobian_q_x(q, x)), np.eye(3)])
        assert rel_err(twin.loop_velocity_map(), expected) < 1e-10


def test_ground_truth_wrench_is_mujocos_and_equals_the_models_projection(robot, poses):
    """Twin.platform_wrench maps forces on the robot to the platform coordinates with MuJoCo's
    contact-point Jacobians (mj_jac) and its loop-closure Jacobian only. At a closed pose it must
    equal the model's virtual-work projection sum_k J_xC,x^T f_k (eq. 3b) for pushes on every
    body (each link at several points, the platform off-centre) and for several pushes at once;
    both are exact, so they agree to rounding (measured 3e-15, asserted 1e-9 relative)."""
    twin = Twin(robot.params)
    rng = np.random.default_rng(7)
    worst = 0.0
    for x, q in poses[:4]:
        twin.reset(x)
        points, forces, bodies, model_sum = [], [], [], np.zeros(3)
        for chain in (1, 2, 3):
            for link in (1, 2):
                for s in (0.2, 0.9):
                    f = rng.normal(0.0, 20.0, 2)
                    p = robot.contact_point(q, x, chain, link, s)
                    expected = robot.contact_jacobian(q, x, chain, link, s).T @ f
                    got = twin.platform_wrench([p], [f], [f"chain{chain}_link{link}"])
                    worst = max(worst, rel_err(got, expected))
                    assert rel_err(got, expected) < 1e-9, (chain, link, s)
                    points.append(p)
                    forces.append(f)
                    bodies.append(f"chain{chain}_link{link}")
                    model_sum += expected
        r_local = np.array([0.08, -0.11])
        f = rng.normal(0.0, 20.0, 2)
        p = robot.platform_point(x, r_local)
        expected = robot.platform_point_jacobian(x, r_local).T @ f
        assert rel_err(twin.platform_wrench([p], [f], ["platform"]), expected) < 1e-9
        points.append(p)
        forces.append(f)
        bodies.append("platform")
        model_sum += expected
        assert rel_err(twin.platform_wrench(points, forces, bodies), model_sum) < 1e-9
    print(f"MuJoCo ground truth vs the model's projection: worst relative difference {worst:.1e}")


@pytest.mark.parametrize("chain, link, s", [(2, 2, 0.5), (1, 1, 0.7), (3, 2, 0.3)])
def test_ground_truth_wrench_balances_the_motors_at_rest(robot, chain, link, s):
    """Statics of eq. (4) on the frictionless horizontal bench: when the robot rests pressing a link
    into an obstacle, M_x xdd = F_m + F_ext with xdd = xd = 0, so the twin's ground-truth wrench
    (contact().wrench_x, from MuJoCo's Jacobians) is -F_m = -J_xqa^-T tau_applied. The impedance
    law presses the link's point ~1 cm into a 10 N/mm obstacle (20-40 N); settled, the two
    agree to the constraint solver's tolerance (measured 3e-13 to 2e-9 relative, asserted 1e-6)."""
    z = np.zeros(3)
    p = frictionless(robot.params)
    model = Robot(p)
    x0 = np.zeros(3)
    q0 = model.inverse_kinematics(x0)
    point = model.contact_point(q0, x0, chain, link, s)
    axis = model.contact_point(q0, x0, chain, link, 1.0) - model.contact_point(q0, x0, chain, link, 0.0)
    n = np.array([-axis[1], axis[0]]) / np.linalg.norm(axis)
    J_c = model.contact_jacobian(q0, x0, chain, link, s)
    w = np.linalg.solve(model.mass_matrix(q0, x0), J_c.T @ n)
    dx = w / (n @ J_c @ w)  # platform displacement that moves the point 1 m along n (first order)
    r = 0.02
    twin = Twin(p, [Obstacle("collision", tuple(point + (LINK_RADIUS + r + 1e-3) * n), r, **PAPER_FIXTURE)], x0=x0)
    K, D_xi = np.array([2000.0, 2000.0, 85.0]), np.ones(3)
    qa_adr = [int(twin.model.joint(f"qa{i}").qposadr[0]) for i in (1, 2, 3)]
    x_guess = x0.copy()
    for i in range(1500):
        a = min(i * DT / 0.4, 1.0)
        x_d = x0 + 0.012 * a * a * (3 - 2 * a) * dx
        st = model.update(twin.data.qpos[qa_adr], twin.true_qd_a(), x_guess=x_guess)
        x_guess = st.x
        twin.step(st.J_xqa.T @ impedance_force(st, K, D_xi, x_d, z, z))
    c = twin.contact()
    assert set(c.bodies) == {f"chain{chain}_link{link}"} and c.force[0] > 20.0
    assert np.linalg.norm(twin.true_xd()) < 1e-6  # at rest
    x = twin.true_x()
    F_m = np.linalg.solve(model.jacobian_x_qa(model.inverse_kinematics(x), x).T, twin.tau_applied)
    err = rel_err(c.wrench_x, -F_m)
    print(f"at rest, {c.force[0]:.1f} N on chain {chain} link {link}: |F_ext + F_m| / |F_m| = {err:.1e}")
    assert err < 1e-6


# ------------------------------------------------------- 5. impact physics
def kelvin_voigt_peak(m: float, v: float, k: float, m_ob: float, zeta: float) -> float:
    """Peak contact force of mass m at speed v on an obstacle of moving mass m_ob, spring k and
    damper c = 2 zeta sqrt(k m_ob) (as the twin builds it): hard plastic contact -> common speed
    m v / (m + m_ob), then a damped oscillation of m + m_ob; the robot feels m / (m + m_ob) of it."""
    M = m + m_ob
    c = 2 * zeta * np.sqrt(k * m_ob)
    w, z = np.sqrt(k / M), c / (2 * np.sqrt(k * M))
    wd = w * np.sqrt(1 - z**2)
    t = np.linspace(0.0, np.pi / wd, 20001)
    v1 = m * v / M
    x = v1 / wd * np.exp(-z * w * t) * np.sin(wd * t)
    xd = v1 * np.exp(-z * w * t) * (np.cos(wd * t) - z * w / wd * np.sin(wd * t))
    return float((m / M * (k * x + c * xd)).max())


IMPACTS = [  # (body, chain, link, s, pose, normal or side, v m/s, k N/mm)
    ("platform", None, None, None, (0.0, 0.0, 0.0), (0.0, 1.0), 0.25, 10.0),  # the bench, paper Fig. 8a
    ("platform", None, None, None, (0.03, -0.02, 0.1), (0.6, -0.8), 0.4, 10.0),
    ("platform", None, None, None, (0.0, 0.0, 0.0), (-1.0, 0.0), 0.1, 75.0),  # a hand's spring constant
    ("link", 1, 2, 0.5, (0.0, 0.0, 0.0), 1, 0.25, 10.0),
    ("link", 2, 1, 0.5, (0.0, 0.0, 0.0), 1, 0.4, 10.0),
    ("link", 3, 2, 0.5, (0.0, 0.0, 0.0), 1, 0.1, 75.0),
]


def impact(params: RobotParams, body, chain, link, s, pose, side, v, k, r=0.02, T=0.12):
    """Zero motor torque throughout; the body starts 0.1 mm from the obstacle at normal speed v,
    moving in the direction x_dot ~ M_x^-1 J_c^T n that a force along n produces (a 1-DOF impact)."""
    robot = Robot(params)
    x0 = np.array(pose, float)
    q0 = robot.inverse_kinematics(x0)
    if body == "platform":
        n = np.asarray(side, float) / np.linalg.norm(side)
        c, s_ = np.cos(x0[2]), np.sin(x0[2])
        J_c = robot.platform_point_jacobian(x0, PLATFORM_COLLISION_RADIUS * np.array([[c, s_], [-s_, c]]) @ n)
        centre = x0[:2] + (PLATFORM_COLLISION_RADIUS + r + 1e-4) * n
        label = "platform"
    else:
        axis = robot.contact_point(q0, x0, chain, link, 1.0) - robot.contact_point(q0, x0, chain, link, 0.0)
        n = side * np.array([-axis[1], axis[0]]) / np.linalg.norm(axis)
        J_c = robot.contact_jacobian(q0, x0, chain, link, s)
        centre = robot.contact_point(q0, x0, chain, link, s) + (LINK_RADIUS + r + 1e-4) * n
        label = f"chain{chain}_link{link}"
    gaps = body_gaps(robot, x0, centre, r)
    assert min(g for b, g in gaps.items() if b != label) > 0.01  # only the intended body is near
    M = robot.mass_matrix(q0, x0)
    w = np.linalg.solve(M, J_c.T @ n)
    m = 1.0 / float(n @ J_c @ w)
    ob = Obstacle("collision", tuple(centre), r, mount="fixed", stiffness=k * 1e3)
    twin = Twin(params, [ob], x0=x0)
    set_platform_velocity(twin, robot, v * m * w)  # n^T J_c x_dot = v
    peak, t_peak, closure, bodies = 0.0, 0.0, 0.0, set()
    for _ in range(int(round(T / DT))):
        twin.step(np.zeros(3))
        reading = twin.contact()
        bodies |= set(reading.bodies)
        closure = max(closure, twin.loop_closure_error())
        if reading.max_force > peak:
            peak, t_peak = reading.max_force, twin.time
    return dict(
        peak=peak,
        t_peak=t_peak,
        m=m,
        closure=closure,
        bodies=bodies,
        label=label,
        ob=ob,
        predicted=v * np.sqrt(k * 1e3 * m),
        quarter=np.pi / 2 * np.sqrt(m / (k * 1e3)),
    )


@pytest.mark.parametrize("case", IMPACTS, ids=lambda c: f"{c[0]}{c[1] or ''}{c[2] or ''}-{c[6]}mps-{c[7]}Npmm")
def test_impact_peaks_at_v_sqrt_k_m(robot, case):
    """Motors passive, the bench's friction: the peak is within 15 % of v sqrt(k m), m the reflected
    mass 1 / (n^T J_c M_x^-1 J_c^T n), and comes at the quarter period (pi/2) sqrt(m/k) (within
    25 %, +-2 ms of sampling). Measured ratios 0.92-0.96 (friction and the obstacle's damping take
    energy); the bench case (platform, 0.25 m/s, 10 N/mm) gives 45.6 N of v sqrt(k m) = 49.4 N.

    Friction-free, the twin must match the 1-DOF contact model with the obstacle's own mass and
    damping (kelvin_voigt_peak) within 3 % (measured -0.9 % to +1.6 %): the 2-D, closed-chain
    impact is the spring-mass impact, and the obstacle's mass (0.02 kg) is small against m."""
    body, chain, link, s, pose, side, v, k = case
    r = impact(robot.params, body, chain, link, s, pose, side, v, k)
    ratio = r["peak"] / r["predicted"]
    print(
        f"{body} {chain} {link}: m = {r['m']:.2f} kg, peak {r['peak']:.1f} N, v sqrt(km) "
        f"{r['predicted']:.1f} N, ratio {ratio:.3f}, t_peak {r['t_peak'] * 1e3:.0f} ms "
        f"(quarter period {r['quarter'] * 1e3:.1f} ms)"
    )
    assert r["bodies"] == {r["label"]}
    assert r["ob"].pad_mass < 0.01 * r["m"]
    assert abs(ratio - 1.0) <= 0.15
    assert abs(r["t_peak"] - r["quarter"]) <= 0.25 * r["quarter"] + 2e-3
    assert r["closure"] < 1e-4  # also under 50-130 N impacts
    if body == "platform" and v == 0.25 and k == 10.0:
        assert 3.85 < r["m"] < 3.95  # docs/design.md: M_x ~ 3.9 kg
        assert r["predicted"] == pytest.approx(50.0, rel=0.03)
    nf = impact(frictionless(robot.params), body, chain, link, s, pose, side, v, k)
    kv = kelvin_voigt_peak(nf["m"], v, k * 1e3, nf["ob"].pad_mass, nf["ob"].pad_damping_ratio)
    print(f"   frictionless: peak {nf['peak']:.2f} N, spring-damper-mass model {kv:.2f} N ({nf['peak'] / kv - 1:+.2%})")
    assert nf["peak"] == pytest.approx(kv, rel=0.03)


def test_contact_is_frictionless_unless_the_obstacle_says_otherwise(robot):
    """A frictionless obstacle (the default) only pushes along the contact normal; robot geoms must
    not bring MuJoCo's default friction (1.0) into the contact (which takes the larger of the two)."""
    for friction in (0.0, 0.5):
        p = robot.params
        x0 = np.zeros(3)
        q0 = robot.inverse_kinematics(x0)
        axis = robot.contact_point(q0, x0, 1, 2, 1.0) - robot.contact_point(q0, x0, 1, 2, 0.0)
        n = np.array([-axis[1], axis[0]]) / np.linalg.norm(axis)
        centre = robot.contact_point(q0, x0, 1, 2, 0.5) + (LINK_RADIUS + 0.02 + 1e-4) * n
        twin = Twin(
            p, [Obstacle("collision", tuple(centre), 0.02, mount="fixed", stiffness=1e4, friction=friction)], x0=x0
        )
        set_platform_velocity(twin, robot, np.array([0.3, 0.0, -0.5]))  # oblique: the link slides
        tangential = 0.0
        for _ in range(30):
            twin.step(np.zeros(3))
            d = twin.data
            for i in range(d.ncon):
                con = d.contact[i]
                assert con.dim == (1 if friction == 0 else 3)
                f6 = np.zeros(6)
                mujoco.mj_contactForce(twin.model, d, i, f6)
                tangential = max(tangential, float(np.linalg.norm(f6[1:3])))
                assert con.friction[0] == pytest.approx(friction if friction else 0.0, abs=1e-4)
        if friction == 0.0:
            assert tangential == 0.0
        else:
            assert tangential > 0.0


# ------------------------------------------------------- 6. clamping squeeze
def test_clamping_is_a_squeeze_that_grows_as_the_elbow_closes():
    """clamping_chain1_0.05 without reaction, with the earlier soft hand (10 N/mm pads on a 10 N/mm
    arm, 0.3 kg; reachable by explicit keys): both links of chain 1 press on the object at the same
    time (squeeze > 0, the contact bodies are chain1_link1 and chain1_link2) and the squeeze grows
    monotonically (within 0.2 N of noise) while the elbow angle qp_1 closes the clamping angle
    pi - qp_1, correlated positively with qp_1. (The ISO/TS 15066 hand: tests/test_squeeze.py.)"""
    soft_hand = {"mount": "held", "stiffness": 10.0, "anchor_stiffness": 10.0, "mass": 0.3, "damping_ratio": 1.0}
    sc = load_scenario("clamping_chain1_0.05").replace({"obstacle": soft_hand, "controller.reaction.strategy": "none"})
    setup = build(sc)
    twin = setup.twin
    log = setup.loop().run(setup.task.end_time + 0.05)
    reading = twin.contact()
    assert {"chain1_link1", "chain1_link2"} <= set(reading.bodies)
    assert reading.squeeze[0] > 0
    sq = log["squeeze"][:, 0]
    t = log["t"]
    true_robot = Robot(twin.params)
    qp1 = np.array([true_robot.inverse_kinematics(x)[1] for x in log["x"]])
    onset = int(np.argmax(sq > 0))
    phase = slice(onset, int(np.searchsorted(t, setup.task.end_time)))
    sq_p, qp_p = sq[phase], qp1[phase]
    assert sq[onset] > 0 and np.all(sq_p > 0)  # once both touch, both keep pressing
    assert t[phase][-1] - t[onset] > 1.0  # a long squeeze phase
    assert np.all(np.diff(qp_p) > 0)  # the elbow closes throughout
    drawdown = float((np.maximum.accumulate(sq_p) - sq_p).max())
    growth = sq_p[-1] - sq_p[0]
    corr = float(np.corrcoef(sq_p, qp_p)[0, 1])
    slope = np.polyfit(np.rad2deg(qp_p), sq_p, 1)[0]
    print(
        f"clamping: squeeze from {sq_p[0]:.2f} N to {sq_p[-1]:.2f} N over {t[phase][-1] - t[onset]:.2f} s, "
        f"qp1 {np.rad2deg(qp_p[0]):.2f} -> {np.rad2deg(qp_p[-1]):.2f} deg, {slope:.2f} N/deg, corr {corr:.4f}, "
        f"max drawdown {drawdown:.3f} N"
    )
    assert drawdown <= 0.2
    assert growth > 20.0
    assert corr > 0.95 and slope > 0
    # the log agrees with the sensor reading: f_C (larger link force) >= squeeze (smaller one)
    assert np.all(log["f_contact"][phase, 0] >= sq_p)


# ------------------------------------------------------- 9. placement
PLACEMENTS = [  # (start, goal, speed, body, chain, link, s, at)
    ((0.0, -0.10, 0.0), (0.0, 0.15, 0.0), 0.25, "platform", 1, 1, 0.5, 0.7),
    ((0.05, 0.05, 0.0), (-0.08, -0.06, 0.0), 0.3, "platform", 1, 1, 0.5, 0.4),
    ((0.0, 0.0, 0.0), (0.0919, 0.0771, 0.0), 0.4, "link", 1, 2, 0.5, 0.5),
    ((0.0, 0.0, 0.0), (-0.1, 0.05, 0.0), 0.25, "link", 2, 1, 0.6, 0.5),
    ((0.0, 0.0, 0.0), (0.05, -0.1, 0.0), 0.25, "link", 3, 2, 0.3, 0.6),
]


@pytest.mark.parametrize("case", PLACEMENTS, ids=lambda c: f"{c[3]}-{c[4]}{c[5]}-at{c[7]}")
def test_place_collision_first_contact_is_the_intended_body_at_the_fraction(robot, case):
    """The obstacle sits CLEARANCE (0.1 mm) ahead of the body at fraction `at`: first contact comes
    right then (within 1 ms sampling plus the time to close 0.1 mm), on the intended body only."""
    start, goal, speed, body, chain, link, s, at = case
    motion = plan_point_to_point(np.array(start), np.array(goal), speed)
    r = 0.02
    centre = place_collision(robot, motion, body, r, chain, link, s, at)
    t_first, bodies = first_contact(robot, motion, centre, r)
    t_at = motion.start_time + at * motion.duration
    label = "platform" if body == "platform" else f"chain{chain}_link{link}"
    assert bodies == [label]
    assert t_at - 1e-3 <= t_first <= t_at + 5e-3, (t_first, t_at)


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_place_clamping_puts_the_object_against_both_links_at_the_fraction(robot, chain):
    """At fraction `at` the object is CLEARANCE (0.1 mm) from link 1 and from link 2 of the chain and
    far from every other body; both gaps are closing, so each link touches after CLEARANCE / its
    closing rate (a few ms to tens of ms at 0.05 m/s), and first_contact finds the one that comes
    first (within 2 ms), with the other following within the same rule. Pads face the two links."""
    from parasafe.sim.placement import CLEARANCE

    goals = {1: (0.1016, -0.0639, 0.0), 2: (0.0031, 0.12, 0.0), 3: (-0.1045, -0.0590, 0.0)}  # close the elbow
    motion = plan_point_to_point(np.zeros(3), np.array(goals[chain]), 0.05)
    at, r = 0.4, 0.02
    centre, pads = place_clamping(robot, motion, chain, r, at)
    t_at = motion.start_time + at * motion.duration
    links = [f"chain{chain}_link1", f"chain{chain}_link2"]
    g0 = body_gaps(robot, motion.at(t_at)[0], centre, r)
    g1 = body_gaps(robot, motion.at(t_at + 1e-3)[0], centre, r)
    for b in links:
        assert g0[b] == pytest.approx(CLEARANCE, abs=1e-9)
        assert g1[b] < g0[b]  # closing
    assert min(g for b, g in g0.items() if b not in links) > 0.01
    t_touch = {b: t_at + CLEARANCE / ((g0[b] - g1[b]) / 1e-3) for b in links}
    t_first, bodies = first_contact(robot, motion, centre, r)
    first = min(t_touch, key=t_touch.get)
    assert bodies[0] == first and set(bodies) <= set(links)
    assert abs(t_first - t_touch[first]) <= 2e-3
    np.testing.assert_allclose(np.linalg.norm(pads, axis=1), 1.0)


COLLISION_SCENARIOS = [name for name in library() if "collision" in name]


def test_every_shipped_collision_scenario_exists():
    assert len(COLLISION_SCENARIOS) >= 8


@pytest.mark.parametrize("name", COLLISION_SCENARIOS)
def test_shipped_collision_scenario_first_touches_the_intended_body(name):
    """In the twin (closed loop, model error and sensor noise as shipped), the first body to touch
    the obstacle is the one the scenario names, within 5 ms of the planned first contact. Run until
    just after the planned contact (the reaction does not matter for who touches first)."""
    sc = load_scenario(name)
    ob = sc.obstacle
    check = build(sc.replace({"controller.reaction.strategy": "none"})).check
    t_plan = check["planned_first_contact_s"]
    label = "platform" if ob.body == "platform" else f"chain{ob.chain}_link{ob.link}"
    assert check["planned_bodies"] == [label]
    res = run(sc.replace({"duration": t_plan + 0.03, "classifier": "oracle"}))
    touched, times = list(res.log["touched_bodies"]), res.log["touched_times"]
    print(f"{name}: touched {touched} at {times}, planned {t_plan:.3f} s")
    assert touched and touched[0] == label
    assert abs(times[0] - t_plan) <= 5e-3


# ------------------------------------------------------- 8. model error
def _ratios(true: RobotParams, p: RobotParams, names) -> np.ndarray:
    """true / file value of every nonzero entry of the named parameters (a zero must stay zero)."""
    t = np.concatenate([np.atleast_1d(np.asarray(getattr(true, n), float)) for n in names])
    b = np.concatenate([np.atleast_1d(np.asarray(getattr(p, n), float)) for n in names])
    assert np.all(t[b == 0] == 0)
    return t[b != 0] / b[b != 0]


MASSES = ("m1", "m2", "m_platform")
INERTIAS = ("i1", "i2", "i_platform")
FRICTIONS = ("active_viscous", "active_coulomb", "passive_viscous", "passive_coulomb")
GEOMETRY = (
    "base_radius",
    "base_position_angle",
    "base_frame_angle",
    "platform_radius",
    "platform_angle",
    "l1",
    "l2",
    "elbow",
)


@pytest.mark.parametrize("seed", [0, 1, 7])
def test_model_error_perturbs_within_the_stated_bounds(robot, seed):
    from parasafe.sim.settings import ParameterPerturbation

    p = robot.params
    err = ParameterPerturbation(mass=0.05, inertia=0.08, friction=0.2, seed=seed)
    true, nominal = err.apply(p)
    for names, bound in ((MASSES, 0.05), (INERTIAS, 0.08), (FRICTIONS, 0.2)):
        r = _ratios(true, p, names)
        assert np.all(np.abs(r - 1.0) <= bound + 1e-12), (names, r)
        assert np.any(np.abs(r - 1.0) > 0.05 * bound)  # actually perturbed
        assert len(np.unique(np.round(r, 12))) > 1  # per body / chain, not one factor
    for n in GEOMETRY + ("c1", "c2", "torque_limit", "active_limits"):
        np.testing.assert_array_equal(getattr(true, n), getattr(p, n))  # geometry untouched
    assert nominal is p  # the controller keeps the file
    # the twin runs with the perturbed ("true") values
    twin = Twin(true)
    m = twin.model
    np.testing.assert_allclose([m.body(f"link1_{i}").mass[0] for i in (1, 2, 3)], true.m1)
    np.testing.assert_allclose(m.body("platform").mass[0], true.m_platform)
    np.testing.assert_allclose(
        [m.dof_frictionloss[m.joint(f"qa{i}").dofadr[0]] for i in (1, 2, 3)], true.active_coulomb
    )


def test_model_error_is_reproducible_per_seed(robot):
    from parasafe.sim.settings import ParameterPerturbation

    p = robot.params
    a, _ = ParameterPerturbation(seed=3).apply(p)
    b, _ = ParameterPerturbation(seed=3).apply(p)
    c, _ = ParameterPerturbation(seed=4).apply(p)
    names = MASSES + INERTIAS + FRICTIONS
    np.testing.assert_array_equal(_ratios(a, p, names), _ratios(b, p, names))
    assert not np.allclose(_ratios(a, p, names), _ratios(c, p, names))
    none_true, none_nominal = ParameterPerturbation.none().apply(p)
    np.testing.assert_array_equal(_ratios(none_true, p, names), 1.0)


def test_model_error_geometry_gives_the_controller_the_symmetric_nominal_geometry(robot):
    """geometry=True: the twin keeps the per-chain (calibrated) geometry, the controller gets the
    mean lengths and radii; through the scenario runner the controller's robot is that nominal one."""
    from parasafe.sim.settings import ParameterPerturbation

    p = robot.params
    true, nominal = ParameterPerturbation(geometry=True, seed=2).apply(p)
    for n in ("l1", "l2", "base_radius"):
        np.testing.assert_array_equal(getattr(true, n), getattr(p, n))
        np.testing.assert_allclose(getattr(nominal, n), np.full(3, np.mean(getattr(p, n))))
        assert np.ptp(getattr(p, n)) > 0  # the bench is not symmetric
    for n in MASSES + INERTIAS + FRICTIONS:
        np.testing.assert_array_equal(getattr(nominal, n), getattr(p, n))  # nominal inertia = the file
    sc = load_scenario("free_motion_0.05").replace(
        {
            "twin.perturbation.geometry": True,
            "twin.perturbation.mass": 0.0,
            "twin.perturbation.inertia": 0.0,
            "twin.perturbation.friction": 0.0,
            "classifier": "oracle",
        }
    )
    setup = build(sc)
    twin, controller = setup.twin, setup.controller
    np.testing.assert_array_equal(twin.params.l1, p.l1)
    np.testing.assert_allclose(controller.robot.params.l1, np.full(3, np.mean(p.l1)))
    np.testing.assert_allclose(controller.robot.params.base_radius, np.full(3, np.mean(p.base_radius)))


@pytest.mark.parametrize(
    "bad",
    [dict(mass=1.0), dict(inertia=-0.1), dict(friction=float("nan")), dict(mass="0.1"), dict(seed=1.5)],
)
def test_model_error_rejects_impossible_settings(bad):
    from parasafe.errors import InputError
    from parasafe.sim.settings import ParameterPerturbation

    ((name, value),) = bad.items()
    with pytest.raises(InputError, match=f"ParameterPerturbation.{name}") as info:
        ParameterPerturbation(**bad)
    assert repr(value) in str(info.value)
