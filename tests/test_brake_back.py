"""The brake back (control.planner, docs/clamping.md "The brake back"): a reaction detected while the
robot moves first returns on the line of its motion to the pose of the detection, and plans from
rest there.

- The trajectory (``control.trajectory.return_on_line``, the core's): on the line of v0, back at p0
  at rest; its path speed falls until it turns, so the approach of every point of the robot (the
  path speed times that point's fixed velocity per unit of path, to first order) only shrinks and
  then reverses; its velocity is the derivative of its position (central differences).
- The planner's edges out of it (``braked_back``: a trajectory, zero-g): the retrace on the task's
  path, never beyond the task's start; the retraction from rest along the estimate then; the
  decision of the detection kept; zero-g where the plan at rest has no step inside the limits.
- On the twin: the shipped clampings met at 0.4 m/s, each against the pressed-harder bound.
"""

from __future__ import annotations

import numpy as np
import pytest

import helpers
from parasafe import _core
from parasafe.contact.classify import OracleClassifier
from parasafe.control.events import note_line
from parasafe.control.modes import MODE_LIST, Mode
from parasafe.control.settings import REACTION_LIMITS_DEFAULT, ReactionSettings, Strategy
from parasafe.control.trajectory import plan_point_to_point, return_on_line
from parasafe.errors import InputError
from parasafe.experiments.metrics import RELEASE_FORCE_N
from parasafe.experiments.run import run
from parasafe.experiments.scenario import load_scenario
from test_transitions import NOTHING_FITS_PHI_DEG, ROWS, detection, measured

T0 = 0.2


def _samples(tr, dt=1e-4):
    ts = np.arange(tr.start_time, tr.end_time + dt, dt)
    p, v, a = (np.array(z) for z in zip(*(tr.at(t) for t in ts)))
    return ts, p, v, a


@pytest.mark.parametrize("v0", [(0.3, -0.2, 0.5), (0.0, 0.4, 0.0), (-0.05, 0.01, -0.8)])
def test_the_brake_back_retraces_the_line_of_the_motion(v0):
    p0, v0 = np.array([0.02, -0.03, 0.05]), np.array(v0)
    a0 = np.array([1.0, 2.0, -3.0])  # a curved path's acceleration: only its part along v0 is kept
    tr = return_on_line(p0, v0, a0, REACTION_LIMITS_DEFAULT, t0=T0)
    u = v0 / np.linalg.norm(v0)
    ts, p, v, a = _samples(tr)
    off = p - p0
    s, s_dot = off @ u, v @ u
    np.testing.assert_allclose(off, np.outer(s, u), atol=1e-12)  # on the line
    np.testing.assert_allclose(v, np.outer(s_dot, u), atol=1e-12)
    np.testing.assert_allclose(v[0], v0, atol=1e-12)
    np.testing.assert_allclose(a[0], (a0 @ u) * u, atol=1e-9)
    np.testing.assert_allclose(p[-1], p0, atol=1e-12)  # back at the pose of the detection, at rest
    np.testing.assert_allclose(v[-1], 0.0, atol=1e-12)
    assert s.max() > 0.0 and s[-1] == pytest.approx(0.0, abs=1e-12)  # it overshot, then came back
    # the path speed falls until it turns, once the start's acceleration along the motion is gone
    # (jerk-limited, it rises first by at most (a0 . u)^2 / (2 j) on the line, j its jerk limit)
    jerk = np.asarray(REACTION_LIMITS_DEFAULT.jerk)
    j_line = min(jerk[k] / abs(u[k]) for k in range(3) if u[k] != 0.0)
    turn = int(np.argmin(s_dot))
    k0 = int(np.argmax(a @ u <= 0.0))
    assert s_dot[turn] < 0.0 and np.all(np.diff(s_dot[k0 : turn + 1]) <= 1e-12)
    assert s_dot[: k0 + 1].max() - s_dot[0] <= max(a0 @ u, 0.0) ** 2 / (2 * j_line) * (1 + 1e-6) + 1e-12
    h = ts[1] - ts[0]
    fd = (p[2:] - p[:-2]) / (2 * h)
    # a central difference is off by at most jerk h^2 / 6 on each axis (each axis' jerk within its limit)
    assert np.all(np.abs(fd - v[1:-1]) <= jerk * h**2 / 6 * (1 + 1e-6) + 1e-12)


@pytest.mark.parametrize("share", [0.5, 0.25])
def test_the_return_arrives_at_its_share_and_the_stop_brakes_in_full(share):
    """The return (the acceleration along v0, the arrival at p0) stays within ``return_share`` of
    the line's limit; the stop brakes as without it: the same turn point, reached at the same time."""
    p0, v0 = np.array([0.02, -0.03, 0.05]), np.array([0.0, 0.4, 0.0])
    u = v0 / np.linalg.norm(v0)
    a_line = min(REACTION_LIMITS_DEFAULT.acceleration[k] / abs(u[k]) for k in range(3) if u[k] != 0.0)
    full = return_on_line(p0, v0, np.zeros(3), REACTION_LIMITS_DEFAULT, t0=T0)
    part = return_on_line(p0, v0, np.zeros(3), REACTION_LIMITS_DEFAULT, t0=T0, return_share=share)
    (ts_f, p_f, _, a_f), (ts_p, p_p, v_p, a_p) = _samples(full), _samples(part)
    assert (a_f @ u).max() == pytest.approx(a_line, rel=1e-6)  # full: arrives at the full limit
    assert (a_p @ u).max() <= share * a_line * (1 + 1e-9)
    assert (a_p @ u).min() == pytest.approx(-a_line, rel=1e-6)  # the stop and the reverse in full
    turn_f, turn_p = int(np.argmax(p_f @ u)), int(np.argmax(p_p @ u))
    assert ts_p[turn_p] == pytest.approx(ts_f[turn_f], abs=2e-4)
    assert (p_p @ u)[turn_p] == pytest.approx((p_f @ u)[turn_f], rel=1e-6)
    np.testing.assert_allclose(p_p[-1], p0, atol=1e-12)
    np.testing.assert_allclose(v_p[-1], 0.0, atol=1e-12)
    assert part.end_time > full.end_time  # the gentler arrival takes longer


def test_a_return_share_outside_its_range_is_an_error():
    with pytest.raises(InputError, match="return_share"):
        return_on_line(np.zeros(3), np.array([0.0, 0.4, 0.0]), np.zeros(3), return_share=0.0)


def test_no_line_to_brake_on_is_none():
    assert return_on_line(np.zeros(3), np.zeros(3), np.zeros(3)) is None


# the planner ---------------------------------------------------------------------------------
TASK = plan_point_to_point(np.array([0.0, -0.05, 0.0]), np.array([0.0, 0.05, 0.0]), 0.25)
PUSH = np.array([0.0, -12.0, 0.0])  # N: a contact against the task's motion (+y), above eps_r


def _planner(robot, strategy="retraction", classifier=None, task=TASK):
    reaction = ReactionSettings(strategy=strategy)
    return helpers.core_planner(robot, task, reaction, classifier)


def _history(p) -> list[str]:
    return [_core.executed_name(e) for e in p.events.history]


def _brake(robot, t, strategy="retraction", classifier=None, phi_deg=0.0):
    """A planner on a task along +y at 0.25 m/s that passes (0, 0, phi) at t, where the robot is
    measured moving at the task's velocity, detecting PUSH there."""
    phi = np.deg2rad(phi_deg)
    y_t = plan_point_to_point(np.array([0.0, 0.0, phi]), np.array([0.0, 0.1, phi]), 0.25).at(t)[0][1]
    task = plan_point_to_point(np.array([0.0, -y_t, phi]), np.array([0.0, 0.1 - y_t, phi]), 0.25)
    st = measured(robot, phi_deg, task.at(t)[1])
    np.testing.assert_allclose(task.at(t)[0], st.x, atol=1e-12)
    p = _planner(robot, strategy, classifier, task)
    p.step(t, PUSH, detection(transient=True), st)
    return p, task, st


def test_a_detection_at_speed_brakes_back_to_its_pose(robot):
    p, task, st = _brake(robot, 0.3)
    assert MODE_LIST[int(p.mode)] == Mode.REACTION and _history(p) == [Strategy.BRAKE_BACK]
    tr = p.trajectory
    np.testing.assert_allclose(tr.at(0.3)[1], st.xd, atol=1e-12)  # from the measured state
    end = tr.at(tr.end_time)
    np.testing.assert_allclose(end[0], st.x, atol=1e-12)
    np.testing.assert_allclose(end[1], 0.0, atol=1e-12)
    assert tr.end_time - 0.3 < 0.1  # 0.25 m/s braked and retraced at the motor-limited acceleration


def _at_rest_after(robot, p, F, det):
    t = p.trajectory.end_time
    rest = measured(robot, np.rad2deg(p.trajectory.at(t)[0][2]))
    p.step(t, F, det, rest)
    return rest, " | ".join(note_line(n) for n in p.events.notes)


@pytest.mark.parametrize("t_detect", [0.4, 0.15])
def test_the_contact_gone_at_rest_retraces_the_tasks_path_never_beyond_its_start(robot, t_detect):
    """Nothing shows at the pose of the detection: the robot backs out along the task's path by the
    retraction distance (50 mm), or to the task's start where it came from closer (t = 0.15 s)."""
    p, task, st = _brake(robot, t_detect)
    came = st.x[1] - task.at(task.start_time)[0][1]  # m the task had moved along +y
    back_m = min(0.05, came)
    assert (came > 0.05) == (t_detect == 0.4)
    assert ("reaction", "braked_back", "a trajectory", "reaction") in ROWS
    rest, notes = _at_rest_after(robot, p, np.array([0.3, -0.2, 0.0]), detection())
    assert MODE_LIST[int(p.mode)] == Mode.REACTION, notes
    assert _history(p) == [Strategy.BRAKE_BACK, Strategy.RETRACE], notes
    assert "the contact no longer shows" in notes and "retraces its path" in notes, notes
    target = p.events.target
    start = task.at(task.start_time)[0]
    assert target[1] >= start[1] - 1e-12  # never behind the task's start
    np.testing.assert_allclose(rest.x[1] - target[1], back_m, atol=1e-9)
    np.testing.assert_allclose(target[[0, 2]], task.at(t_detect)[0][[0, 2]], atol=1e-9)  # on the task's line


def test_a_retraction_planned_at_rest_retraces_the_tasks_path_instead(robot):
    """The contact still shows at rest (F^ above eps_r in y), and the strategy (retraction) plans
    along F^: right after the brake F^ is not trusted, and the robot retraces the task's path."""
    p, task, _ = _brake(robot, 0.4)
    rest, notes = _at_rest_after(robot, p, np.array([6.0, -11.0, 0.0]), detection(transient=True))
    assert "the contact still shows" in notes, notes
    assert _history(p) == [Strategy.BRAKE_BACK, Strategy.RETRACE], notes
    np.testing.assert_allclose(rest.x[1] - p.events.target[1], 0.05, atol=1e-9)  # 50 mm back along +y


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_the_contact_still_showing_at_rest_is_opened_from_rest(robot, chain):
    """A clamping of ``chain`` decided at the detection, its elbow still loaded at rest: the elbow
    opening planned from the pose of the detection, which opens that chain's clamping angle."""
    oracle = OracleClassifier("clamping", chain).core
    p, _, _ = _brake(robot, 0.4, strategy="elbow_opening", classifier=oracle)
    rest, notes = _at_rest_after(robot, p, np.array([5.0, -3.0, 0.2]), detection(loaded_chain=chain))
    assert _history(p) == [Strategy.BRAKE_BACK, Strategy.ELBOW_OPENING], notes
    target = p.events.target
    q_rest, q_target = robot.inverse_kinematics(rest.x), robot.inverse_kinematics(target)
    i = 3 * (chain - 1) + 1  # qp_i: q_cl,i = pi - qp_i (contact.clamping)
    opened = (np.pi - q_target[i]) - (np.pi - q_rest[i])
    assert opened > 0.0, (opened, notes)


def test_the_plan_at_rest_keeps_the_detections_decision(robot):
    """A collision Algorithm 1 (``auto``) decided at the detection stays one at rest, where the squeeze
    path finds chain 2's elbow loaded (a link-2 collision loads it too): no correction, and
    parasafe's answer to a collision at rest, the retrace of the task's path, though the contact
    still shows (F^ at a few N does not say which way takes a link off the person)."""
    p, _, _ = _brake(robot, 0.4, strategy="auto", classifier=OracleClassifier("collision").core)
    det = detection(loaded_chain=2)
    rest, notes = _at_rest_after(robot, p, np.array([0.0, -11.0, 0.0]), det)
    assert "the contact still shows" in notes, notes
    assert _history(p) == [Strategy.BRAKE_BACK, Strategy.RETRACE], notes
    assert p.events.decided_as == _core.Decision.COLLISION and np.isnan(p.events.corrected_s), notes


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_a_plan_at_rest_with_no_step_inside_the_limits_goes_to_zero_g(robot, chain):
    """The clamping of ``chain`` decided at the detection, the elbow still loaded at rest, near the phi
    limit (NOTHING_FITS_PHI_DEG): no elbow opening fits, and the table's outcome is zero-g there."""
    oracle = OracleClassifier("clamping", chain).core
    p, _, _ = _brake(robot, 0.4, strategy="elbow_opening", classifier=oracle, phi_deg=NOTHING_FITS_PHI_DEG)
    assert MODE_LIST[int(p.mode)] == Mode.REACTION
    rest, notes = _at_rest_after(robot, p, np.array([5.0, -3.0, 0.2]), detection(loaded_chain=chain))
    assert MODE_LIST[int(p.mode)] == Mode.ZERO_G, notes
    assert "no elbow opening inside the limits" in notes and "the contact still shows" in notes, notes
    out = p.step(p.trajectory.end_time + 0.001, np.zeros(3), detection(loaded_chain=chain), rest)
    assert out.zero_g and np.array_equal(out.x_d, rest.x)


# on the twin ---------------------------------------------------------------------------------
AT_SPEED = [
    f"clamping_chain{c}_0.4{m}" for c in (1, 2, 3) for m in ("", "_arm5", "_arm20", "_fixed")
]  # the shipped clampings met at 0.4 m/s
STILL_PRESSES = {  # measured: what the brake back leaves above the bound (README, "Clamping")
    "clamping_chain2_0.4_fixed": "21.8 N after the reaction's start against 21.3 N allowed (1.5 x 10.9 N + 5 N)",
}


@pytest.mark.slow
@pytest.mark.parametrize(
    "name",
    [
        pytest.param(n, marks=pytest.mark.xfail(strict=True, reason=STILL_PRESSES[n])) if n in STILL_PRESSES else n
        for n in AT_SPEED
    ],
)
def test_a_clamping_met_at_speed_is_braked_back_without_pressing_harder(name):
    """Each shipped 0.4 m/s clamping, parasafe's defaults: the reaction starts with the brake back,
    and no force on the person after the reaction's start exceeds 1.5 x its value then + 5 N (or
    the braked bound at the detection where that is larger: experiments.metrics). Planned from the
    moving state instead, 9 of these 12 pressed harder (up to 67.8 N on the fixed hand of chain 1,
    from 12.7 N at the reaction's start). The hand ends free, within 140 N, and nothing trips."""
    sc = load_scenario(name)
    assert sc.motion.speed == pytest.approx(0.4)
    m = run(sc).metrics
    assert m.reactions[0] == Strategy.BRAKE_BACK, m.reaction
    assert m.max_force_on_person_N <= m.iso_ts_15066.limit_N == 140.0
    assert m.fault is None and m.released and m.force_on_person_at_end_N <= RELEASE_FORCE_N, m
    assert m.max_force_after_reaction_N <= m.allowed_force_after_reaction_N, (
        m.max_force_after_reaction_N,
        m.allowed_force_after_reaction_N,
    )
