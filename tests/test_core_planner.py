"""The compiled planner (parasafe._core.Planner, src/core/include/parasafe/planner.hpp) against the
Python one it ports (control.planner.ReactivePlanner).

Lock-step: scenarios run on the twin with the Python controller; in every cycle the compiled planner
is handed the same inputs (t, F^, and the compiled twins of the detection and the model state: the
compiled detector fed the same data, test_core_detection.Mirror, which asserts on its own that it
decides as the Python one). Per cycle the two must be in the same mode and command the same zero-g,
stiffness and settling time, the same desired trajectory before the decision (``desired``) and the
same x_d, xd_d, xdd_d after it within TRAJ_TOL; at the end they must have recorded the same events,
the notes the same text once formatted (control.events).

Tolerances, and why: the inputs the planner acts on are equal to ~1e-12 (the compiled detection's
eps_r, squeeze and closed-since-onset angle: test_core_detection's TOL), and so are the targets the
reactions compute from them (test_core_reaction's STEP_TOL for the elbow opening). A jerk-limited
trajectory planned to a target a few ulps off switches its jerk phases ~1e-13 s earlier or later;
in the one cycle that straddles a switch the commanded acceleration then differs by j_max x 1e-13 s
(up to 1e5 m/s^3 x 1e-13 s = 1e-8 m/s^2: test_controller_replay's TAU_TOL says the same), every
other sample by the rounding of the profile's polynomials (~1e-15). TRAJ_TOL bounds the pose and
velocity, TRAJ_SWITCH_TOL the acceleration in such a straddling cycle (at most SWITCH_CYCLES of
them per run)."""

from __future__ import annotations

import dataclasses
import math
import types
from collections import Counter

import numpy as np
import pytest

from helpers import run_cpp_test
from parasafe import _core
from parasafe.contact.classify import OracleClassifier
from parasafe.control.core_config import reaction_config
from parasafe.control.events import from_core, note_line, note_text
from parasafe.control.impedance import STIFFNESS_BLEND_S
from parasafe.control.modes import MODE_LIST
from parasafe.experiments.build import build
from parasafe.experiments.presets import with_preset
from parasafe.experiments.scenario import load_scenario
from reference.controller import reference_build
from test_core_detection import Mirror, detection_config

TRAJ_TOL = 1e-9  # m, rad, m/s, rad/s (see the docstring)
TRAJ_SWITCH_TOL = 1e-7  # m/s^2, rad/s^2: the commanded acceleration in a cycle that straddles a jerk switch
SWITCH_CYCLES = 4  # cycles per run in which the acceleration may differ by more than TRAJ_TOL
VALUE_TOL = 1e-9  # the events' numbers: targets, forces seen


@pytest.fixture(autouse=True)
def _python_cycle():
    """This module's runs use the Python reference cycle whose pieces it compares (tests/reference/controller.py)."""
    with reference_build():
        yield


def core_classifier(classifier):
    """The compiled classifier a Python one holds (FNNClassifier / OracleClassifier .core), or None."""
    return None if classifier is None else classifier.core


class PlannerMirror:
    """The compiled planner beside a Python controller's: every desired() and step() of the Python
    planner is repeated on it and compared there."""

    def __init__(self, ctl, classifier=None):
        self.ctl = ctl
        self.detection = Mirror(ctl)  # the compiled detection of each cycle (and its own checks)
        py = ctl.planner
        if classifier is not None:  # Algorithm 1's classifiers replaced on both sides
            py.classifier = classifier
        s = ctl.settings
        self.core = _core.Planner(
            ctl.robot.core,
            py.task.core,
            np.asarray(py.K_task, float),
            reaction_config(py.settings),
            core_classifier(py.classifier),
            s.supervisor.margins().core(),
            py.squeeze_lever_m,
            py.squeeze_distance_m,
            py.rest_floor_Nm,
            STIFFNESS_BLEND_S,
        )
        self.worst: Counter[str] = Counter()
        self.count: Counter[str] = Counter()
        self.acc_cycles = 0
        self._hook(py)

    def _worse(self, name: str, err: float) -> None:
        self.worst[name] = max(self.worst[name], err)

    def _hook(self, py) -> None:
        desired, step = py.desired, py.step
        core = self.core

        def desired_hook(t):
            out = desired(t)
            for name, a, b in zip(("x_d", "xd_d", "xdd_d"), out, core.desired(t)):
                self._compare(f"desired {name}", a, b, t)
            return out

        def step_hook(t, F_hat, det, st):
            out = step(t, F_hat, det, st)
            c = core.step(t, np.asarray(F_hat, float), self.detection.detection, st.core)
            where = f"t = {t:.4f} s"
            assert core.mode == _core.Mode(MODE_LIST.index(py.mode)), (where, core.mode, py.mode)
            assert c.zero_g == out.zero_g, where
            assert c.settle_s == out.settle_s, where
            self._worse("K (N/m, Nm/rad)", float(np.max(np.abs(c.K - out.K))))
            assert np.max(np.abs(c.K - out.K)) <= 1e-9 * np.max(np.abs(out.K)), (where, c.K, out.K)
            for name, a, b in (("x_d", out.x_d, c.x_d), ("xd_d", out.xd_d, c.xd_d), ("xdd_d", out.xdd_d, c.xdd_d)):
                self._compare(name, a, b, t)
            self.count["cycles"] += 1
            self.count[str(py.mode)] += 1
            return out

        py.desired, py.step = desired_hook, step_hook

    def _compare(self, name: str, a, b, t: float) -> None:
        err = float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
        self._worse(name, err)
        if name.endswith("xdd_d") and err > TRAJ_TOL:
            self.acc_cycles += 1  # a cycle that straddles a jerk switch
            assert err <= TRAJ_SWITCH_TOL and self.acc_cycles <= 2 * SWITCH_CYCLES, (name, t, err)
            return
        assert err <= TRAJ_TOL, (name, f"t = {t:.4f} s", a, b)


def _same(a, b, tol: float = 0.0) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return math.isclose(float(a), float(b), rel_tol=0.0, abs_tol=tol)


def same_events(py, core: _core.Events, classifier: str | None) -> dict[str, float]:
    """The Python planner's events and the compiled planner's (control.events.from_core): the same in
    every field, the numbers within VALUE_TOL; the largest differences."""
    c = from_core(core, classifier)
    for name in ("detection_s", "reaction_start_s", "zero_g_s", "release_s", "pressed_harder_s", "corrected_s"):
        assert _same(getattr(py, name), getattr(c, name)), (name, getattr(py, name), getattr(c, name))
    for name in ("detection_path", "reactions", "squeeze_chain", "decided_as", "decided_chain", "releases"):
        assert getattr(py, name) == getattr(c, name), (name, getattr(py, name), getattr(c, name))
    assert py.press_stops == c.press_stops and py.classifier == c.classifier
    assert (py.rest_probes, py.rest_probes_free) == (c.rest_probes, c.rest_probes_free)
    for name in ("pressed_seen_N", "pressed_allowed_N"):
        assert _same(getattr(py, name), getattr(c, name), VALUE_TOL), name
    pc, cc = py.classification, c.classification
    assert (pc is None) == (cc is None)
    if pc is not None:
        assert (pc.clamping, pc.chain) == (cc.clamping, cc.chain)
        assert _same(pc.p_clamping, cc.p_clamping, 1e-12) or (math.isnan(pc.p_clamping) and math.isnan(cc.p_clamping))
        assert len(pc.p_chain) == len(cc.p_chain) and np.allclose(pc.p_chain, cc.p_chain, rtol=0, atol=1e-12)
    worst = {}
    for name in ("features", "target"):
        a, b = getattr(py, name), getattr(c, name)
        assert (a is None) == (b is None), name
        if a is not None:
            worst[name] = float(np.max(np.abs(np.asarray(a) - b)))
            assert worst[name] <= VALUE_TOL, (name, a, b)
    assert core.notes_dropped == 0 and core.history_dropped == 0
    assert c.notes == py.notes, (c.notes, py.notes)
    return worst


def _noted(text: str):
    return lambda ev: any(text in n for n in ev.notes)


def _executed(reaction: str):
    return lambda ev: ev.reaction == reaction


# label: (scenario, preset, overrides, s to run (None: the scenario's), the collision oracle, what it
# reaches: a check of the Python planner's events, so that each case covers what it is here for)
def _settled_squeeze():
    """The slow squeeze that settles at 5-7 N when the task ends (test_squeeze), 0.8 s past its end."""
    from test_squeeze import _settled_slow_squeeze

    sc, rest_s = _settled_slow_squeeze()
    return sc.replace(duration=round(rest_s + 0.8, 3))


CASES = {
    # the paper's observer: a squeeze below every threshold at the task's end, above the at-rest floor
    # only: the probe's turn still reads it, and the elbow opening releases it
    "settled_squeeze/probe": (
        _settled_squeeze,
        None,
        {},
        None,
        False,
        lambda ev: _noted("still loaded: a squeeze")(ev) and ev.releases >= 1 and ev.detection_path == "at_rest",
    ),
    # the transient path, Algorithm 1's FNN (the IMU fusion): the brake back, then at rest, the contact
    # still showing, the retraction's plan along F^ retraces the task's path instead
    "link2_collision_chain2_0.4": (
        "link2_collision_chain2_0.4",
        None,
        {},
        None,
        False,
        lambda ev: ev.reaction == "brake_back->retrace" and _noted("the contact still shows")(ev),
    ),
    # the momentum observer, planned from the moving state: the retraction runs to its end (the
    # squeeze path reads its inertia error as no squeeze: no stop, no elbow opening after it)
    "link2_collision_chain2_0.4/momentum": (
        "link2_collision_chain2_0.4",
        None,
        {"controller.estimator.kind": "momentum", "controller.reaction.brake_back": False},
        None,
        False,
        lambda ev: ev.press_stops == 0 and ev.reaction == "retraction",
    ),
    # the retraction into a held hand (the paper's strategy on a clamping): the watch stops it, it
    # yields, and the elbow is released from zero-g at rest
    "clamping_chain1_0.05/retraction": (
        "clamping_chain1_0.05",
        None,
        {"controller.reaction.strategy": "retraction"},
        None,
        False,
        lambda ev: ev.press_stops == 1 and ev.reaction == "retraction->hold->zero_g->elbow_opening",
    ),
    "link2_collision_chain2_0.4/kalman": (
        "link2_collision_chain2_0.4",
        None,
        {"controller.estimator.kind": "kalman"},
        None,
        False,
        _executed("brake_back->retrace"),
    ),
    # a clamping found by the squeeze path: the elbow opening
    "clamping_chain1_0.05_arm5": (
        "clamping_chain1_0.05_arm5",
        None,
        {},
        2.5,
        False,
        lambda ev: ev.detection_path == "quasi_static" and ev.reaction == "elbow_opening",
    ),
    # every strategy on the same clamping (zero-g: released from zero-g at rest)
    **{
        f"clamping_chain1_0.05/{s}": (
            "clamping_chain1_0.05",
            None,
            {"controller.reaction.strategy": s},
            None,
            False,
            lambda ev, s=s: ev.reactions[0] == s,
        )
        for s in ("zero_g", "retraction", "structure_opening", "retraction+structure_opening", "elbow_opening")
    },
    # the watch off: the retraction ends with the elbow loaded, released at rest from the reaction
    "clamping_chain1_0.05/retraction/unwatched": (
        "clamping_chain1_0.05",
        None,
        {"controller.reaction.strategy": "retraction", "controller.reaction.press_factor": 0.0},
        None,
        False,
        _executed("retraction->elbow_opening"),
    ),
    # the paper's settings: zero-g at eps_g after the retraction
    "paper/platform_collision_0.4": (
        "platform_collision_0.4",
        "paper",
        {"controller.reaction.strategy": "retraction"},
        None,
        False,
        _noted("zero-g (eps_g exceeded)"),
    ),
    # a fixed hand: eps_g during the retraction, an elbow opening halved at the workspace limit
    "clamping_chain1_0.05_fixed/retraction": (
        "clamping_chain1_0.05_fixed",
        None,
        {"controller.reaction.strategy": "retraction", "controller.reaction.press_factor": 0.0},
        None,
        False,
        lambda ev: _noted("eps_g exceeded")(ev) and _noted("halved")(ev) and ev.releases == 1,
    ),
    # a fixed hand held without releases: the contact persists after the reaction, zero-g
    "clamping_chain1_0.05_fixed/hold": (
        "clamping_chain1_0.05_fixed",
        None,
        {
            "controller.reaction.strategy": "structure_opening",
            "controller.reaction.press_factor": 0.0,
            "controller.reaction.max_releases": 0,
        },
        None,
        True,
        _noted("zero-g (contact persists after the reaction)"),
    ),
    # a clamping answered as a collision, planned from the moving state: the closed loop corrects it
    # (collision -> clamping) on the fixed hand, whose squeeze exceeds what the retraction's inertia
    # error explains (on the 20 N/mm arm it does not: there the watch stops the retraction first)
    "clamping_chain1_0.4_fixed/collision": (
        "clamping_chain1_0.4_fixed",
        None,
        {"controller.reaction.brake_back": False},
        None,
        True,
        lambda ev: ev.corrected_s is not None and ev.decided_as == "clamping" and ev.press_stops == 1,
    ),
    # the same with the brake back: the contact no longer shows at the pose of the detection, and the
    # robot retraces the task's path
    "clamping_chain1_0.4_arm20/collision/brake_back": (
        "clamping_chain1_0.4_arm20",
        None,
        {},
        None,
        True,
        lambda ev: ev.reaction == "brake_back->retrace" and _noted("the contact no longer shows")(ev),
    ),
}


def _run(label: str) -> PlannerMirror:
    name, preset, overrides, duration, collision, _ = CASES[label]
    sc = name() if callable(name) else load_scenario(name)
    sc = with_preset(sc, preset) if preset else sc
    setup = build(sc, overrides or None, warn=False)
    mirror = PlannerMirror(setup.controller, OracleClassifier("collision") if collision else None)
    loop = setup.loop()
    for _ in range(int(round((duration or sc.duration) / setup.twin.control_dt))):
        loop.step()
    py = setup.controller.planner
    worst = same_events(py.events, mirror.core.events, py.events.classifier)
    print(f"\n{label}: {py.events.reaction} {dict(mirror.count)}, {mirror.acc_cycles} straddling a jerk switch")
    print(f"  worst: {dict(mirror.worst) | worst}")
    return mirror


@pytest.mark.parametrize("label", list(CASES))
def test_the_compiled_planner_decides_as_the_python_one_every_cycle(label):
    mirror = _run(label)
    ev = mirror.ctl.planner.events
    assert CASES[label][-1](ev), (label, ev.reaction, ev.notes)
    assert mirror.count["cycles"] > 0 and len(mirror.core.events.notes) == len(ev.notes)


def test_a_core_planner_without_a_trajectory_goes_to_zero_g_from_the_measured_pose(robot):
    """Where Ruckig finds no reaction trajectory (the Python planner raises InputError there) the
    compiled planner does what is safe: zero-g from the measured pose, with a note. Limits Ruckig
    refuses (zero velocity: a config the Python settings never let through) make every plan fail."""
    from parasafe.control.controller import ControllerSettings
    from parasafe.control.trajectory import hold

    s = ControllerSettings()
    cfg = reaction_config(dataclasses.replace(s.reaction, strategy="retraction"))
    limits = cfg.limits
    cfg.limits = _core.MotionLimits(np.zeros(3), limits.acceleration, limits.jerk)
    x = np.array([0.01, -0.02, 0.05])
    task = hold(x, 0.0)
    qs = s.detection.quasi_static
    core = _core.Planner(
        robot.core, task.core, np.asarray(s.stiffness, float), cfg, None, s.supervisor.margins().core(),
        qs.lever_m, qs.max_distance_m, qs.rest_torque_Nm, STIFFNESS_BLEND_S,
    )  # fmt: skip
    st = robot.update_unchecked(robot.inverse_kinematics(x)[0::3], np.zeros(3), x)
    det = _core.Detector(detection_config(s.detection, armed=True), s.dt)
    F = np.array([30.0, 0.0, 0.0])
    out = core.step(0.5, F, det.update(F, st.core, np.zeros(3), np.zeros(3), h=s.dt), st.core)
    assert core.mode == _core.Mode.ZERO_G and out.zero_g and np.array_equal(out.x_d, st.x)
    assert [note_line(n) for n in core.events.notes] == ["0.500 s: zero-g (no reaction trajectory: Ruckig found none)"]
    assert from_core(core.events).reactions == ("retraction", "zero_g")
    core.reset(task.core)  # as new: the task, no events
    assert core.mode == _core.Mode.TASK and len(core.events.notes) == 0 and math.isnan(core.events.detection_s)
    assert all(np.array_equal(a, b) for a, b in zip(core.desired(0.7), task.at(0.7)))


def test_every_note_the_core_writes_has_a_text():
    """control.events.note_text formats every NoteCode (each ZeroGReason of a zero-g note)."""
    texts = set()
    for code in _core.NoteCode:
        reasons = list(_core.ZeroGReason) if code == _core.NoteCode.ZERO_G else [None]
        for reason in reasons:
            a = 0.0 if reason is None else float(int(reason))
            texts.add(note_text(types.SimpleNamespace(t=0.25, code=code, i=1, a=a, b=2.0)))
    assert len(texts) == len(_core.NoteCode) - 1 + len(_core.ZeroGReason)  # a text of its own each


@pytest.mark.slow
def test_the_planner_cycle_allocates_nothing():
    """src/core/tests/test_planner_no_heap.cpp: 120,000 cycles of every strategy through reactions,
    zero-g, releases, stops and corrections, every operator new of the process counted."""
    res = run_cpp_test("test_planner_no_heap")
    assert res.returncode == 0 and " 0 heap allocations" in res.stdout, res.stdout + res.stderr


@pytest.mark.slow
def test_the_controller_cycle_allocates_nothing():
    """src/core/tests/test_controller_no_heap.cpp: the whole compiled cycle over 12,000 cycles of a
    clamping run per estimator (detection, the elbow opening, zero-g, lost frames, a NaN sample's
    safe state tracking the robot), every operator new in step() counted."""
    res = run_cpp_test("test_controller_no_heap")
    assert res.returncode == 0, res.stdout + res.stderr
    assert res.stdout.count("0 heap allocations in step()") == 3, res.stdout


def test_the_compiled_planner_refuses_more_releases_than_its_records_hold(robot):
    """Events is sized for ReactionSettings.max_releases' declared bound (MAX_RELEASES): a config
    beyond it is refused at construction, naming the field."""
    from parasafe.control.controller import ControllerSettings
    from parasafe.control.trajectory import hold

    s = ControllerSettings()
    cfg = reaction_config(dataclasses.replace(s.reaction, max_releases=_core.MAX_RELEASES + 1))
    qs = s.detection.quasi_static
    margins = s.supervisor.margins().core()
    args = (np.asarray(s.stiffness, float), cfg, None, margins, qs.lever_m, qs.max_distance_m, qs.rest_torque_Nm)
    with pytest.raises(ValueError, match="max_releases"):
        _core.Planner(robot.core, hold(np.zeros(3)).core, *args, STIFFNESS_BLEND_S)
    cfg.max_releases = _core.MAX_RELEASES
    _core.Planner(robot.core, hold(np.zeros(3)).core, *args, STIFFNESS_BLEND_S)
