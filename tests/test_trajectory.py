"""Specification of parasafe.control.trajectory: jerk-limited task and reaction
trajectories (paper Sec. III-E, footnote 5), sampled with absolute time."""

from __future__ import annotations

import math

import numpy as np
import pytest

from parasafe.control.trajectory import (
    REACTION_LIMITS_DEFAULT,
    TASK_LIMITS_DEFAULT,
    MotionLimits,
    PlannedTrajectory,
    hold,
    plan_point_to_point,
    plan_reaction,
)
from parasafe.errors import InputError

REL = 1e-6  # relative slack on sampled velocity and acceleration


def sample(traj: PlannedTrajectory, dt: float = 1e-4):
    """Times and states on a uniform grid over [start_time, end_time] (both included)."""
    n = max(2, int(math.ceil(traj.duration / dt)) + 1)
    ts = np.linspace(traj.start_time, traj.end_time, n)
    states = [traj.at(t) for t in ts]
    P = np.array([s[0] for s in states])
    V = np.array([s[1] for s in states])
    A = np.array([s[2] for s in states])
    return ts, P, V, A


def fd_jerk(ts, A):
    """Finite-difference jerk. Each entry is the mean jerk over one interval, so a
    profile whose jerk never exceeds j_max gives |entry| <= j_max up to rounding."""
    return np.diff(A, axis=0) / np.diff(ts)[:, None]


def jerk_ok(value, limit):
    # rounding of a difference of accelerations divided by dt ~ 1e-4 s: ~1e-10 relative
    return np.all(np.abs(value) <= limit * (1.0 + 1e-6) + 1e-9)


def assert_state(state, p, v, a, atol=1e-12):
    np.testing.assert_allclose(state[0], p, rtol=0, atol=atol)
    np.testing.assert_allclose(state[1], v, rtol=0, atol=atol)
    np.testing.assert_allclose(state[2], a, rtol=0, atol=atol)


def assert_derivatives_consistent(ts, P, V, A, jerk):
    """The velocity is the derivative of the position, the acceleration that of the velocity.

    Bounds of central differences for a profile whose jerk never exceeds ``jerk`` (per axis): the
    difference quotient of P misses V by h^2/6 times the third derivative, at most h^2 j / 6; that
    of V is the mean of A over [t - h, t + h], and A is j-Lipschitz: within j h / 2. Plus rounding.
    """
    dt = ts[1] - ts[0]
    j = np.asarray(jerk, float)
    err_v = np.abs((P[2:] - P[:-2]) / (2 * dt) - V[1:-1]).max(axis=0)
    err_a = np.abs((V[2:] - V[:-2]) / (2 * dt) - A[1:-1]).max(axis=0)
    assert np.all(err_v <= dt**2 * j / 6 * (1 + 1e-5) + 1e-9), (err_v, dt**2 * j / 6)
    assert np.all(err_a <= dt * j / 2 * (1 + 1e-5) + 1e-7), (err_a, dt * j / 2)


def random_state_within_limits(rng, lim: MotionLimits):
    """A moving state from which the limits can be kept: |v0|, |a0| within, and
    the velocity at which a0 can be brought to zero (v0 + a0|a0|/2j) within too."""
    vmax, amax, jmax = (np.array(x) for x in (lim.velocity, lim.acceleration, lim.jerk))
    while True:
        v0 = rng.uniform(-0.9, 0.9, 3) * vmax
        a0 = rng.uniform(-0.9, 0.9, 3) * amax
        if np.all(np.abs(v0 + a0 * np.abs(a0) / (2 * jmax)) <= 0.95 * vmax):
            return v0, a0


# --------------------------------------------------------------------------- MotionLimits


def test_motion_limits_are_stored_as_float_tuples():
    lim = MotionLimits(velocity=np.array([1, 2, 3]), acceleration=[4.0, 5.0, 6.0], jerk=(7, 8, 9))
    assert lim.velocity == (1.0, 2.0, 3.0) and lim.acceleration == (4.0, 5.0, 6.0) and lim.jerk == (7.0, 8.0, 9.0)
    assert all(isinstance(e, float) for e in lim.jerk)
    with pytest.raises(AttributeError):
        lim.velocity = (1.0, 1.0, 1.0)  # type: ignore[misc]


def test_default_task_limits_reach_1_5_m_s_within_0_15_m_with_the_bench_motors():
    """The default task limits: a rest-to-rest task reaches 1.5 m/s within 0.15 m of path,
    and what they ask of the platform at 1.5 m/s, M_x a + C_x xd of the bench's model, needs less
    than half of the 50 Nm motors at every pose with |x|, |y| <= 0.15 m, |phi| <= 20 deg, in every
    direction (the rest is left for the impedance law and a reaction)."""
    import parasafe
    from helpers import random_poses

    traj = plan_point_to_point([0.0, -0.2, 0.0], [0.0, 0.2, 0.0], 1.5)
    ts = np.arange(traj.start_time, traj.end_time, 1e-4)
    p, v = zip(*[traj.at(t)[:2] for t in ts])
    reached = int(np.argmax(np.linalg.norm(np.array(v)[:, :2], axis=1) >= 1.5 * (1 - 1e-6)))
    assert reached > 0 and np.array(p)[reached, 1] + 0.2 <= 0.15
    robot = parasafe.load_robot()
    a = TASK_LIMITS_DEFAULT.acceleration[0]
    worst = 0.0
    for x, q in random_poses(robot, 150, seed=7, xy=0.15, phi_deg=20.0):
        M, C_of, J = robot.mass_matrix(q, x), robot.coriolis_matrix, robot.jacobian_x_qa(q, x)
        for ang in np.linspace(0.0, 2 * np.pi, 16, endpoint=False):
            d = np.array([np.cos(ang), np.sin(ang), 0.0])
            tau = J.T @ (M @ (a * d) + C_of(q, x, 1.5 * d) @ (1.5 * d))
            worst = max(worst, float(np.abs(tau).max()))
    assert worst < 0.5 * robot.params.torque_limit, worst  # 20.7 Nm


PAPER_SPEEDS = (0.05, 0.25, 0.4, 0.42)  # m/s, the paper's experiments (Sec. IV: 0.05 to 0.42 m/s)


@pytest.mark.parametrize("speed", PAPER_SPEEDS)
@pytest.mark.parametrize(
    "start, goal",
    [
        ([0.0, 0.0, 0.0], [-0.1045, -0.0590, 0.0]),  # 0.12 m: the shortest motion of the shipped scenarios
        ([-0.1, -0.1, np.deg2rad(-10.0)], [0.12, 0.1, np.deg2rad(10.0)]),  # 0.30 m turning by 20 deg
    ],
)
def test_default_task_limits_let_the_papers_motions_reach_their_speed(start, goal, speed):
    """With the default acceleration, jerk and rotational limits a task motion reaches its
    requested speed on the scenarios' motions at every speed of the paper: reaching v from rest
    and back needs L >= v (v/a + a/j) where the acceleration limit is reached (v >= a^2/j), else
    L >= 2 v sqrt(v/j) (0.039 m at 0.42 m/s with the default j = 200 m/s^3), and the rotation of a
    turning motion must not bind first."""
    traj = plan_point_to_point(start, goal, speed)
    _, _, V, _ = sample(traj, dt=2e-4)
    assert np.linalg.norm(V[:, :2], axis=1).max() == pytest.approx(speed, rel=1e-6)


def _overshoot(limits: MotionLimits, v0: float = 0.42) -> float:
    """m, how far past the contact point a reaction with ``limits`` carries a task motion at v0
    (along +y, at the task's cruise: zero acceleration) before it turns back, 50 mm away."""
    traj = plan_reaction([0.0, 0.0, 0.0], [0.0, v0, 0.0], [0.0, 0.0, 0.0], [0.0, -0.05, 0.0], limits)
    _, P, _, _ = sample(traj, dt=1e-4)
    return float(P[:, 1].max())


def test_default_reaction_limits_stop_the_fastest_task_motion_sooner_than_the_task_limits():
    """A reaction must turn a contact around faster than the task moves. From the paper's fastest
    speed v0 = 0.42 m/s (a0 = 0) the time-optimal reversal keeps full deceleration through the
    turn: jerk -j for a/j, then -a until v = 0, so it carries on for
    v0 a/j - a^3/(6 j^2) + (v0 - a^2/(2j))^2 / (2a): 1.1 mm with the default reaction limits
    (a = 100 m/s^2, j = 1e5 m/s^3: caps, the controller lowers them to what the motors give,
    control.reactions.motor_limited), 18.2 mm with the task's (a = 12, j = 200, chosen to reach
    1.5 m/s within 0.15 m)."""
    v0 = 0.42

    def overshoot(limits):
        a, j = limits.acceleration[1], limits.jerk[1]
        assert v0 >= a * a / (2 * j)  # the deceleration reaches -a before the turn
        return v0 * a / j - a**3 / (6 * j**2) + (v0 - a * a / (2 * j)) ** 2 / (2 * a)

    reaction, task = _overshoot(REACTION_LIMITS_DEFAULT, v0), _overshoot(TASK_LIMITS_DEFAULT, v0)
    assert reaction == pytest.approx(overshoot(REACTION_LIMITS_DEFAULT), rel=1e-3)
    assert task == pytest.approx(overshoot(TASK_LIMITS_DEFAULT), rel=1e-3)
    assert reaction < task / 4


@pytest.mark.parametrize(
    "field, value",
    [
        ("velocity", (0.5, 0.0, 3.0)),
        ("velocity", (0.5, -1.0, 3.0)),
        ("acceleration", (10.0, 10.0, float("nan"))),
        ("jerk", (float("inf"), 1.0, 1.0)),
        ("jerk", (1.0, 1.0)),
        ("acceleration", "fast"),
    ],
)
def test_motion_limits_reject_bad_entries_naming_field_and_value(field, value):
    kwargs = dict(velocity=(0.5, 0.5, 3.0), acceleration=(10.0, 10.0, 60.0), jerk=(1e3, 1e3, 6e3))
    kwargs[field] = value
    with pytest.raises(InputError, match=field) as info:
        MotionLimits(**kwargs)
    assert repr(value) in str(info.value)
    assert isinstance(info.value, ValueError)


# --------------------------------------------------------------------------- point to point


@pytest.mark.parametrize("which", ["start", "goal"])
def test_point_to_point_refuses_an_angle_that_is_surely_degrees(which):
    """The API takes radians; 5 "rad" is 286 deg of platform rotation, almost surely 5 deg meant."""
    poses = {"start": [0.0, 0.0, 0.0], "goal": [0.0, 0.05, 0.0]}
    poses[which] = [0.0, 0.05, 5.0]
    with pytest.raises(InputError, match=rf"{which} phi = 5 rad \(286 deg\).*radians.*0\.0873 rad"):
        plan_point_to_point(poses["start"], poses["goal"], 0.2)
    poses[which] = [0.0, 0.05, np.deg2rad(5.0)]
    assert plan_point_to_point(poses["start"], poses["goal"], 0.2).duration > 0


def test_point_to_point_starts_and_ends_at_rest_and_holds_outside():
    start, goal, t0 = np.array([0.0, -0.10, 0.02]), np.array([0.03, 0.15, -0.05]), 2.5
    traj = plan_point_to_point(start, goal, speed=0.25, t0=t0)
    assert traj.start_time == t0 and traj.duration > 0 and traj.end_time == t0 + traj.duration
    np.testing.assert_array_equal(traj.target, goal)
    zero = np.zeros(3)
    assert_state(traj.at(t0), start, zero, zero, atol=0)
    assert_state(traj.at(t0 - 1.0), start, zero, zero, atol=0)
    assert_state(traj.at(-math.inf), start, zero, zero, atol=0)
    assert_state(traj.at(traj.end_time), goal, zero, zero, atol=0)
    assert_state(traj.at(traj.end_time + 10.0), goal, zero, zero, atol=0)
    # continuous at both ends: eps inside, the state differs by at most what the
    # jerk limit allows (|a| <= j eps, |v| <= j eps^2 / 2, |p| <= j eps^3 / 6)
    eps, j = 1e-6, TASK_LIMITS_DEFAULT.jerk[0]
    for t, end in ((t0 + eps, start), (traj.end_time - eps, goal)):
        p, v, a = traj.at(t)
        assert np.linalg.norm(a[:2]) <= j * eps * (1 + REL)
        assert np.linalg.norm(v[:2]) <= j * eps**2 / 2 * (1 + REL)
        assert np.linalg.norm((p - end)[:2]) <= j * eps**3 / 6 * (1 + REL) + 1e-15


@pytest.mark.parametrize(
    "length, speed, accel, jerk",
    [(0.25, 0.25, 2.0, 40.0), (0.40, 0.42, 2.0, 40.0), (0.10, 0.10, 1.0, 40.0), (1.0, 0.5, 1.0, 5.0)],
)
def test_point_to_point_long_motion_reaches_speed_with_minimal_duration(length, speed, accel, jerk):
    # a long motion: a_max is reached (v >= a^2/j) and v_max is reached (L >= v (v/a + a/j))
    assert speed >= accel**2 / jerk and length >= speed * (speed / accel + accel / jerk)
    direction = np.array([math.cos(0.7), math.sin(0.7)])
    start = np.array([0.01, -0.02, 0.1])
    goal = start + np.r_[length * direction, 0.05]
    traj = plan_point_to_point(start, goal, speed, accel=accel, jerk=jerk)
    # symmetric jerk-limited rest-to-rest profile: each speed-up takes v/a + a/j and
    # covers v (v/a + a/j) / 2, the cruise makes up the rest
    assert traj.duration == pytest.approx(length / speed + speed / accel + accel / jerk, abs=1e-6)

    ts, P, V, A = sample(traj, dt=2e-4)
    speed_t = np.linalg.norm(V[:, :2], axis=1)
    assert abs(speed_t.max() - speed) < 1e-6
    mid = traj.at(traj.start_time + traj.duration / 2)  # in the cruise phase
    assert abs(np.linalg.norm(mid[1][:2]) - speed) < 1e-9
    assert np.all(np.linalg.norm(A[:, :2], axis=1) <= accel * (1 + REL))
    assert np.linalg.norm(A[:, :2], axis=1).max() == pytest.approx(accel, rel=1e-3)
    jt = np.linalg.norm(fd_jerk(ts, A)[:, :2], axis=1)
    assert jerk_ok(jt, jerk) and jt.max() > 0.95 * jerk  # the limit is used, the check not vacuous
    # per axis: the path parameter's jerk limit (the tighter of translation and rotation) times
    # the axis' share of the displacement
    sigma_jerk = min(jerk / length, TASK_LIMITS_DEFAULT.jerk[2] / 0.05)
    assert_derivatives_consistent(ts, P, V, A, np.abs(goal - start) * sigma_jerk)


def test_point_to_point_path_is_a_straight_line_in_pose_space():
    start, goal = np.array([-0.05, 0.02, 0.3]), np.array([0.12, -0.07, -0.1])
    traj = plan_point_to_point(start, goal, speed=0.3)
    ts, P, V, A = sample(traj, dt=1e-3)
    u = (goal - start) / np.linalg.norm(goal - start)
    rel = P - start
    along = rel @ u
    perpendicular = rel - np.outer(along, u)
    assert np.abs(perpendicular).max() < 1e-9
    # moves monotonically from start to goal, never beyond
    assert np.all(np.diff(along) >= -1e-12)
    assert along.min() >= -1e-12 and along.max() <= np.linalg.norm(goal - start) + 1e-12
    # velocity and acceleration along the line too
    for X in (V, A):
        assert np.abs(X - np.outer(X @ u, u)).max() < 1e-9


def test_point_to_point_random_motions_respect_limits():
    rng = np.random.default_rng(1)
    rv, ra, rj = TASK_LIMITS_DEFAULT.velocity[2], TASK_LIMITS_DEFAULT.acceleration[2], TASK_LIMITS_DEFAULT.jerk[2]
    for _ in range(12):
        start = np.r_[rng.uniform(-0.15, 0.15, 2), rng.uniform(-0.5, 0.5)]
        goal = np.r_[rng.uniform(-0.15, 0.15, 2), rng.uniform(-0.5, 0.5)]
        speed, accel, jerk = rng.uniform(0.05, 0.42), rng.uniform(0.5, 3.0), rng.uniform(10.0, 60.0)
        traj = plan_point_to_point(start, goal, speed, t0=rng.uniform(0, 3), accel=accel, jerk=jerk)
        ts, P, V, A = sample(traj, dt=2e-4)
        J = fd_jerk(ts, A)
        assert np.all(np.linalg.norm(V[:, :2], axis=1) <= speed * (1 + REL))
        assert np.all(np.linalg.norm(A[:, :2], axis=1) <= accel * (1 + REL))
        assert jerk_ok(np.linalg.norm(J[:, :2], axis=1), jerk)
        assert np.all(np.abs(V[:, 2]) <= rv * (1 + REL))
        assert np.all(np.abs(A[:, 2]) <= ra * (1 + REL))
        assert jerk_ok(J[:, 2], rj)
        assert_state(traj.at(traj.end_time), goal, np.zeros(3), np.zeros(3), atol=0)
        np.testing.assert_allclose(P[-2], goal, atol=1e-6)  # no jump onto the goal at the end


def test_pure_rotation_uses_rotational_limits():
    start, goal = np.array([0.01, 0.02, 0.0]), np.array([0.01, 0.02, 1.5])
    v, a, j = 1.0, 20.0, 400.0
    traj = plan_point_to_point(start, goal, speed=0.25, rot_speed=v, rot_accel=a, rot_jerk=j)
    assert traj.duration == pytest.approx(1.5 / v + v / a + a / j, abs=1e-6)
    ts, P, V, A = sample(traj, dt=1e-4)
    assert np.all(P[:, :2] == start[:2]) and np.all(V[:, :2] == 0.0)
    assert abs(V[:, 2].max() - v) < 1e-6
    assert np.all(np.abs(A[:, 2]) <= a * (1 + REL))
    assert jerk_ok(fd_jerk(ts, A)[:, 2], j)


def test_rotation_limits_slow_a_short_translation_with_a_large_rotation():
    start, goal = np.array([0.0, 0.0, 0.0]), np.array([0.01, 0.0, 1.0])
    traj = plan_point_to_point(start, goal, speed=0.4, rot_speed=0.5)
    ts, P, V, A = sample(traj, dt=1e-4)
    assert np.abs(V[:, 2]).max() <= 0.5 * (1 + REL)
    assert np.abs(A[:, 2]).max() <= TASK_LIMITS_DEFAULT.acceleration[2] * (1 + REL)
    assert np.linalg.norm(V[:, :2], axis=1).max() < 0.4  # the rotation binds first


def test_point_to_point_to_the_start_is_a_hold():
    p = np.array([0.02, -0.01, 0.1])
    traj = plan_point_to_point(p, p.copy(), speed=0.2, t0=1.0)
    assert traj.duration == 0.0
    assert_state(traj.at(0.0), p, np.zeros(3), np.zeros(3), atol=0)
    assert_state(traj.at(2.0), p, np.zeros(3), np.zeros(3), atol=0)


def test_start_time_only_shifts_the_trajectory():
    start, goal = [0.0, -0.1, 0.0], [0.0, 0.15, 0.1]
    a, b = plan_point_to_point(start, goal, 0.25, t0=0.0), plan_point_to_point(start, goal, 0.25, t0=7.25)
    assert a.duration == b.duration
    for tau in np.linspace(-0.1, a.duration + 0.1, 37):
        for x, y in zip(a.at(tau), b.at(tau + 7.25)):
            np.testing.assert_allclose(x, y, rtol=0, atol=1e-9)


def test_at_returns_fresh_arrays():
    traj = plan_point_to_point([0, 0, 0], [0.1, 0, 0], 0.2)
    for t in (-1.0, 0.2, 10.0):
        p, v, a = traj.at(t)
        expected = [x.copy() for x in traj.at(t)]
        p += 1.0
        v += 1.0
        a += 1.0
        for x, y in zip(traj.at(t), expected):
            np.testing.assert_array_equal(x, y)
    target = traj.target
    target += 1.0
    np.testing.assert_array_equal(traj.target, [0.1, 0, 0])


# --------------------------------------------------------------------------- reaction


def test_reaction_starts_at_the_given_state_and_ends_at_rest_at_the_target():
    p0, v0, a0 = np.array([0.0, 0.05, 0.01]), np.array([0.0, 0.25, 0.0]), np.array([0.0, -1.5, 0.3])
    target, t0 = np.array([0.0, 0.0, 0.0873]), 0.731
    traj = plan_reaction(p0, v0, a0, target, t0=t0)
    assert traj.start_time == t0 and traj.duration > 0
    np.testing.assert_array_equal(traj.target, target)
    zero = np.zeros(3)
    assert_state(traj.at(t0), p0, v0, a0, atol=0)
    assert_state(traj.at(t0 - 0.5), p0, v0, a0, atol=0)  # holds the initial state before
    assert_state(traj.at(traj.end_time), target, zero, zero, atol=0)
    assert_state(traj.at(traj.end_time + 3.0), target, zero, zero, atol=0)
    eps, j = 1e-6, np.array(REACTION_LIMITS_DEFAULT.jerk)
    p, v, a = traj.at(traj.end_time - eps)  # continuous at the end
    assert np.all(np.abs(a) <= j * eps * (1 + REL))
    assert np.all(np.abs(v) <= j * eps**2 / 2 * (1 + REL))
    assert np.all(np.abs(p - target) <= j * eps**3 / 6 * (1 + REL) + 1e-15)


def test_reaction_random_moving_states_respect_limits():
    rng = np.random.default_rng(2)
    cases = [REACTION_LIMITS_DEFAULT] * 8 + [
        MotionLimits(
            velocity=rng.uniform(0.1, 0.6, 3), acceleration=rng.uniform(1.0, 15.0, 3), jerk=rng.uniform(20.0, 2000.0, 3)
        )
        for _ in range(8)
    ]
    for lim in cases:
        vmax, amax, jmax = (np.array(x) for x in (lim.velocity, lim.acceleration, lim.jerk))
        p0 = np.r_[rng.uniform(-0.1, 0.1, 2), rng.uniform(-0.3, 0.3)]
        target = p0 + np.r_[rng.uniform(-0.06, 0.06, 2), rng.uniform(-0.1, 0.1)]
        v0, a0 = random_state_within_limits(rng, lim)
        traj = plan_reaction(p0, v0, a0, target, limits=lim, t0=rng.uniform(0, 2))
        ts, P, V, A = sample(traj, dt=1e-4)
        assert np.all(np.abs(V) <= vmax * (1 + REL))
        assert np.all(np.abs(A) <= amax * (1 + REL))
        assert jerk_ok(fd_jerk(ts, A), jmax)
        assert_state((P[0], V[0], A[0]), p0, v0, a0, atol=0)
        np.testing.assert_allclose(P[-2], target, atol=1e-6)
        assert_derivatives_consistent(ts, P, V, A, jmax)


def test_reaction_from_rest_is_a_straight_line():
    """From rest the reaction moves on the line to its target (one profile of the path length),
    time-optimal on that line: bang-bang jerk at the binding axis' limit, the binding axis' velocity
    or acceleration limit reached, and never faster than the slowest axis could move alone."""
    lim = REACTION_LIMITS_DEFAULT
    p0, target = np.array([0.0, 0.0, 0.0]), np.array([0.04, -0.03, 0.0873])
    traj = plan_reaction(p0, np.zeros(3), np.zeros(3), target)
    ts, P, V, A = sample(traj, dt=1e-5)
    u = (target - p0) / np.linalg.norm(target - p0)
    assert np.abs((P - p0) - np.outer((P - p0) @ u, u)).max() < 1e-9
    assert np.all(np.abs(V) <= np.array(lim.velocity) * (1 + REL))
    assert np.all(np.abs(A) <= np.array(lim.acceleration) * (1 + REL))
    jerk = np.abs(fd_jerk(ts, A)) / np.array(lim.jerk)
    assert jerk_ok(jerk, 1.0) and jerk.max() > 0.99  # the jerk limit of the binding axis is used
    used = max((np.abs(V) / np.array(lim.velocity)).max(), (np.abs(A) / np.array(lim.acceleration)).max())
    assert used > 0.999  # and its velocity or acceleration limit
    solo = [
        plan_reaction(p0, np.zeros(3), np.zeros(3), np.where(np.arange(3) == i, target, 0.0)).duration for i in range(3)
    ]
    assert traj.duration >= max(solo) - 1e-12


def test_reaction_along_the_motion_continues_on_the_line():
    # moving towards the target along the line: still a straight path
    p0, u = np.array([0.0, 0.0, 0.0]), np.array([0.6, 0.8, 0.0])
    traj = plan_reaction(p0, 0.2 * u, 1.0 * u, 0.05 * u)
    ts, P, V, A = sample(traj, dt=1e-4)
    assert np.abs(P - np.outer(P @ u, u)).max() < 1e-9


@pytest.mark.parametrize(
    "v0, a0",
    [
        ([0.9, -0.6, 0.0], [0.0, 0.0, 0.0]),  # faster than 0.5 m/s per axis, coasting
        ([1.2, 0.3, -5.0], [3.0, -2.0, 10.0]),  # faster and still accelerating outwards
        ([-0.7, 0.0, 4.0], [-9.0, 0.0, 50.0]),  # near the acceleration limit, outwards
        ([0.2, 0.0, 0.0], [30.0, 0.0, 0.0]),  # acceleration beyond its limit
    ],
)
def test_reaction_from_a_state_beyond_the_limits(v0, a0):
    """Ruckig brakes at full jerk / acceleration until the state is within the
    limits (velocity above its limit only during that phase), then reaches the
    target at rest. The trajectory is continuous at t0."""
    lim = REACTION_LIMITS_DEFAULT
    vmax, amax, jmax = (np.array(x) for x in (lim.velocity, lim.acceleration, lim.jerk))
    v0, a0 = np.array(v0), np.array(a0)
    p0, target, t0 = np.array([0.0, 0.1, 0.0]), np.array([-0.05, 0.12, 0.05]), 1.0
    traj = plan_reaction(p0, v0, a0, target, limits=lim, t0=t0)
    zero = np.zeros(3)
    assert_state(traj.at(traj.end_time), target, zero, zero, atol=0)

    # continuous in position, velocity and acceleration at t0
    assert_state(traj.at(t0), p0, v0, a0, atol=0)
    eps = 1e-7
    p, v, a = traj.at(t0 + eps)
    assert np.all(np.abs(p - p0) <= (np.abs(v0) + np.abs(a0) * eps) * eps + 1e-15)
    assert np.all(np.abs(v - v0) <= (np.abs(a0) + jmax * eps) * eps + 1e-15)
    assert np.all(np.abs(a - a0) <= jmax * eps * (1 + 1e-6) + 1e-12)

    ts, P, V, A = sample(traj, dt=1e-4)
    np.testing.assert_allclose(P[-2], target, atol=1e-6)
    assert_derivatives_consistent(ts, P, V, A, jmax)
    assert jerk_ok(fd_jerk(ts, A), jmax)
    # acceleration: within its limit, or coming down from an over-limit a0
    assert np.all(np.abs(A) <= np.maximum(amax, np.abs(a0)) * (1 + REL))
    # velocity: at most |v0| plus what it gains while an outward a0 is brought to
    # zero at full jerk ...
    a_out = np.maximum(a0 * np.sign(v0), 0.0)  # the part of a0 pointing along v0
    v_peak = np.abs(v0) + a_out**2 / (2 * jmax)
    assert np.all(np.abs(V) <= np.maximum(vmax, v_peak) * (1 + REL))
    # ... and back within the limit once the brake is over (bound on its length)
    t_brake = (a_out + amax) / jmax + np.maximum(v_peak - vmax, 0) / amax + amax / jmax
    after = ts - t0 > t_brake.max()
    assert np.all(np.abs(V[after]) <= vmax * (1 + REL))


def test_reaction_within_limits_after_task_motion_interrupted():
    """The use in Algorithm 1: interrupt the task at its desired state, retract 50 mm."""
    task = plan_point_to_point([0.0, -0.10, 0.0], [0.0, 0.15, 0.0], speed=0.25)
    t_c = task.start_time + 0.5 * task.duration
    p, v, a = task.at(t_c)
    target = p + np.array([0.0, -0.05, 0.0])
    reaction = plan_reaction(p, v, a, target, t0=t_c)
    assert_state(reaction.at(t_c), p, v, a, atol=0)
    ts, P, V, A = sample(reaction, dt=1e-4)
    assert np.all(np.abs(V) <= np.array(REACTION_LIMITS_DEFAULT.velocity) * (1 + REL))
    assert reaction.duration < 0.25


# --------------------------------------------------------------------------- hold


def test_hold_is_constant_with_zero_duration():
    p = np.array([0.03, -0.02, 0.2])
    traj = hold(p, t0=4.0)
    assert traj.duration == 0.0 and traj.start_time == 4.0 and traj.end_time == 4.0
    np.testing.assert_array_equal(traj.target, p)
    for t in (-1.0, 4.0, 4.0005, 1e6):
        assert_state(traj.at(t), p, np.zeros(3), np.zeros(3), atol=0)
    p[0] = 9.0  # the trajectory keeps its own copy
    assert traj.at(5.0)[0][0] == 0.03


# --------------------------------------------------------------------------- invalid input


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(speed=0.0), "speed"),
        (dict(speed=-0.1), "speed"),
        (dict(speed=float("nan")), "speed"),
        (dict(speed="fast"), "speed"),
        (dict(start=[0.0, 0.0]), "start"),
        (dict(goal=[0.0, float("nan"), 0.0]), "goal"),
        (dict(goal=[[0.0, 0.1, 0.0]]), "goal"),
        (dict(accel=0.0), "accel"),
        (dict(jerk=float("inf")), "jerk"),
        (dict(rot_speed=-1.0), "rot_speed"),
        (dict(t0=float("nan")), "t0"),
    ],
)
def test_point_to_point_rejects_bad_input(kwargs, field):
    args = dict(start=[0.0, 0.0, 0.0], goal=[0.0, 0.1, 0.0], speed=0.2)
    args.update(kwargs)
    with pytest.raises(InputError, match=rf"\b{field}\b") as info:
        plan_point_to_point(**args)
    assert repr(kwargs[field]) in str(info.value) or str(kwargs[field]) in str(info.value)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        (dict(p0=[0.0, 0.0]), "p0"),
        (dict(v0=[0.0, float("inf"), 0.0]), "v0"),
        (dict(a0=None), "a0"),
        (dict(target=[0.0, 0.0, 0.0, 0.0]), "target"),
        (dict(limits=(0.5, 10.0, 1000.0)), "limits"),
        (dict(t0=float("inf")), "t0"),
    ],
)
def test_reaction_rejects_bad_input(kwargs, field):
    args = dict(p0=[0.0, 0.0, 0.0], v0=[0.0, 0.0, 0.0], a0=[0.0, 0.0, 0.0], target=[0.0, 0.05, 0.0])
    args.update(kwargs)
    with pytest.raises(InputError, match=rf"\b{field}\b"):
        plan_reaction(**args)


def test_reaction_ruckig_failure_is_an_input_error_with_the_input():
    with pytest.raises(InputError, match="plan_reaction") as info:
        plan_reaction([0.0, 0.0, 0.0], [1e10, 0.0, 0.0], [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])
    assert "10000000000" in str(info.value)


def test_hold_and_at_reject_bad_input():
    with pytest.raises(InputError, match="p"):
        hold([0.0, float("nan"), 0.0], 0.0)
    with pytest.raises(InputError, match="t0"):
        hold([0.0, 0.0, 0.0], float("nan"))
    traj = plan_point_to_point([0, 0, 0], [0.1, 0, 0], 0.2)
    with pytest.raises(InputError, match="NaN"):
        traj.at(float("nan"))


# --------------------------------------------------------------------------- segments


def test_segments_sample_as_ruckig_does():
    """PlannedTrajectory samples the phases of constant jerk of Ruckig's profiles (``segments``, the form
    the controller core samples): the same states as Ruckig's own ``at_time``, to rounding, in the brake
    pre-phase, every phase and after the end; and a trajectory rebuilt from its segments samples the same."""
    import ruckig

    rng = np.random.default_rng(3)
    lim = REACTION_LIMITS_DEFAULT
    worst = 0.0
    for _ in range(20):
        p0 = rng.uniform(-0.05, 0.05, 3)
        v0 = rng.choice([-1.0, 1.0], 3) * rng.uniform(0.6, 0.9, 3) * np.array([1.0, 1.0, 4.0])  # beyond: a brake
        a0 = rng.uniform(-50, 50, 3)
        target = rng.uniform(-0.05, 0.05, 3)
        traj = plan_reaction(p0, v0, a0, target, lim, t0=0.3)
        inp = ruckig.InputParameter(3)
        inp.current_position, inp.current_velocity, inp.current_acceleration = p0.tolist(), v0.tolist(), a0.tolist()
        inp.target_position, inp.target_velocity, inp.target_acceleration = target.tolist(), [0.0] * 3, [0.0] * 3
        inp.max_velocity, inp.max_acceleration, inp.max_jerk = lim.velocity, lim.acceleration, lim.jerk
        inp.synchronization = ruckig.Synchronization.Time
        ref = ruckig.Trajectory(3)
        ruckig.Ruckig(3).calculate(inp, ref)
        assert traj.segments.brake_duration.max() > 0.0
        rebuilt = PlannedTrajectory.from_segments(traj.segments)
        for tau in np.linspace(0.0, ref.duration, 400, endpoint=False):
            t = 0.3 + tau
            expected = np.array(ref.at_time(t - 0.3))  # the same time as the trajectory's, to the last bit
            for tr in (traj, rebuilt):
                err = np.abs(np.array(tr.at(t)) - expected) / (1.0 + np.abs(expected))
                worst = max(worst, float(err.max()))
    assert worst < 1e-14, worst  # relative to the state's size (accelerations reach 100 m/s^2)
