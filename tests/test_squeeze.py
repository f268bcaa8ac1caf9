"""Clamping as a hand meets it: the ISO/TS 15066 hand in the elbow, the quasi-static (squeeze) path,
and never a trapped hand. On the twin, sensor noise and model error at their defaults."""

from __future__ import annotations

import types

import numpy as np
import pytest

import helpers
import parasafe
from parasafe import _core
from parasafe.contact.iso_ts_15066 import body_region
from parasafe.control import core_config
from parasafe.control.controller import Controller
from parasafe.control.core_fill import fill
from parasafe.control.settings import Strategy
from parasafe.control.squeeze import QuasiStaticSettings
from parasafe.experiments.build import build
from parasafe.experiments.metrics import RELEASE_FORCE_N
from parasafe.experiments.run import run
from parasafe.experiments.scenario import library, load_scenario
from parasafe.model.robot import Robot
from parasafe.sim.obstacles import ARM_STIFFNESS_N_PER_M
from parasafe.studies.failures import SLOW_RELEASE_S, slow_squeezes

HAND = body_region("hand_fingers")


def _joint(twin, name):
    m = twin.model
    return twin.data.qpos[m.jnt_qposadr[m.joint(name).id]]


def _xy(twin, name):
    return np.array([_joint(twin, f"{name}_x"), _joint(twin, f"{name}_y")])


@pytest.mark.slow
@pytest.mark.parametrize("mount", ["fixed", "held"])
def test_a_two_sided_squeeze_of_the_iso_hand_grows_as_the_elbow_closes(mount):
    """No reaction: both links of chain 1 press on the ISO/TS 15066 hand (75 N/mm per contact) at once
    and the squeeze grows while the elbow closes (qp_1 grows). At the end, at rest, each link's force
    is the hand's spring times its pad's compression (within 2 %), and a held hand is in equilibrium
    on the arm: the arm's spring times the hand's displacement is the sum of the two link forces
    (within 5 %). Fixed on ground, the hand stops the robot; held, it is pushed out of the elbow."""
    sc = load_scenario("clamping_chain1_0.05").replace(
        {"obstacle": {"mount": mount}, "controller.reaction.strategy": "none"}
    )
    setup = build(sc, warn=False)
    twin = setup.twin
    log = setup.loop().run(setup.task.end_time + 0.5)
    assert twin.obstacles[0].stiffness == HAND.spring_N_per_m
    reading = twin.contact()
    assert {"chain1_link1", "chain1_link2"} <= set(reading.bodies)
    sq, t = log["squeeze"][:, 0], log["t"]
    onset = int(np.argmax(sq > 0))
    phase = slice(onset, int(np.searchsorted(t, setup.task.end_time)))
    qp1 = np.array([Robot(twin.params).inverse_kinematics(x)[1] for x in log["x"][phase]])
    assert np.mean(sq[phase] > 0) > 0.95  # once both touch, both keep pressing (a held hand may slip)
    assert qp1[-1] - qp1[0] > np.deg2rad(0.5)  # the elbow closes on it
    assert float(np.corrcoef(sq[phase], qp1)[0, 1]) > 0.9  # and the squeeze grows with it
    assert sq[phase][-1] - sq[phase][0] > 10.0
    # the springs at rest
    per_link = {}
    for b, f in zip(reading.bodies, reading.forces):
        per_link[b] = per_link.get(b, 0.0) + f
    pads = [np.linalg.norm(_xy(twin, f"obstacle0_pad{k}")) * HAND.spring_N_per_m for k in (0, 1)]
    per_link_names = ["chain1_link1", "chain1_link2"]
    links = sorted(np.linalg.norm(per_link[b]) for b in per_link_names)
    np.testing.assert_allclose(sorted(pads), links, rtol=0.02)
    # the log's per-body forces on the hand are the same springs (link 1 and link 2 of chain 1)
    np.testing.assert_allclose(sorted(log["f_body"][-1, 0, [1, 2]]), sorted(pads), rtol=0.02)
    assert log["f_body"][-1, 0, [0, 3, 4, 5, 6]].max() == 0.0 and list(log["bodies"][1:3]) == per_link_names
    if mount == "held":
        arm = ARM_STIFFNESS_N_PER_M * np.linalg.norm(_xy(twin, "obstacle0"))
        assert arm == pytest.approx(np.linalg.norm(reading.total[0]), rel=0.05)
        assert 10.0 < reading.squeeze[0] < 40.0  # pushed out until the arm holds it
    else:
        assert reading.squeeze[0] > 100.0  # the robot's impedance presses on


@pytest.mark.slow
def test_a_slow_squeeze_at_the_tasks_end_is_missed_by_the_transient_path_caught_and_released():
    """The held hand in chain 2's elbow at 0.05 m/s: the squeeze settles at ~20 N when the task ends.
    Only 25-45 % of a squeeze shows in F^: the estimate stays below eps_r throughout (the transient
    path cannot see it). The quasi-static path can: it detects the squeeze once the true elbow torque
    (squeeze x lever, measured at the twin's contact point on link 2) is above its threshold torque
    (the estimate lags a rising load, so it never fires below it, up to the model's error: 20 %).
    With Algorithm 1 the squeeze is then released and nothing is left squeezed. The estimator is
    the paper's observer with its 10 N thresholds, under which the transient path is blind to it
    (the default IMU fusion's 4 N floor sees this squeeze on the transient path too)."""
    base = load_scenario("clamping_chain2_0.05").replace({"controller.estimator.kind": "momentum"})
    blind = base.replace({"controller.detection.quasi_static.enabled": False, "controller.reaction.strategy": "none"})
    res = run(blind)
    eps_r = np.asarray(build(blind, warn=False).controller.settings.detection.thresholds.floor)
    assert not res.metrics.detected
    assert np.all(np.abs(res.log["F_hat"]).max(axis=0) < eps_r)
    end = res.log["squeeze"][-1, 0]
    assert 15.0 < end < 30.0 and end > 0.9 * res.log["squeeze"].max()  # settled at ~20 N, held

    setup = build(base.replace({"controller.reaction.strategy": "none"}), warn=False)
    ctl = setup.controller
    at = {}

    def watch(k, tw, cmd):
        if ctl.events.detection_s is not None and not at:
            c = tw.contact()
            robot = Robot(tw.params)
            B = robot.elbows(tw.true_q())[1]
            P = [p for p, b in zip(c.points, c.bodies) if b == "chain2_link2"]
            at.update(squeeze=float(c.squeeze[0]), lever=float(np.linalg.norm(P[0] - B)))

    setup.loop().run(base.duration, on_step=watch)
    ev = ctl.events
    assert ev.detection_path == "quasi_static"
    threshold = ctl.detector.squeeze.settings.elbow_torque_Nm
    assert at["squeeze"] * at["lever"] >= 0.8 * threshold
    assert at["squeeze"] < end  # before the squeeze had settled

    m = run(base.replace({"classifier": "oracle"})).metrics
    assert m.detected and m.released and m.reactions[0] == Strategy.ELBOW_OPENING
    assert not m.zero_g_triggered


@pytest.mark.parametrize("chain", [1, 2, 3])
def test_a_release_without_an_elbow_opening_inside_the_limits_yields(robot, chain):
    """The compiled planner: a loaded elbow at rest near the workspace's phi limit (40 deg; the
    reaction's room ends at 90 % of it, 36 deg). At phi = 35.6 deg no elbow opening of any chain
    fits: the release yields to the squeeze instead, along F^ by at most the retraction distance
    with the orientation held, on a path inside the limits with room (motion along F^ takes energy
    out of the springs that push). Outside the room nothing fits: zero-g
    (test_transitions.test_a_release_with_nothing_inside_the_limits_goes_to_zero_g)."""
    from parasafe.contact.elbow_opening import within
    from parasafe.control.controller import ControllerSettings
    from parasafe.control.events import from_core, note_line
    from parasafe.control.settings import ReactionSettings
    from parasafe.control.trajectory import hold
    from test_transitions import F_SQUEEZE, detection, measured

    st = measured(robot, 35.6)
    # released at once, without the probe that would first turn the platform away from this pose
    # (the probe: test_rest_probe.py)
    p = helpers.core_planner(robot, hold(st.x), ReactionSettings(strategy="retraction", rest_probe_angle=0.0))
    det = detection()
    sq = detection(loaded_chain=chain).squeeze
    sq.loaded, sq.chain = False, 0  # above the at-rest floor, undetected
    det.squeeze = sq
    p.step(1.0, F_SQUEEZE, det, st)
    notes = " | ".join(note_line(n) for n in p.events.notes)
    assert "no elbow opening inside the limits" in notes, notes
    assert "yields to the squeeze instead" in notes and p.mode == _core.Mode.REACTION, notes
    assert from_core(p.events).reactions == (Strategy.RETRACTION,)
    target = p.trajectory.at(p.trajectory.end_time)[0]
    x = np.asarray(st.x)
    step = target[:2] - x[:2]
    settings = ControllerSettings()
    assert target[2] == pytest.approx(x[2], abs=1e-12)  # the orientation held
    assert 0 < np.linalg.norm(step) <= settings.reaction.distance + 1e-12
    np.testing.assert_allclose(step / np.linalg.norm(step), F_SQUEEZE[:2] / np.linalg.norm(F_SQUEEZE[:2]), atol=1e-9)
    room = settings.supervisor.margins().with_room()
    assert all(within(robot, x + s * (target - x), room) is None for s in np.linspace(0, 1, 51))


# clamping_chain2_0.4: the shipped networks name the wrong chain (tests/test_classifier.py WRONG_AT_DETECTION);
# chain 1's elbow opening presses harder and is stopped, zero-g yields and an elbow opening at rest
# releases the hand (control.planner), where zero-g used to drift into the workspace limit
@pytest.mark.slow
@pytest.mark.parametrize("name", [n for n in library() if n.startswith("clamping")])
def test_no_shipped_clamping_ends_with_a_squeeze_held(name):
    """Every shipped clamping as shipped (Algorithm 1 with the shipped networks): released, nothing
    squeezed at the end, no fault, within the hand's ISO/TS 15066 quasi-static limit."""
    res = run(load_scenario(name))
    m = res.metrics
    assert m.detected and m.released, m
    assert res.log["squeeze"][-1].max() == 0.0
    assert m.fault is None
    assert m.max_contact_force_N <= HAND.quasi_static_N


@pytest.mark.slow
def test_braking_never_holds_a_squeeze():
    """The held hand squeezed at ~18 N, the robot at rest; then the supervisor trips (safe_brake). The
    brake's damping alone yields at a few cm/s and leaves the hand squeezed a second later (the
    drives' friction holds the rest); braking that yields to a squeeze the quasi-static path sees
    releases it, and brakes the robot to rest afterwards."""
    sc = load_scenario("clamping_chain1_0.05").replace({"controller.reaction.strategy": "none"})

    def squeeze_after_trip(release: bool):
        with pytest.MonkeyPatch.context() as mp:
            if not release:  # the brake adds none of the estimate: its damping alone
                mp.setattr(core_config, "RELEASE_MAX", np.zeros(3))
            setup = build(sc, warn=False)
        ctl = setup.controller
        t_trip = setup.task.end_time + 0.3

        def trip(k, tw, cmd):
            if ctl.supervisor.reason is None and tw.time >= t_trip:
                ctl.supervisor.trip("workspace_limit", tw.time, "test")

        log = setup.loop().run(t_trip + 1.2, on_step=trip)
        k = int(np.searchsorted(log["t"], t_trip))
        return log["squeeze"][k, 0], log["squeeze"][-1, 0], np.abs(log["xd"][-1]).max(), ctl.supervisor.safe_state

    before, left_braking, _, state = squeeze_after_trip(release=False)
    assert state == "safe_brake" and before > 15.0
    assert left_braking > 2.0
    _, left, speed, _ = squeeze_after_trip(release=True)
    assert left == 0.0 and speed < 0.01


def _settled_slow_squeeze():
    """A slow squeeze of the failure study (``studies.failures.slow_squeezes``: chain 3, the hand on
    the 1 N/mm arm met late in a 0.05 m/s motion) with the paper's observer, whose 10 N thresholds
    leave it to the squeeze path, run 3 s past the task's end; and when the task ends (s)."""
    case = slow_squeezes(9, 0)[8]
    assert case.scenario.obstacle.chain == 3
    sc = case.scenario.replace({"controller.estimator.kind": "momentum"})
    return sc.replace(duration=round(case.rest_s + 3.0, 3)), case.rest_s


@pytest.mark.slow
def test_a_squeeze_settled_below_the_threshold_at_the_tasks_end_is_released_at_rest():
    """The hand squeezed at 5-7 N when the task ends, below the squeeze path's 15 N threshold and
    eps_r: blind (no reaction), nothing ever detects it and it is still on the hand 3 s later. With
    the reaction, the elbow loaded above the floor at rest (``rest_squeeze_N``) is probed and opens:
    released within 0.5 s of the robot coming to rest (the study's SLOW_RELEASE_S), nothing left on the hand."""
    sc, rest_s = _settled_slow_squeeze()
    blind = run(sc.replace({"controller.reaction.strategy": "none"}), warn=False)
    sq = blind.log["squeeze"][:, 0]
    end = blind.log["t"] >= blind.log["t"][-1] - 0.1
    assert 5.0 < sq[end].mean() < 7.0 and not blind.metrics.detected
    assert sq[-1] > 5.0  # held to the end of the run
    res = run(sc, warn=False)
    m = res.metrics
    # the probe at rest (test_rest_probe.py) keeps it: the reading stays up while the other drives slide
    assert any("still loaded: a squeeze" in n for n in m.notes), m.notes
    # and its turn leaves the chain's links still: the squeeze grows by less than the ~1 N of impedance
    # force the drives' friction held off the hand at rest (measured: 5.92 -> 6.00 N)
    turn = [float(n.split(" s:")[0]) for n in m.notes if "the platform turns" in n or "still loaded" in n]
    t, squeeze = res.log["t"], res.log["squeeze"][:, 0]
    before, during = squeeze[(t > turn[0] - 0.1) & (t < turn[0])], squeeze[(t >= turn[0]) & (t < turn[1])]
    assert during.max() <= before.max() + 1.0, (before.max(), during.max())
    assert m.released is True and m.release_s <= rest_s + SLOW_RELEASE_S, m.release_s
    assert m.force_on_person_at_end_N <= RELEASE_FORCE_N and res.log["squeeze"][-1, 0] == 0.0
    assert m.fault is None


@pytest.mark.slow
def test_free_motions_at_rest_stay_below_the_floor():
    """The shipped free motions at 1x and 2x sensor noise, with the default estimator and the paper's
    observer, 1.5 s at rest after the task: from release_settle_s after the task's end, at rest (where the
    planner reads it), no chain's elbow reads above the at-rest floor, and
    nothing is detected or released (the estimate at rest crosses the floor for moments, never for
    rest_dwell_s within rest_distance_m of C_i)."""
    for noise in (1.0, 2.0):
        for kind in ("auto", "momentum"):
            for name in [n for n in library() if n.startswith("free_motion")]:
                sc = load_scenario(name)
                sc = sc.replace(
                    {"duration": round(sc.motion.plan().end_time + 1.5, 3), "controller.estimator.kind": kind},
                    twin={"sensors": {"noise_scale": noise}},
                )
                setup = build(sc, warn=False)
                ctl = setup.controller
                above = []

                rest_from = setup.task.end_time + ctl.settings.reaction.release_settle_s

                def watch(k, tw, cmd):  # where the planner reads the floor: the task ended, at rest
                    d, st = ctl.cycle.detection, ctl.cycle.model
                    at_rest = st is not None and np.all(np.abs(st.xd) < ctl.settings.reaction.rest_speed)
                    if d is not None and d.squeeze is not None and tw.time >= rest_from and at_rest:
                        above.append(bool(np.any(d.squeeze.above_floor)))

                res = setup.run(on_step=watch)
                assert not any(above), (name, noise, kind)
                assert not res.metrics.detected and ctl.events.releases == 0, (name, noise, kind)


def test_the_quasi_static_path_sees_a_squeeze_on_its_chain_and_not_a_platform_push(robot):
    """Held for 0.5 s: a 20 N squeeze of chain i's elbow (link forces at 7 cm, as in tests/test_chain.py)
    is loaded on chain i alone, after the dwell; a 20 N push on the platform's rim whose line of action
    passes more than 3 cm from every coupling joint never is, however large its elbow torques."""
    from test_chain import _cross, elbow_squeeze

    x = np.array([0.02, -0.01, 0.05])
    q = robot.inverse_kinematics(x)
    st = robot.update(q[0::3], np.zeros(3), x_guess=x)
    s = QuasiStaticSettings()

    def hold(F, n=500):  # the compiled cycle's path; each reading's verdict as it was that cycle
        path = _core.QuasiStaticPath(fill(_core.QuasiStaticConfig(), s))
        return [
            types.SimpleNamespace(loaded=r.loaded, chain=r.chain, squeeze_N=r.squeeze_N)
            for r in (path.update(F, st.core, np.zeros(3), h=1e-3) for _ in range(n))
        ]

    for chain in (1, 2, 3):
        readings = hold(elbow_squeeze(robot, q, x, chain, 20.0, 0.07))
        loaded = [r.loaded for r in readings]
        first = loaded.index(True)
        assert first * 1e-3 >= s.dwell_s  # not before the dwell
        assert all(loaded[first:]) and {r.chain for r in readings[first:]} == {chain}
        assert readings[-1].squeeze_N == pytest.approx(20.0, rel=0.01)  # 1.4 Nm read at 7 cm
    Cs = robot.coupling_joints(q)
    pushes = 0
    for ang in np.deg2rad(np.arange(0, 360, 10)):
        P = x[:2] + 0.15 * np.array([np.cos(ang), np.sin(ang)])
        f = -20.0 * np.array([np.cos(ang + 0.5), np.sin(ang + 0.5)])
        if min(abs(_cross(Cs[j] - P, f / 20.0)) for j in range(3)) < 0.03:
            continue
        pushes += 1
        assert not any(r.loaded for r in hold(np.array([f[0], f[1], _cross(P - x[:2], f)])))
    assert pushes >= 10


def test_the_quasi_static_path_counts_time_not_samples(robot):
    """The same 20 N squeeze sampled every 1 ms and every 3 ms (two frames lost each time): the low-pass
    reads the same torque at the same instants, and the elbow is loaded at the same time to within one
    3 ms sample. Counting samples instead, the 3 ms path would load three times later."""
    from test_chain import elbow_squeeze

    x = np.array([0.02, -0.01, 0.05])
    q = robot.inverse_kinematics(x)
    st = robot.update(q[0::3], np.zeros(3), x_guess=x)
    F = elbow_squeeze(robot, q, x, 1, 20.0, 0.07)
    s = QuasiStaticSettings()
    loaded_at, torque_at = {}, {}
    for h in (1e-3, 3e-3):
        path = _core.QuasiStaticPath(fill(_core.QuasiStaticConfig(), s))
        n = round(0.3 / h)
        readings = [path.update(F, st.core, np.zeros(3), h=h) for _ in range(n)]
        loaded_at[h] = h * (1 + [r.loaded for r in readings].index(True))
        torque_at[h] = {round(h * (k + 1), 6): float(r.opening_torque[0]) for k, r in enumerate(readings)}
    assert abs(loaded_at[3e-3] - loaded_at[1e-3]) <= 3e-3
    for t, torque in torque_at[3e-3].items():
        assert torque == pytest.approx(torque_at[1e-3][t], rel=1e-9), t


def test_free_motions_never_load_an_elbow():
    """The shipped free motions with their default noise and model error: the quasi-static path stays
    below its threshold on every chain, every cycle (the transient path's test is in test_reaction)."""
    for name in [n for n in library() if n.startswith("free_motion")]:
        setup = build(load_scenario(name), warn=False)
        ctl: Controller = setup.controller
        seen = []

        def watch(k, tw, cmd):
            d = ctl.cycle.detection
            if d is not None:
                seen.append(
                    (d.quasi_static, float(np.max(d.squeeze.opening_torque)) / ctl.detector.squeeze.threshold())
                )

        setup.loop().run(setup.scenario.duration, on_step=watch)
        assert not any(loaded for loaded, _ in seen), name
        assert max(ratio for _, ratio in seen) < 1.0, name


def test_squeeze_settings_are_validated():
    for bad in (dict(squeeze_N=0.0), dict(lever_m=-0.1), dict(release_fraction=1.5), dict(dwell_s=float("nan"))):
        with pytest.raises(parasafe.ParasafeError):
            QuasiStaticSettings(**bad)
