"""The safe states act on the robot as it moves after the trip (control.supervisor, docs/controller_api.md
"Safe states"): a trip injected at speed in safe zero-g or the brake stops the platform within the
distance its damping allows, and it never leaves the workspace or the joints' trip values; the
brake's release of a squeeze never pushes past the limit it tripped on."""

from __future__ import annotations

import numpy as np
import pytest

import parasafe
from parasafe import _core
from parasafe.control.core_config import supervisor_config
from parasafe.control.modes import Mode
from parasafe.control.settings import SupervisorSettings
from parasafe.control.supervisor import SAFE_STATE, Fault
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario

# the twin's parameters equal to the model's (friction stays perturbed: it only dissipates), so
# that the damping the safe state applies with the model's M_x is the one the platform feels
EXACT_INERTIA = {"twin.perturbation.mass": 0.0, "twin.perturbation.inertia": 0.0}


def _run_with_trip(name, fault, y_trip, changes, duration=1.2):
    """Scenario ``name``; the supervisor trips ``fault`` once the true platform passes y = ``y_trip``
    (m). Per cycle after the trip: true pose, true velocity, the model's M_x and J_xqa there."""
    sc = load_scenario(name).replace(changes)
    setup = build(sc, warn=False)
    ctl, twin, loop = setup.controller, setup.twin, setup.loop()
    robot, rows = ctl.robot, []
    for _ in range(int(round(duration / twin.control_dt))):
        if ctl.supervisor.reason is None and twin.true_x()[1] >= y_trip:
            ctl.supervisor.trip(fault, twin.time, "injected at speed")
        measured = twin.true_x().copy()  # the pose of the sample this cycle's command is computed from
        cmd = loop.step()
        if ctl.supervisor.reason is not None:
            assert cmd.mode == SAFE_STATE[Fault(fault)]
            q, x = twin.true_q(), twin.true_x()
            st = robot.update(q[0::3], twin.true_qd_a(), q_guess=q)
            rows.append((x.copy(), twin.true_xd().copy(), q[0::3].copy(), st.M.copy(), st.J_xqa.copy()))
            # the safe state's model follows the robot: the command's pose is this cycle's FK of the
            # measured joints (the encoders' quantisation apart), not the pose at the trip
            assert np.abs(np.asarray(cmd.x) - measured).max() < 1e-4
    assert rows, "the motion never reached the trip point"
    return ctl, rows


def _schur_min(M):
    """Smallest translational 'mass' of M_x: min over unit translational velocities of the kinetic
    energy's 2 E / |v|^2 with the rotation free (the Schur complement of M_phi,phi)."""
    S = M[:2, :2] - np.outer(M[:2, 2], M[2, :2]) / M[2, 2]
    return float(np.linalg.eigvalsh(S).min())


def _inside(ctl, rows):
    s = ctl.settings.supervisor
    lo, hi = ctl.robot.params.active_limits
    for x, _, qa, _, _ in rows:
        assert abs(x[0]) <= s.workspace_xy and abs(x[1]) <= s.workspace_xy, x
        assert abs(x[2]) <= s.workspace_phi, np.rad2deg(x[2])
        assert np.all(qa >= lo + s.joint_limit_margin) and np.all(qa <= hi - s.joint_limit_margin), qa


@pytest.mark.parametrize("fault", ["torque_limit", "workspace_limit"])  # safe_zero_g, safe_brake
def test_a_trip_at_speed_stops_within_the_damping_distance(fault):
    """A trip mid-motion at ~1 m/s, far from the limits. Energy: with the model's M_x equal to the
    twin's, safe zero-g's damping M_x / T_0 makes the kinetic energy's sqrt(2 E) = |xd|_M decay as
    exp(-t / T_0) (the Coriolis wrench does no work, friction only dissipates); the brake's joint
    damping D |qd_a|^2 = D xd^T (J J^T)^-1 xd >= D mu |xd|_M^2 (mu the smallest eigenvalue of
    M^-1 (J J^T)^-1 on the path) does so with T = 1 / (D mu). The translational speed is at most
    |xd|_M / sqrt(m_min) (m_min: the smallest Schur complement on the path), so the platform moves at
    most T |xd_0|_M / sqrt(m_min) after the trip, and it comes to rest."""
    ctl, rows = _run_with_trip("free_motion_1.0", fault, 0.05, EXACT_INERTIA)
    s = ctl.settings.supervisor
    x0, xd0, _, M0, _ = rows[0]
    assert np.linalg.norm(xd0[:2]) > 0.8  # at speed
    if SAFE_STATE[Fault(fault)] == Mode.SAFE_ZERO_G:
        T = s.zero_g_damping_s
    else:
        mu = min(np.linalg.eigvals(np.linalg.solve(M, np.linalg.inv(J @ J.T))).real.min() for _, _, _, M, J in rows)
        T = 1.0 / (s.brake_damping * mu)
    m_min = min(_schur_min(M) for *_, M, _ in rows)
    bound = T * np.sqrt(xd0 @ M0 @ xd0) / np.sqrt(m_min)
    X = np.array([r[0] for r in rows])
    path = np.sum(np.linalg.norm(np.diff(X[:, :2], axis=0), axis=1))
    print(f"\n{fault}: trip at {np.linalg.norm(xd0[:2]):.3f} m/s, moved {path * 1e3:.1f} mm <= {bound * 1e3:.1f} mm")
    assert path <= bound
    assert np.linalg.norm(rows[-1][1][:2]) < 1e-3  # at rest by the end
    _inside(ctl, rows)


@pytest.mark.parametrize("fault", ["torque_limit", "workspace_limit"])
def test_a_trip_at_speed_near_the_workspace_limit_stays_inside(fault):
    """The same trip 0.1 m before the |y| <= 0.25 m limit, at ~0.95 m/s: undamped zero-g would coast
    0.4 m and the brake 0.12 m; the virtual wall (within wall_band_xy of the limit) stops the
    platform inside the workspace and the joints' trip values, and it comes to rest there."""
    ctl, rows = _run_with_trip("free_motion_1.0", fault, 0.15, {})
    assert np.linalg.norm(rows[0][1][:2]) > 0.8
    _inside(ctl, rows)
    assert np.linalg.norm(rows[-1][1][:2]) < 1e-3


def test_the_brake_never_yields_past_the_limit_it_tripped_on():
    """A rotation towards the workspace limit (|phi| <= 40 deg), tripped at 1.2 rad/s on it
    inside the wall's band (the shipped clamping that used to trip so no longer does: the planner
    now stops the wrong chain's opening long before). The wall's spring at the trip already pushes
    back with K_phi d_0 (d_0: the depth in the band); the kinetic energy E_0 at the trip is all that
    can carry the platform further, so phi goes at most E_0 / (K_phi d_0) beyond its value at the
    trip, and the brake brings it back inside."""
    sc = load_scenario("free_motion_0.25").replace(
        motion={
            "start": [0.0, 0.0, 0.0],
            "goal": [0.0, 0.0, 39.8],
            "max_rotation_speed": 3.0,
            "max_rotation_acceleration": 60.0,
            "max_rotation_jerk": 6000.0,
        },
        duration=1.5,
    )
    setup = build(sc, warn=False)
    ctl, twin, loop = setup.controller, setup.twin, setup.loop()
    s = ctl.settings.supervisor
    phi, trip = [], None
    for _ in range(int(round(sc.duration / twin.control_dt))):
        loop.step()
        x, xd = twin.true_x(), twin.true_xd()
        if trip is None and abs(x[2]) > s.workspace_phi - 0.5 * s.wall_band_phi and abs(xd[2]) > 0.3:
            ctl.supervisor.trip("workspace_limit", twin.time, "tripped by the test in the wall's band")
            q = twin.true_q()
            M = ctl.robot.update(q[0::3], twin.true_qd_a(), q_guess=q).M
            trip = (x[2], 0.5 * xd @ M @ xd)
        if trip is not None:
            phi.append(x[2])
    assert trip is not None, "the rotation never entered the wall's band moving"
    assert ctl.mode == "safe_brake"
    phi0, E0 = trip
    depth0 = s.wall_band_phi - (s.workspace_phi - abs(phi0))
    bound = E0 / (s.wall_stiffness[2] * depth0)
    print(
        f"\nphi {np.rad2deg(phi0):.2f} deg at the trip, at most {np.rad2deg(max(phi)):.2f} deg after "
        f"(bound {np.rad2deg(phi0 + bound):.2f} deg)"
    )
    assert max(phi) <= phi0 + bound
    assert abs(phi[-1]) <= s.workspace_phi  # pushed back inside by the end


def test_without_a_model_the_safe_states_damp_the_measured_motor_velocities():
    """Zero-g and the brake with no model (the forward kinematics failed): tau = -D_brake qd_a, the
    measured motor velocities damped; torque-off stays zero."""
    qd = np.array([2.0, -1.0, 0.5])
    for fault in ("torque_limit", "workspace_limit", "encoder_jump"):
        robot = parasafe.load_robot()
        sup = _core.Supervisor(robot.core, supervisor_config(SupervisorSettings()))
        sup.trip(_core.Fault[Fault(fault).name], 0.0)
        tau = sup.safe_torque(None, qd)
        expected = np.zeros(3) if fault == "encoder_jump" else -SupervisorSettings().brake_damping * qd
        np.testing.assert_allclose(tau, expected, atol=0)
