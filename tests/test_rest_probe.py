"""The probe at rest (control.planner, docs/clamping.md "The probe at rest"): after a task, an elbow
above the at-rest floor alone may be the drives' static friction, which the motor currents cannot
tell from a held squeeze. The planner first turns the platform about that chain's coupling joint,
which leaves the chain's links still and makes the other drives slide, and releases only if the
elbow's reading stays up meanwhile."""

from __future__ import annotations

import numpy as np
import pytest

import helpers
from parasafe import _core
from parasafe.control.events import note_line
from parasafe.control.settings import QuasiStaticSettings, ReactionSettings
from parasafe.control.trajectory import hold
from parasafe.model.robot import COULOMB_SMOOTHING
from parasafe.studies.soak import Soak, SoakSettings
from test_transitions import F_SQUEEZE, detection, measured

FLOOR_NM = QuasiStaticSettings().rest_torque_Nm


def floor_only(chain: int, torque_Nm: float) -> _core.Detection:
    """Nothing detected; chain ``chain``'s elbow reads ``torque_Nm``, above the at-rest floor (no
    other chain is)."""
    det = detection()
    sq = detection(loaded_chain=chain).squeeze
    sq.loaded, sq.chain = False, 0
    on = np.arange(3) == chain - 1
    sq.opening_torque = np.where(on, torque_Nm, 0.0)
    det.squeeze = sq
    return det


def _probe(robot, chain: int, during_Nm: float):
    """The compiled planner holding still at the end of a task, chain ``chain``'s elbow above the
    floor; then the probe's turn, the elbow reading ``during_Nm`` throughout."""
    st = measured(robot, 5.0)
    p = helpers.core_planner(robot, hold(st.x), ReactionSettings(strategy="auto"))
    p.step(1.0, F_SQUEEZE, floor_only(chain, 1.2 * FLOOR_NM), st)
    turn = p.trajectory
    t = 1.0
    while t < turn.end_time + 0.002:
        t += 0.001
        p.step(t, F_SQUEEZE, floor_only(chain, during_Nm), st)
    return p, st, turn


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_the_probe_turns_the_platform_about_the_chains_coupling_joint(robot, chain):
    """The turn's end pose keeps chain ``chain``'s drive and elbow where they were (its links, and a hand in its
    elbow, do not move: the turn's straight line in (x, y, phi) is within 25 um of the arc), moves
    the other two drives, and turns the platform by rest_probe_angle; nothing counts as detected."""
    st = measured(robot, 5.0)
    p = helpers.core_planner(robot, hold(st.x), ReactionSettings(strategy="auto"))
    p.step(1.0, F_SQUEEZE, floor_only(chain, 1.2 * FLOOR_NM), st)
    assert p.mode == _core.Mode.TASK and np.isnan(p.events.detection_s) and p.events.releases == 0
    notes = " | ".join(note_line(n) for n in p.events.notes)
    assert f"chain {chain}'s elbow above the floor" in notes, notes
    target = p.trajectory.at(p.trajectory.end_time)[0]
    angle = ReactionSettings().rest_probe_angle
    assert abs(target[2] - st.x[2]) == pytest.approx(angle, rel=1e-12)
    q0, q1 = robot.inverse_kinematics(np.asarray(st.x)), robot.inverse_kinematics(target)
    i = 3 * (chain - 1)
    np.testing.assert_allclose(q1[i : i + 2], q0[i : i + 2], atol=1e-9)  # the chain's links still
    assert abs(abs(q1[i + 2] - q0[i + 2]) - angle) < 1e-9  # the platform turns on its coupling joint
    others = [3 * j for j in range(3) if j != chain - 1]
    assert np.all(np.abs(q1[others] - q0[others]) > 0.1 * angle)  # the other drives move
    v = np.array([p.trajectory.at(t)[1] for t in np.linspace(1.0, p.trajectory.end_time, 200)])
    assert np.abs(v[:, 2]).max() <= ReactionSettings().rest_probe_speed + 1e-9
    # in the turn's middle the other drives slide: the model's smoothed Coulomb friction there,
    # tanh(qd / COULOMB_SMOOTHING), is within 5 % of the sliding friction
    mid, h = 0.5 * (1.0 + p.trajectory.end_time), 1e-4
    qa = [robot.inverse_kinematics(p.trajectory.at(mid + e)[0])[0::3] for e in (-h, h)]
    speed = np.abs(qa[1] - qa[0]) / (2 * h)
    assert np.all(np.tanh(speed[[j for j in range(3) if j != chain - 1]] / COULOMB_SMOOTHING) >= 0.95), speed
    # on the way (a straight line in x, y, phi, not the arc) the chain's elbow and coupling joint
    # stay within 25 um of where they were
    for t in np.linspace(1.0, p.trajectory.end_time, 21):
        q = robot.inverse_kinematics(p.trajectory.at(t)[0])
        for points in (robot.elbows, robot.coupling_joints):
            assert np.linalg.norm(points(q)[chain - 1] - points(q0)[chain - 1]) < 25e-6


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_a_reading_that_falls_during_the_turn_is_friction_and_the_robot_returns_to_its_goal(robot, chain):
    """The elbow reads near zero once the other drives slide: no release, nothing detected, back to the
    task's goal; at rest again the same chain above the floor is not probed or released again (its
    links never moved, so nothing can have closed on it)."""
    p, st, turn = _probe(robot, chain, 0.1 * FLOOR_NM)
    notes = " | ".join(note_line(n) for n in p.events.notes)
    assert "the drives' static friction: back to the goal" in notes, notes
    assert p.mode == _core.Mode.TASK and p.events.releases == 0 and np.isnan(p.events.detection_s)
    np.testing.assert_allclose(p.trajectory.at(p.trajectory.end_time)[0], st.x, atol=1e-12)
    t = p.trajectory.end_time + 0.5
    p.step(t, F_SQUEEZE, floor_only(chain, 1.2 * FLOOR_NM), st)
    assert p.mode == _core.Mode.TASK and p.events.releases == 0 and len(p.events.notes) == 2


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_a_reading_that_stays_up_during_the_turn_is_a_squeeze_and_is_released(robot, chain):
    """The elbow still reads the floor while the other drives slide: a squeeze, released at the turn's
    end (the elbow opening of that chain), the detection at rest."""
    p, _, _ = _probe(robot, chain, FLOOR_NM)
    notes = " | ".join(note_line(n) for n in p.events.notes)
    assert "still loaded: a squeeze" in notes and f"chain {chain}'s elbow loaded while holding" in notes, notes
    assert p.mode == _core.Mode.REACTION and p.events.releases == 1
    assert p.events.detection_path == _core.DetectionPath.AT_REST


def test_without_the_probe_the_floor_releases_at_once(robot):
    """rest_probe_angle = 0: the elbow above the floor is released in the same cycle (the behaviour the
    probe replaces)."""
    st = measured(robot, 5.0)
    p = helpers.core_planner(robot, hold(st.x), ReactionSettings(strategy="auto", rest_probe_angle=0.0))
    p.step(1.0, F_SQUEEZE, floor_only(2, 1.2 * FLOOR_NM), st)
    assert p.mode == _core.Mode.REACTION and p.events.releases == 1


@pytest.mark.slow
def test_the_soaks_elbow_above_the_floor_at_rest_is_the_drives_friction_and_the_probe_clears_it():
    """Episode 98 of the 10-minute soak (seed 0, contact-free): the task ends at a pose where the
    drives' static friction holds an estimate that reads 0.21-0.24 Nm at chain 3's elbow, above the
    0.15 Nm floor; released at once, the robot would open the elbow in free space (a false
    detection; docs/clamping.md). The probe's turn reads the elbow at -0.22 Nm: no detection, and
    the robot ends where the task ends."""
    at_once = Soak(SoakSettings(seed=0, settings=(("controller.reaction.rest_probe_angle", 0.0),)))
    at_once.run_to(98)
    assert at_once.episode(98)["false_detection"]
    soak = Soak(SoakSettings(seed=0))
    soak.run_to(98)
    row = soak.episode(98)
    notes = "\n".join(soak.last_events.notes)
    assert row["obstacle"] is None and not row["touched"]
    assert "chain 3's elbow above the floor" in notes, notes
    assert "the drives' static friction: back to the goal" in notes, notes
    assert not row["detected"] and not row["false_detection"], (row, notes)
    assert soak.loop is not None
    np.testing.assert_allclose(soak.twin.true_x()[:2], row["goal"][:2], atol=1e-3)
