"""Impedance law, factorization damping, stiffness blending and Algorithm 1 (the compiled planner,
src/core/planner.cpp) on synthetic inputs."""

import math

import numpy as np
import pytest

import parasafe
from helpers import core_planner
from parasafe import _core
from parasafe.contact.classify import OracleClassifier
from parasafe.contact.features import FEATURE_NAMES
from parasafe.control.controller import Controller, ControllerSettings
from parasafe.control.core_fill import fill
from parasafe.control.detection import DetectionSettings, ThresholdSettings, eps_r_series
from parasafe.control.events import from_core, note_line
from parasafe.control.impedance import (
    STIFFNESS_BLEND_S,
    factorization_damping,
    impedance_force,
    sqrtm_spd,
    zero_g_force,
)
from parasafe.control.modes import MODE_LIST, Mode
from parasafe.control.planner import ReactionSettings
from parasafe.control.settings import Strategy
from parasafe.control.trajectory import hold, plan_point_to_point
from test_core_detection import detection_config

K = np.array([2000.0, 2000.0, 85.0])


@pytest.fixture(scope="module")
def state(robot):
    x = np.array([0.02, -0.03, 0.05])
    q = robot.inverse_kinematics(x)
    return robot.update(q[0::3], np.array([0.1, -0.2, 0.05]), x_guess=x)


def test_sqrtm_and_factorization_damping(state):
    M = state.M
    S = sqrtm_spd(M)
    np.testing.assert_allclose(S @ S, M, rtol=1e-12, atol=1e-14)
    D = factorization_damping(M, K, np.ones(3))
    Ks = np.diag(np.sqrt(K))
    np.testing.assert_allclose(D, S @ Ks + Ks @ S, rtol=1e-12)  # eq. (7) with D_xi = I
    np.testing.assert_allclose(D, D.T, atol=1e-12)
    assert np.all(np.linalg.eigvalsh(D) > 0)


def test_factorization_damping_is_modal_for_diagonal_inertia():
    """With diagonal M the design gives D_i = 2 xi_i sqrt(k_i m_i): damping ratio xi per axis."""
    M = np.diag([3.9, 3.9, 0.052])
    xi = np.array([1.0, 0.7, 0.5])
    D = factorization_damping(M, K, xi)
    np.testing.assert_allclose(np.diag(D), 2 * xi * np.sqrt(K * np.diag(M)), rtol=1e-12)
    np.testing.assert_allclose(D - np.diag(np.diag(D)), 0, atol=1e-12)


def test_impedance_force_terms(state):
    """eq. (6): with x_d = x and xd_d = xd only the model terms remain; a pose error adds K e."""
    z = np.zeros(3)
    base = state.C @ state.xd + state.g + state.F_fr
    np.testing.assert_allclose(impedance_force(state, K, np.ones(3), state.x, state.xd, z), base, atol=1e-12)
    e = np.array([0.01, -0.02, 0.03])
    F = impedance_force(state, K, np.ones(3), state.x + e, state.xd, z)
    np.testing.assert_allclose(F - base, K * e, atol=1e-10)
    np.testing.assert_allclose(zero_g_force(state), state.g)


def test_stiffness_change_is_continuous():
    """The softer reaction stiffness is blended in (the compiled schedule): K(t) e has no jump at the switch."""
    s = _core.StiffnessSchedule(fill(_core.StiffnessScheduleConfig(), blend=STIFFNESS_BLEND_S), K)
    s.set(np.array([100.0, 100.0, 85.0]), t=1.0)
    ks = np.array([s.at(t)[0] for t in np.arange(0.99, 1.03, 1e-3)])
    assert ks[0] == K[0] and ks[-1] == 100.0
    assert np.max(np.abs(np.diff(ks))) <= (K[0] - 100.0) / 10 + 1e-9  # <= 1/10 of the step per ms (10 ms blend)
    # a second change during the blend starts from the current value
    s.set(np.array([50.0, 50.0, 85.0]), t=1.005)
    assert s.at(1.005)[0] == pytest.approx(K[0] + 0.5 * (100.0 - K[0]))


def _step(p, t, F, st):
    """One cycle of the compiled planner with the default detector (the paper's fixed thresholds, armed) on F."""
    F = np.asarray(F, float)
    det = _core.Detector(detection_config(DetectionSettings(), armed=True), 1e-3).update(
        F, st.core, np.zeros(3), np.zeros(3), h=1e-3
    )
    return p.step(t, F, det, st.core)


TASK = plan_point_to_point(np.array([0.0, -0.05, 0.0]), np.array([0.0, 0.05, 0.0]), 0.25)


def _planner(robot, strategy="auto", classifier=None, start_from="desired", brake_back=False, **settings):
    """The compiled planner on TASK; ``classifier``: an oracle's answer, or a collision. Algorithm 1
    as the paper plans it (from the desired state, no brake back) unless the test says otherwise
    (the brake back: tests/test_brake_back.py)."""
    reaction = ReactionSettings(strategy=strategy, start_from=start_from, brake_back=brake_back, **settings)
    return core_planner(robot, TASK, reaction, (classifier or OracleClassifier("collision")).core, K)


def _mode(p) -> Mode:
    return MODE_LIST[int(p.mode)]


def _reactions(p) -> tuple:
    return from_core(p.events).reactions


def test_no_contact_follows_the_task(robot, state):
    p = _planner(robot)
    out = _step(p, 0.2, np.array([9.0, -9.0, 0.9]), state)  # just below eps_r on every axis
    np.testing.assert_allclose(out.x_d, TASK.at(0.2)[0])
    assert _mode(p) == "task" and not out.zero_g and math.isnan(p.events.detection_s)


def test_detection_starts_the_retraction_with_softer_stiffness(robot, state):
    p = _planner(robot, stiffness=500.0)  # 0.5 N/mm after detection, 2 N/mm in the task
    F = np.array([0.0, -12.0, 0.0])
    _step(p, 0.2, F, state)
    assert _mode(p) == "reaction" and p.events.detection_s == 0.2 and _reactions(p) == (Strategy.RETRACTION,)
    assert p.events.classified and not p.events.classification.clamping  # asked at the detection
    assert p.events.has_features and len(p.events.features) == len(FEATURE_NAMES)  # on contact_features' vector
    target = p.events.target
    np.testing.assert_allclose(target[:2], state.x[:2] + 0.05 * np.array([0.0, -1.0]), atol=1e-12)
    assert target[2] == pytest.approx(TASK.at(0.2)[0][2])  # line 19: preplanned orientation
    # the trajectory starts at the desired state of the task (paper) and ends at rest at the target
    np.testing.assert_allclose(p.trajectory.at(0.2)[0], TASK.at(0.2)[0], atol=1e-12)
    end = p.trajectory.at(0.2 + p.trajectory.duration + 0.01)
    np.testing.assert_allclose(end[0], target, atol=1e-9)
    np.testing.assert_allclose(end[1], 0, atol=1e-9)
    # stiffness blends to the reaction value in translation, rotation unchanged
    assert _step(p, 0.201, np.zeros(3), state).K[0] > 500.0  # a blend, not a step
    assert _step(p, 0.25, np.zeros(3), state).K == pytest.approx([500.0, 500.0, 85.0])
    # later cycles do not re-plan even above eps_r (lines 4-21 run once)
    phases = p.trajectory.phases()
    _step(p, 0.26, F * 2, state)
    assert all(np.array_equal(a, b) for a, b in zip(p.trajectory.phases(), phases))
    assert p.events.detection_s == 0.2 and _reactions(p) == (Strategy.RETRACTION,)


def test_eps_g_switches_to_zero_g_and_latches(robot, state):
    """Algorithm 1 lines 1-3 as the paper has them (no grace: eps_g_grace_s = 0)."""
    p = _planner(robot, eps_g_grace_s=0.0)
    _step(p, 0.2, np.array([0.0, -12.0, 0.0]), state)
    out = _step(p, 0.21, np.array([0.0, -41.0, 0.0]), state)  # > eps_g = 4 eps_r
    assert out.zero_g and _mode(p) == "zero_g" and _reactions(p) == (Strategy.RETRACTION, Strategy.ZERO_G)
    np.testing.assert_allclose(out.x_d, state.x)
    np.testing.assert_allclose(out.xd_d, 0)
    out = _step(p, 0.3, np.zeros(3), state)
    assert out.zero_g  # latched


def test_contact_persisting_after_the_reaction_falls_back_to_zero_g(robot, state):
    p = _planner(robot)
    F = np.array([0.0, -12.0, 0.0])
    _step(p, 0.2, F, state)
    end = p.trajectory.end_time
    assert not _step(p, end + 0.1, F, state).zero_g  # within persist_s: keep holding
    assert not _step(p, end + 0.2, np.zeros(3), state).zero_g  # released: no fallback
    out = _step(p, end + 0.21, F, state)  # still in contact after persist_s
    assert out.zero_g and _reactions(p) == (Strategy.RETRACTION, Strategy.ZERO_G)
    assert "persists" in note_line(p.events.notes[-1])


def test_zero_g_directly_above_eps_g(robot, state):
    p = _planner(robot, eps_g_grace_s=0.0)
    out = _step(p, 0.2, np.array([0.0, 0.0, 4.5]), state)  # moment beyond eps_g,3 = 4 Nm
    assert out.zero_g and _reactions(p) == (Strategy.ZERO_G,)


def _moving(robot, xd):
    """A model state at a pose with platform velocity xd (3,)."""
    x = np.array([0.02, -0.03, 0.05])
    q = robot.inverse_kinematics(x)
    qd_a = np.linalg.solve(robot.jacobian_x_qa(q, x), np.asarray(xd, float))
    return robot.update(q[0::3], qd_a, x_guess=x)


def test_eps_g_waits_until_the_reaction_has_acted(robot):
    """The default: zero-g only once the reaction has run eps_g_grace_s and stopped the robot moving
    into the contact (the estimated force on the robot, -y here, points away from the contact)."""
    into, away = _moving(robot, [0.0, 0.3, 0.0]), _moving(robot, [0.0, -0.2, 0.0])
    big = np.array([0.0, -60.0, 0.0])  # beyond eps_g from the first cycle: a hard impact
    p = _planner(robot, strategy="retraction", eps_g_grace_s=0.02)
    assert not _step(p, 0.2, big, into).zero_g and _mode(p) == Mode.REACTION  # brakes, not zero-g
    assert not _step(p, 0.21, big, away).zero_g  # within the grace
    assert not _step(p, 0.23, big, into).zero_g  # still moving into the contact: braking helps
    assert _step(p, 0.24, big, away).zero_g and _reactions(p) == (
        Strategy.RETRACTION,
        Strategy.ZERO_G,
    )  # disadvantageous


def test_strategy_zero_g_and_none(robot, state):
    p = _planner(robot, strategy="zero_g")
    assert _step(p, 0.2, np.array([11.0, 0.0, 0.0]), state).zero_g
    p = _planner(robot, strategy="none")
    out = _step(p, 0.2, np.array([100.0, 0.0, 0.0]), state)
    assert not out.zero_g and _mode(p) == "task" and p.events.detection_s == 0.2


def test_clamping_classification_opens_the_classified_chain(robot):
    x = np.array([0.03, 0.09, 0.2])
    q = robot.inverse_kinematics(x)
    st = robot.update(q[0::3], np.zeros(3), x_guess=x)
    for chain in (1, 2, 3):
        p = _planner(robot, strategy="retraction+structure_opening", classifier=OracleClassifier("clamping", chain))
        _step(p, 0.2, np.array([5.0, -11.0, 0.2]), st)
        assert _reactions(p) == (Strategy.RETRACTION_STRUCTURE_OPENING,)
        target = p.events.target
        grad = robot.elbow_angle_gradient(q, x)[chain - 1]
        assert np.sign(target[2] - x[2]) == -np.sign(grad)
        assert abs(target[2] - x[2]) == pytest.approx(np.deg2rad(5.0))
        # holding the translation, the new orientation opens the clamping angle pi - qp_i
        q_open = robot.inverse_kinematics(np.array([x[0], x[1], target[2]]))
        assert (np.pi - q_open[3 * chain - 2]) > (np.pi - q[3 * chain - 2])


def test_structure_opening_alone_holds_the_measured_translation(robot, state):
    p = _planner(robot, strategy="structure_opening", classifier=OracleClassifier("clamping", 2))
    _step(p, 0.2, np.array([0.0, -12.0, 0.0]), state)
    np.testing.assert_allclose(p.events.target[:2], state.x[:2])
    assert _reactions(p) == (Strategy.STRUCTURE_OPENING,)


def test_start_from_actual_uses_the_measured_state(robot, state):
    p = _planner(robot, strategy="retraction", start_from="actual")
    _step(p, 0.2, np.array([0.0, -12.0, 0.0]), state)
    pos, vel, _ = p.trajectory.at(0.2)
    np.testing.assert_allclose(pos, state.x, atol=1e-12)
    np.testing.assert_allclose(vel, state.xd, atol=1e-12)


@pytest.mark.parametrize(
    "bad",
    [
        dict(strategy="fly"),
        dict(start_from="somewhere"),
        dict(distance=float("nan")),
        dict(stiffness=-1.0),
    ],
)
def test_reaction_settings_reject_bad_values(bad):
    with pytest.raises(parasafe.ParasafeError) as exc:
        ReactionSettings(**bad)
    assert next(iter(bad)) in str(exc.value)


@pytest.mark.parametrize(
    "bad, name",
    [
        (dict(floor=(1.0, -1.0, 1.0)), "floor"),
        (dict(eps_g_factor=0.5), "eps_g_factor"),
        (dict(accel_gain=(0.0, float("nan"), 0.0)), "accel_gain"),
    ],
)
def test_threshold_settings_reject_bad_values(bad, name):
    with pytest.raises(parasafe.ParasafeError) as exc:
        ThresholdSettings(**bad)
    assert name in str(exc.value)


def test_thresholds_grow_with_the_commanded_motion():
    th = ThresholdSettings(floor=(2.0, 2.0, 0.2), accel_gain=(0.5, 0.5, 0.01), velocity_gain=(3.0, 3.0, 0.1))
    eps = eps_r_series(th, [np.zeros(3), [0.4, -0.2, 1.0]], [np.zeros(3), [-2.0, 4.0, 10.0]], 1e-3)
    np.testing.assert_allclose(eps, [[2.0, 2.0, 0.2], [2.0 + 1.0 + 1.2, 2.0 + 2.0 + 0.6, 0.2 + 0.1 + 0.1]])


def test_auto_needs_a_classifier(robot):
    with pytest.raises(parasafe.ParasafeError, match="needs a classifier"):
        Controller(robot, hold(np.zeros(3)), ControllerSettings(reaction=ReactionSettings(strategy="auto")), None)


def test_auto_opens_the_classified_chains_elbow(robot):
    """Algorithm 1 (auto) answers a clamping with the elbow opening of the classified chain: a target
    that opens pi - qp_i, and a collision with the retraction."""
    x = np.array([0.03, 0.09, 0.2])
    q = robot.inverse_kinematics(x)
    st = robot.update(q[0::3], np.zeros(3), x_guess=x)
    for chain in (1, 2, 3):
        p = _planner(robot, classifier=OracleClassifier("clamping", chain))
        _step(p, 0.2, np.array([5.0, -11.0, 0.2]), st)
        assert _reactions(p) == (Strategy.ELBOW_OPENING,)
        q_open = robot.inverse_kinematics(p.events.target)
        assert (np.pi - q_open[3 * chain - 2]) > (np.pi - q[3 * chain - 2]) + np.deg2rad(2.9)
    p = _planner(robot, classifier=OracleClassifier("collision"))
    _step(p, 0.2, np.array([5.0, -11.0, 0.2]), st)
    assert _reactions(p) == (Strategy.RETRACTION,)
