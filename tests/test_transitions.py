"""The controller's state machine (src/core/transitions.cpp): docs/controller_api.md prints the
table the core holds, the table agrees with the supervisor's safe states, and each edge is either
driven by a behaviour test (EDGE_TESTS names it; the trips out of reaction and zero-g are here) or
named in NOT_YET: a new edge of the table fails here until it is one or the other."""

from __future__ import annotations

import ast
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import helpers
from parasafe import _core
from parasafe.control.modes import MODE_LIST, Mode
from parasafe.control.settings import Strategy
from parasafe.control.supervisor import SAFE_STATE, Fault
from parasafe.experiments.build import build

ROOT = Path(__file__).resolve().parents[1]
ROWS = [(src, trigger, outcome or "any", dst) for src, trigger, _, _, _, outcome, dst in _core.transitions()]

# (state, trigger, outcome) -> the test that drives the controller or the planner through that edge
EDGE_TESTS = {
    ("task", "gross", "any"): "test_control.py::test_zero_g_directly_above_eps_g",
    ("task", "detected", "a trajectory"): "test_control.py::test_detection_starts_the_retraction_with_softer_stiffness",
    ("task", "detected", "zero-g"): "test_control.py::test_strategy_zero_g_and_none",
    ("task", "loaded_at_rest", "a trajectory"): (
        "test_squeeze.py::test_a_squeeze_settled_below_the_threshold_at_the_tasks_end_is_released_at_rest"
    ),
    # the release near the phi limit: it yields (a trajectory) in test_squeeze; nothing fits (zero-g) here
    **{
        edge: "test_transitions.py::test_a_release_with_nothing_inside_the_limits_goes_to_zero_g"
        for edge in (
            ("task", "loaded_at_rest", "zero-g"),
            ("reaction", "loaded_at_rest", "zero-g"),
            ("reaction", "clamping_found", "zero-g"),
            ("zero_g", "zero_g_loaded_at_rest", "zero-g"),
        )
    },
    ("reaction", "gross", "any"): "test_control.py::test_eps_g_switches_to_zero_g_and_latches",
    ("reaction", "clamping_found", "a trajectory"): (
        "test_reaction_watch.py::test_a_clamping_answered_as_a_collision_is_corrected_in_the_loop"
    ),
    # structure_opening -> hold (the stop) -> zero_g (at rest)
    ("reaction", "pressed_harder", "any"): (
        "test_reaction_watch.py::test_a_structure_opening_that_drives_a_link_into_the_hand_is_stopped"
    ),
    ("reaction", "braked_back", "a trajectory"): (
        "test_brake_back.py::test_the_contact_gone_at_rest_retraces_the_tasks_path_never_beyond_its_start"
    ),
    ("reaction", "braked_back", "zero-g"): (
        "test_brake_back.py::test_a_plan_at_rest_with_no_step_inside_the_limits_goes_to_zero_g"
    ),
    ("reaction", "stopped_at_rest", "any"): (
        "test_reaction_watch.py::test_a_structure_opening_that_drives_a_link_into_the_hand_is_stopped"
    ),
    ("reaction", "contact_persists", "any"): (
        "test_control.py::test_contact_persisting_after_the_reaction_falls_back_to_zero_g"
    ),
    ("reaction", "loaded_at_rest", "a trajectory"): (
        "test_transitions.py::test_a_loaded_elbow_at_rest_is_released_from_the_mode_it_rests_in"
    ),
    ("zero_g", "zero_g_loaded_at_rest", "a trajectory"): (
        "test_transitions.py::test_a_loaded_elbow_at_rest_is_released_from_the_mode_it_rests_in"
    ),
    ("task", "sensor_fault", "any"): "test_supervisor.py::test_non_finite_measurement",
    ("task", "limit_fault", "any"): "test_safe_states.py::test_a_trip_at_speed_stops_within_the_damping_distance",
    ("task", "torque_fault", "any"): "test_safe_states.py::test_a_trip_at_speed_stops_within_the_damping_distance",
    **{
        (state, fault, "any"): "test_transitions.py::test_a_trip_in_reaction_or_zero_g_latches_its_safe_state"
        for state in ("reaction", "zero_g")
        for fault in ("sensor_fault", "limit_fault", "torque_fault")
    },
    **{
        (state, "reset_at_rest", "any"): "test_reset.py::test_reset_after_each_safe_state_only_from_rest"
        for state in ("safe_zero_g", "safe_brake", "safe_torque_off")
    },
}
# edges no test drives the controller through yet (each must be classified: a new edge fails below)
NOT_YET: set[tuple[str, str, str]] = set()
TRIP_OF = {"sensor_fault": "measurement_range", "limit_fault": "workspace_limit", "torque_fault": "torque_limit"}


def test_the_doc_prints_the_cores_table():
    done = subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "transition_doc.py"), "--check"], capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr


def test_every_state_is_a_mode_and_every_trip_lands_in_its_faults_safe_state():
    modes = {str(m) for m in MODE_LIST}
    assert {r[0] for r in ROWS} | {r[3] for r in ROWS} == modes
    trip_to = {r[1]: r[3] for r in ROWS if r[1].endswith("_fault")}
    # the supervisor's table (control.supervisor.SAFE_STATE) and the transition table agree
    classes = {
        "sensor_fault": ("measurement_nonfinite", "measurement_range", "encoder_jump", "stale_measurement"),
        "limit_fault": ("fk_failed", "singularity", "joint_limit", "workspace_limit", "self_collision", "imu_missing"),
        "torque_fault": ("torque_limit", "torque_nonfinite"),
    }
    for trigger, faults in classes.items():
        assert {str(SAFE_STATE[Fault(f)]) for f in faults} == {trip_to[trigger]}, trigger
    # safe states latch: nothing leaves one but a reset
    assert all(r[1] == "reset_at_rest" for r in ROWS if r[0].startswith("safe_"))


def test_every_edge_has_a_behaviour_test_or_is_named_as_not_yet():
    edges = {r[:3] for r in ROWS}
    assert set(EDGE_TESTS) | NOT_YET == edges and not set(EDGE_TESTS) & NOT_YET
    for edge, test in EDGE_TESTS.items():
        file, name = test.split("::")
        tree = ast.parse((ROOT / "tests" / file).read_text())
        assert name in {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef)}, (edge, test)


@pytest.mark.slow
@pytest.mark.parametrize("strategy, state", [("retraction", Mode.REACTION), ("zero_g", Mode.ZERO_G)])
@pytest.mark.parametrize("trigger", list(TRIP_OF))
def test_a_trip_in_reaction_or_zero_g_latches_its_safe_state(strategy, state, trigger):
    """A platform collision answered by a retraction (reaction) or zero-g: a fault of each class in
    that mode latches the table's safe state, which stays after the contact is gone."""
    setup = build("platform_collision_0.25", {"controller.reaction.strategy": strategy}, warn=False)
    loop, ctl = setup.loop(), setup.controller
    for _ in range(2000):
        loop.step()
        if ctl.mode == state:
            break
    assert ctl.mode == state
    ctl.supervisor.trip(TRIP_OF[trigger], loop.twin.time, "tripped by the test")
    to = next(r[3] for r in ROWS if r[0] == str(state) and r[1] == trigger)
    for _ in range(300):
        cmd = loop.step()
        assert str(cmd.mode) == to and str(ctl.mode) == to


@pytest.mark.slow
@pytest.mark.parametrize(
    "strategy, resting",
    [("retraction", Mode.REACTION), ("zero_g", Mode.ZERO_G)],  # a retraction that ends; zero-g at rest
)
def test_a_loaded_elbow_at_rest_is_released_from_the_mode_it_rests_in(strategy, resting):
    """A held hand clamped in chain 1's elbow at 0.05 m/s, answered by a retraction (the watch off,
    so that the retraction runs to its end) or by zero-g: at rest with the elbow still loaded, the
    planner releases it with chain 1's elbow opening, from the mode it rests in, and the hand ends free."""
    setup = build(
        "clamping_chain1_0.05",
        {"controller.reaction.strategy": strategy, "classifier": "oracle", "controller.reaction.press_factor": 0},
        warn=False,
    )
    loop, ctl = setup.loop(), setup.controller
    released_from = []
    for _ in range(int(round(setup.scenario.duration / setup.twin.control_dt))):
        mode, seen = ctl.planner.mode, len(ctl.planner.events.notes)
        loop.step()
        if any("elbow loaded while holding" in n for n in ctl.planner.events.notes[seen:]):
            released_from.append((mode, ctl.planner.mode))
    assert released_from and released_from[0] == (resting, Mode.REACTION), released_from
    assert ctl.events.reactions[-1] == Strategy.ELBOW_OPENING
    squeeze = loop.twin.contact().squeeze if loop.twin.data.ncon else np.zeros(1)  # no contact: nothing on it
    assert squeeze.max() == 0.0


# ------------------------------------------------- releases with nothing inside the limits: zero-g
NOTHING_FITS_PHI_DEG = 36.5  # outside the reaction's room (90 % of the 40 deg phi limit): no opening, no yield
F_SQUEEZE = np.array([5.0, -3.0, 0.2])  # N, N, Nm: the estimate while the elbow is loaded


def core_planner(robot, strategy: str, task, classifier=None):
    """The compiled planner with the default settings but the strategy."""
    from parasafe.control.settings import ReactionSettings

    return helpers.core_planner(robot, task, ReactionSettings(strategy=strategy), classifier)


def detection(transient=False, loaded_chain=0) -> _core.Detection:
    """A detector's verdict: a transient one, and/or chain ``loaded_chain``'s elbow loaded (1.5 Nm)."""
    det = _core.Detection()
    det.eps_r, det.eps_g = np.array([10.0, 10.0, 1.0]), np.array([40.0, 40.0, 4.0])
    det.transient = transient
    if loaded_chain:
        sq = _core.SqueezeReading()
        on = np.arange(3) == loaded_chain - 1
        sq.loaded, sq.chain, sq.squeeze_N = True, loaded_chain, 20.0
        sq.opening_torque, sq.free, sq.above_floor = np.where(on, 1.5, 0.0), ~on, on
        det.quasi_static, det.chain, det.squeeze = True, loaded_chain, sq
    return det


def measured(robot, phi_deg: float, xd=(0.0, 0.0, 0.0)):
    """The model of the robot measured at (0, 0, phi), moving at ``xd``."""
    x = np.array([0.0, 0.0, np.deg2rad(phi_deg)])
    q = robot.inverse_kinematics(x)
    qd_a = np.linalg.solve(robot.jacobian_x_qa(q, x), np.asarray(xd, float))
    st = robot.update(q[0::3], qd_a, x_guess=x)
    np.testing.assert_allclose(st.xd, xd, atol=1e-12)
    return st.core


# each case: the mode the release starts in, and the table's trigger
RELEASE_EDGES = {
    "task_loaded_at_rest": (Mode.TASK, "loaded_at_rest"),
    "reaction_loaded_at_rest": (Mode.REACTION, "loaded_at_rest"),
    "clamping_found": (Mode.REACTION, "clamping_found"),
    "zero_g_loaded_at_rest": (Mode.ZERO_G, "zero_g_loaded_at_rest"),
}


@pytest.mark.parametrize("edge", list(RELEASE_EDGES))
@pytest.mark.parametrize("chain", [1, 2, 3])
def test_a_release_with_nothing_inside_the_limits_goes_to_zero_g(robot, edge, chain):
    """The compiled planner, from each mode a release starts in, with the robot measured near the
    phi limit (NOTHING_FITS_PHI_DEG): no elbow opening of the chain fits there, nor (for an
    at-rest release) a yielding step, and the outcome is the table's: zero-g at the measured pose.
    The reactions start from (0, 0, 0); the at-rest ones are measured at the limit once they end."""
    from parasafe.contact.classify import OracleClassifier
    from parasafe.control.controller import ControllerSettings
    from parasafe.control.events import note_line
    from parasafe.control.trajectory import hold

    from_mode, trigger = RELEASE_EDGES[edge]
    assert (str(from_mode), trigger, "zero-g", "zero_g") in ROWS
    far = measured(robot, NOTHING_FITS_PHI_DEG)
    classifier = None
    if edge == "clamping_found":  # the default strategy, its networks answering "collision"
        strategy, classifier = ControllerSettings().reaction.strategy, OracleClassifier("collision").core
    else:
        strategy = "zero_g" if from_mode == Mode.ZERO_G else "retraction"
    start = measured(robot, 0.0) if from_mode == Mode.REACTION else far
    p = core_planner(robot, strategy, hold(start.x), classifier)
    t = 0.5
    if from_mode == Mode.TASK:  # the task ended; chain's elbow above the at-rest floor, undetected
        det = detection()
        sq = detection(loaded_chain=chain).squeeze
        sq.loaded, sq.chain = False, 0
        det.squeeze = sq
        p.step(t, F_SQUEEZE, det, far)
    else:
        p.step(t, np.array([30.0, 0.0, 0.0]), detection(transient=True), start)  # a contact
        assert MODE_LIST[int(p.mode)] == from_mode, [note_line(n) for n in p.events.notes]
        if edge == "clamping_found":  # moving into the contact, chain's elbow loaded
            t += 0.005
            into = -0.06 * F_SQUEEZE / np.linalg.norm(F_SQUEEZE)
            p.step(t, F_SQUEEZE, detection(loaded_chain=chain), measured(robot, NOTHING_FITS_PHI_DEG, into))
        else:  # at rest once the reaction has ended and settled, chain's elbow loaded
            t = max(t, p.trajectory.end_time) + 0.2
            p.step(t, F_SQUEEZE, detection(loaded_chain=chain), far)
    notes = " | ".join(note_line(n) for n in p.events.notes)
    assert MODE_LIST[int(p.mode)] == Mode.ZERO_G, notes
    assert "no elbow opening inside the limits" in notes, notes
    if edge == "clamping_found":  # a correction that does not fit goes to zero-g at once
        assert not math.isnan(p.events.corrected_s) and p.events.decided_chain == chain, notes
    else:
        assert p.events.releases == 1 and "no yielding step inside the limits" in notes, notes
    out = p.step(t + 0.001, F_SQUEEZE, detection(loaded_chain=chain), far)
    assert out.zero_g and np.array_equal(out.x_d, far.x), notes
