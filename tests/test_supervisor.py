"""One test per fault: each leads to its safe state, a reason code in the log, and a finite torque
within the motor limit."""

import logging

import numpy as np
import pytest

import parasafe
from parasafe import _core
from parasafe.control.controller import Controller, ControllerSettings
from parasafe.control.io import Measurement
from parasafe.control.planner import ReactionSettings
from parasafe.control.supervisor import SAFE_STATE, SupervisorSettings
from parasafe.control.trajectory import hold

LIMIT = 50.0


def _controller(robot, x0=np.zeros(3), **sup):
    settings = ControllerSettings(reaction=ReactionSettings(strategy="none"), supervisor=SupervisorSettings(**sup))
    return Controller(robot, hold(x0), settings)


def _meas(robot, x, seq, t=None, tau=np.zeros(3)):
    q = robot.inverse_kinematics(x)
    return Measurement(
        t=seq * 1e-3 if t is None else t, seq=seq, qa=q[0::3].copy(), qp=q[1::3].copy(), tau=np.array(tau, float)
    )


def _warm(ctl, robot, x0=np.zeros(3), n=5):
    for k in range(1, n + 1):
        cmd = ctl.step(_meas(robot, x0, k))
        assert cmd.fault is None and cmd.mode == "task"
    return n


def _approach(ctl, robot, x_from, x_to, k0, step=2e-4):
    """Feed measurements along the straight line x_from -> x_to (about 0.2 m/s at 1 kHz) until a trip."""
    n = int(np.ceil(np.linalg.norm(x_to - x_from) / step))
    cmd = None
    for i in range(1, n + 1):
        cmd = ctl.step(_meas(robot, x_from + (x_to - x_from) * i / n, k0 + i))
        if cmd.fault is not None:
            return cmd
    return cmd


def _assert_safe(cmd, reason, caplog):
    assert cmd.fault == reason
    assert cmd.mode == SAFE_STATE[reason]
    assert np.all(np.isfinite(cmd.tau)) and np.all(np.abs(cmd.tau) <= LIMIT)
    assert any("supervisor trip" in r.message and reason in r.message for r in caplog.records)


@pytest.fixture(autouse=True)
def _log(caplog):
    caplog.set_level(logging.WARNING, logger="parasafe.supervisor")


@pytest.mark.parametrize(
    "field, value", [("qa", [np.nan, 0.4, 0.4]), ("qp", [2.1, np.inf, 2.1]), ("tau", [0.0, -np.inf, 0.0])]
)
def test_non_finite_measurement(robot, caplog, field, value):
    ctl = _controller(robot)
    k = _warm(ctl, robot)
    m = _meas(robot, np.zeros(3), k + 1)
    setattr(m, field, np.array(value))
    cmd = ctl.step(m)
    _assert_safe(cmd, "measurement_nonfinite", caplog)
    assert np.all(cmd.tau == 0.0)  # torque off: the sensors cannot be trusted
    # latched: good data afterwards does not resume the task
    assert ctl.step(_meas(robot, np.zeros(3), k + 2)).mode == "safe_torque_off"


@pytest.mark.parametrize("field, value", [("qa", [4.0, 0.4, 0.4]), ("tau", [0.0, 90.0, 0.0]), ("qa", [0.1, 0.2])])
def test_out_of_range_measurement(robot, caplog, field, value):
    ctl = _controller(robot)
    k = _warm(ctl, robot)
    m = _meas(robot, np.zeros(3), k + 1)
    setattr(m, field, np.array(value))
    _assert_safe(ctl.step(m), "measurement_range", caplog)


def test_encoder_jump(robot, caplog):
    ctl = _controller(robot)
    k = _warm(ctl, robot)
    m = _meas(robot, np.zeros(3), k + 1)
    m.qa = m.qa + np.array([0.0, 0.08, 0.0])
    _assert_safe(ctl.step(m), "encoder_jump", caplog)


def test_stale_measurements_are_bridged_then_trip(robot, caplog):
    ctl = _controller(robot)
    k = _warm(ctl, robot)
    last = ctl.step(_meas(robot, np.zeros(3), k + 1))
    stale = _meas(robot, np.zeros(3), k + 1, t=(k + 2) * 1e-3)
    for _ in range(SupervisorSettings().max_stale_cycles):  # lost frames: the last command is repeated
        cmd = ctl.step(stale)
        assert np.array_equal(cmd.tau, last.tau) and cmd.mode == last.mode and cmd.fault is None
    _assert_safe(ctl.step(stale), "stale_measurement", caplog)


def test_forward_kinematics_failure(robot, caplog):
    ctl = _controller(robot, encoder_jump=10.0)  # let the jump through to the kinematics
    k = _warm(ctl, robot)
    m = _meas(robot, np.zeros(3), k + 1)
    m.qa = np.array([2.6, -2.6, 2.6])  # no assembly near the last pose
    cmd = ctl.step(m)
    assert cmd.fault in ("fk_failed", "singularity")
    _assert_safe(cmd, cmd.fault, caplog)


def test_type1_singularity_approach(robot, caplog):
    # walk the platform towards base joint 1 until leg 1 is nearly stretched
    d = robot.base_joints()[0] / np.linalg.norm(robot.base_joints()[0])
    for r in np.linspace(0.0, 0.6, 601):
        x = np.array([*(r * d), 0.0])
        try:
            q = robot.inverse_kinematics(x)
        except parasafe.ParasafeError:
            break
        if robot.type1_measure(q).min() < 0.15:
            break
    assert robot.type1_measure(q).min() < SupervisorSettings().type1_min
    settings = ControllerSettings(
        stiffness=(1.0, 1.0, 1.0),
        reaction=ReactionSettings(strategy="none"),
        supervisor=SupervisorSettings(workspace_xy=10.0),
    )
    ctl = Controller(robot, hold(np.zeros(3)), settings)  # weak spring: the approach is not a torque fault
    k = _warm(ctl, robot)
    cmd = _approach(ctl, robot, np.zeros(3), x, k)
    _assert_safe(cmd, "singularity_type1", caplog)


def test_type2_singularity_approach(robot, caplog):
    x = np.array([0.0, 0.0, np.deg2rad(48.5)])  # type II at phi ~ 49 deg
    assert robot.type2_measure(robot.inverse_kinematics(x), x) < SupervisorSettings().type2_min
    settings = ControllerSettings(
        stiffness=(1.0, 1.0, 0.01),
        reaction=ReactionSettings(strategy="none"),
        supervisor=SupervisorSettings(workspace_phi=np.pi),
    )
    ctl = Controller(robot, hold(np.zeros(3)), settings)
    k = _warm(ctl, robot)
    cmd = _approach(ctl, robot, np.zeros(3), x, k, step=2e-4)
    _assert_safe(cmd, "singularity_type2", caplog)
    assert cmd.x[2] < np.deg2rad(48.5)  # tripped on the way, before the singular pose


def test_active_joint_limit(caplog):
    base = parasafe.load_robot()
    tight = parasafe.Robot(base.params.with_changes(active_limits=np.deg2rad([-30.0, 27.0])))
    ctl = _controller(tight)
    # qa1 = 25.5 deg at home: within the 2 deg margin of the 27 deg limit
    cmd = ctl.step(_meas(tight, np.zeros(3), 1))
    _assert_safe(cmd, "joint_limit", caplog)
    # braking at rest (zero velocity, zero gravity on the bench): only the virtual wall acts, a spring
    # that pushes each joint inside the trip value less its band back towards it
    s = SupervisorSettings()
    inside = np.deg2rad(27.0) - s.joint_limit_margin - s.wall_band_joint
    qa = tight.inverse_kinematics(np.zeros(3))[0::3]
    np.testing.assert_allclose(cmd.tau, -s.wall_joint_stiffness * np.maximum(qa - inside, 0.0), atol=1e-9)
    assert np.all(cmd.tau < 0.0)


def test_workspace_limit(robot, caplog):
    ctl = _controller(robot, encoder_jump=10.0)
    k = _warm(ctl, robot)
    _assert_safe(ctl.step(_meas(robot, np.array([0.26, 0.0, 0.0]), k + 1)), "workspace_limit", caplog)


def test_workspace_limit_message_gives_phi_in_degrees_as_the_robot_file_does(robot, caplog):
    """phi 41 deg is beyond the 40 deg limit; the message says 41 deg, not 0.72 (rad)."""
    ctl = _controller(robot, encoder_jump=10.0)
    k = _warm(ctl, robot)
    cmd = ctl.step(_meas(robot, np.array([0.0, 0.0, np.deg2rad(41.0)]), k + 1))
    _assert_safe(cmd, "workspace_limit", caplog)
    assert "phi = 41.00 deg" in ctl.supervisor.message and "40.0 deg" in ctl.supervisor.message
    assert "0.7156" not in ctl.supervisor.message


def _sampled_chain_distance(robot, q, n=400):
    """Smallest distance between points sampled along the link axes of different chains: an upper
    bound of the true distance, within one sample spacing of it."""
    A, B, C = robot.base_joints(), robot.elbows(q), robot.coupling_joints(q)
    s = np.linspace(0.0, 1.0, n)[:, None]
    pts = [np.vstack([A[i] + s * (B[i] - A[i]), B[i] + s * (C[i] - B[i])]) for i in range(3)]
    pairs = [(i, j) for i in range(3) for j in range(i + 1, 3)]
    return min(np.min(np.linalg.norm(pts[i][:, None, :] - pts[j][None, :, :], axis=2)) for i, j in pairs)


def test_chain_distance_is_the_smallest_distance_between_links_of_different_chains(robot):
    for x in ([0.0, 0.0, 0.0], [0.12, -0.1, 0.3], [-0.15, 0.1, -0.35]):
        q = robot.inverse_kinematics(x)
        st = robot.update(q[0::3], np.zeros(3), q_guess=q)
        d = robot.chain_distance(q)
        assert robot.chain_distance(st) == pytest.approx(d, abs=1e-12)
        spacing = max(np.max(robot.params.l1), np.max(robot.params.l2)) / 399
        assert d <= _sampled_chain_distance(robot, q) <= d + spacing


def test_self_collision_distance(robot, caplog):
    st = robot.update(robot.home_q[0::3], np.zeros(3), x_guess=np.zeros(3))
    d_home = robot.chain_distance(st)
    ctl = _controller(robot, chain_distance_min=d_home + 0.01)  # chains closer than the threshold
    _assert_safe(ctl.step(_meas(robot, np.zeros(3), 1)), "self_collision", caplog)
    assert d_home > SupervisorSettings().chain_distance_min  # the bench at home is clear of it


def test_segment_segment_distance_kernel():
    p = lambda *a: np.array(a, float)  # noqa: E731
    d = _core.segment_segment_distance
    assert d(p(0, 0), p(1, 0), p(0.5, -1), p(0.5, 1)) == 0.0  # crossing
    assert d(p(0, 0), p(1, 0), p(0, 0.3), p(1, 0.3)) == pytest.approx(0.3)  # parallel
    assert d(p(0, 0), p(1, 0), p(2, 1), p(3, 1)) == pytest.approx(np.hypot(1, 1))
    assert d(p(0, 0), p(1, 0), p(0.5, 0.2), p(0.5, 2)) == pytest.approx(0.2)  # T: endpoint above the middle


def test_torque_beyond_motor_limit(robot, caplog):
    settings = ControllerSettings(stiffness=(2e6, 2e6, 1e5), reaction=ReactionSettings(strategy="none"))
    ctl = Controller(robot, hold(np.array([0.05, 0.0, 0.0])), settings)  # 50 mm error at 2000 N/mm
    cmd = ctl.step(_meas(robot, np.zeros(3), 1))
    _assert_safe(cmd, "torque_limit", caplog)
    np.testing.assert_allclose(cmd.tau, 0.0, atol=1e-9)  # zero-g on the horizontal bench


def test_cycle_overrun(robot, caplog):
    ctl = _controller(robot, overrun="trip", cycle_budget_s=1e-9)
    first = ctl.step(_meas(robot, np.zeros(3), 1))  # computed, but late: trips for the next cycle
    assert ctl.supervisor.reason == "overrun" and np.all(np.isfinite(first.tau))
    _assert_safe(ctl.step(_meas(robot, np.zeros(3), 2)), "overrun", caplog)


def test_overruns_are_counted_in_simulation(robot):
    ctl = _controller(robot, cycle_budget_s=1e-9)  # default overrun = "count"
    for k in range(1, 4):
        assert ctl.step(_meas(robot, np.zeros(3), k)).fault is None
    assert ctl.supervisor.overruns == 3


def test_safe_brake_opposes_motion(robot):
    """Damped braking: tau = g_x compensation - D qd_a (no gravity here), so it takes energy out."""
    from parasafe.control.trajectory import plan_point_to_point

    task = plan_point_to_point(np.array([0.2, 0.0, 0.0]), np.array([0.3, 0.0, 0.0]), 0.2)
    ctl = Controller(robot, task, ControllerSettings(reaction=ReactionSettings(strategy="none")))
    cmd = None
    for k in range(1, 2000):  # the robot follows its task into the limit
        cmd = ctl.step(_meas(robot, task.at(k * 1e-3)[0], k))
        if cmd.fault:
            break
    assert cmd.fault == "workspace_limit" and cmd.mode == "safe_brake"
    qd = np.asarray(ctl.core.velocity)  # the cycle's filtered motor velocities
    assert np.linalg.norm(qd) > 0.05
    assert np.dot(cmd.tau, qd) < 0


def test_fault_reaches_metrics(tmp_path):
    from parasafe.experiments.run import run
    from parasafe.experiments.scenario import load_scenario

    sc = load_scenario("free_motion_0.25").replace({"controller.reaction.strategy": "retraction"})
    # a task beyond the supervisor's workspace is refused before it runs, with the supervisor's reason
    with pytest.raises(parasafe.ConfigError, match="motion.goal.*workspace_limit"):
        run(sc.replace(motion={"goal": [0.0, 0.3, 0.0]}, duration=2.5))
    # a fault at run time reaches the metrics: half the frames lost, so more than max_stale_cycles (3)
    # in a row soon (probability 1/16 per cycle)
    res = run(sc.replace({"duration": 0.5, "twin.bus.drop_rate": 0.5}))
    assert res.metrics.fault == "stale_measurement" and res.metrics.fault_s > 0
    assert np.all(np.isfinite(res.log["tau"])) and np.all(np.abs(res.log["tau"]) <= LIMIT)


@pytest.mark.parametrize(
    "field, value",
    [
        ("type1_min", -0.1),
        ("type2_min", 2.0),
        ("workspace_xy", 0.0),
        ("workspace_phi", float("nan")),
        ("encoder_jump", "0.05"),
        ("max_stale_cycles", 2.5),
        ("brake_damping", -1.0),
        ("overrun", "panic"),
    ],
)
def test_supervisor_settings_reject_bad_values_naming_them(field, value):
    with pytest.raises(parasafe.InputError, match=f"SupervisorSettings.{field}") as info:
        SupervisorSettings(**{field: value})
    assert repr(value) in str(info.value)


@pytest.mark.parametrize(
    "field, convert",
    [
        ("seq", np.int64),
        ("t", np.float64),  # a NumPy scalar, not a Python float
        ("qa", lambda a: a.astype(np.float32).astype(np.float64).tolist()),
        ("tau", lambda a: a.astype(np.float32)),
    ],
)
def test_a_lookalike_measurement_takes_the_full_check_and_gets_the_same_torque(robot, field, convert):
    """The cycle's shortcut passes only the exact types; a measurement of the same values in other
    types is typed by the full check and commanded exactly as its plain twin."""
    from parasafe.control.controller import _exactly_typed

    plain, other = _controller(robot), _controller(robot)
    k = _warm(plain, robot)
    _warm(other, robot)
    m = _meas(robot, np.zeros(3), k + 1, tau=[0.1, -0.2, 0.3])
    for f in ("qa", "tau"):  # values a float32 holds exactly, so each conversion keeps them
        setattr(m, f, getattr(m, f).astype(np.float32).astype(np.float64))
    look = Measurement(m.t, m.seq, m.qa, m.qp, m.tau)
    setattr(look, field, convert(getattr(m, field)))
    assert _exactly_typed(m) and not _exactly_typed(look)
    a, b = plain.step(m), other.step(look)
    assert a.fault is None and b.fault is None
    assert np.array_equal(a.tau, b.tau)


def test_a_bool_counter_is_no_integer_on_either_path(robot, caplog):
    ctl = _controller(robot)
    k = _warm(ctl, robot)
    m = _meas(robot, np.zeros(3), k + 1)
    m.seq = True
    _assert_safe(ctl.step(m), "measurement_range", caplog)
