"""The reaction's acceleration limited by the motors, and zero-g that settles after the contact.

Both are our additions (the paper gives no reaction limits, and its zero-g is F_m = g_x alone);
the tests check them against their own definitions and against the twin's physics.
"""

import numpy as np
import pytest

from helpers import core_planner
from parasafe import _core
from parasafe.control.controller import Controller, ControllerSettings
from parasafe.control.detection import DetectionSettings
from parasafe.control.impedance import zero_g_force
from parasafe.control.modes import Mode
from parasafe.control.planner import ReactionSettings
from parasafe.control.trajectory import MotionLimits, core_limits, hold
from parasafe.sim.sensors import SensorSettings
from parasafe.sim.twin import Twin
from test_core_detection import detection_config

HIGH = MotionLimits((1.0, 1.0, 3.0), (1000.0, 1000.0, 60.0), (1e6, 1e6, 6000.0))


def motor_limited(limits: MotionLimits, st, torque_limit: float, margin: float, direction) -> MotionLimits:
    """The compiled cycle's motor_limited (src/core/reactions.cpp); direction None: none (zeros)."""
    u = np.zeros(3) if direction is None else np.asarray(direction, float)
    c = _core.motor_limited(core_limits(limits), st.core, torque_limit, margin, u)
    return MotionLimits(tuple(c.velocity), tuple(c.acceleration), tuple(c.jerk))


@pytest.mark.parametrize("x", [[0.0, 0.0, 0.0], [0.08, -0.05, 0.2], [-0.1, 0.1, -0.25]])
@pytest.mark.parametrize("margin", [0.5, 0.8])
def test_motor_limited_acceleration_keeps_every_motor_within_the_margin(robot, x, margin):
    x = np.array(x)
    q = robot.inverse_kinematics(x)
    st = robot.update(q[0::3], np.array([0.3, -0.2, 0.1]), x_guess=x)
    lim = robot.params.torque_limit
    bias = st.J_xqa.T @ (st.C @ st.xd + st.g + st.F_fr)

    def peak(a):  # the largest motor torque for the platform acceleration a (3,)
        return np.max(np.abs(bias + st.J_xqa.T @ (st.M @ a)))

    def corners(a):
        return [a * np.array([sx, sy, sp]) for sx in (-1, 1) for sy in (-1, 1) for sp in (-1, 1)]

    # without a direction: every corner of the per-axis box stays within the margin, one at it
    box = np.array(motor_limited(HIGH, st, lim, margin, None).acceleration)
    assert max(peak(c) for c in corners(box)) == pytest.approx(margin * lim, rel=1e-9)
    np.testing.assert_allclose(box / np.array(HIGH.acceleration), box[0] / HIGH.acceleration[0])  # one scale
    # along the reaction's line the motors are used up to the margin, and never less than the box
    u = np.array([np.cos(0.7), np.sin(0.7), 0.3])
    L = np.array(motor_limited(HIGH, st, lim, margin, u).acceleration)
    a_line = min(L[k] / abs(u[k]) for k in range(3))
    line = max(peak(a_line * u), peak(-a_line * u))
    assert line <= margin * lim * (1 + 1e-9)
    assert np.all(L >= box * (1 - 1e-12))
    # the jerk keeps the rise time a / j of the requested limits
    Lj = motor_limited(HIGH, st, lim, margin, u)
    np.testing.assert_allclose(
        np.array(Lj.jerk) / np.array(Lj.acceleration), np.array(HIGH.jerk) / np.array(HIGH.acceleration)
    )
    # limits lower than the motors' capacity are left alone
    low = MotionLimits((0.5, 0.5, 3.0), (1.0, 1.0, 6.0), (100.0, 100.0, 600.0))
    assert motor_limited(low, st, lim, margin, u) == low


def test_zero_g_force_damps_with_the_stated_time_constant(robot):
    x = np.array([0.02, 0.01, 0.1])
    q = robot.inverse_kinematics(x)
    st = robot.update(q[0::3], np.array([0.4, -0.1, 0.2]), x_guess=x)
    np.testing.assert_allclose(zero_g_force(st), st.g)
    # M_x xdd = -M_x xd / tau: the velocity decays as exp(-t / tau)
    np.testing.assert_allclose(zero_g_force(st, 0.1), st.g - st.M @ st.xd / 0.1)


def test_zero_g_settles_only_once_no_contact_is_detected(robot):
    """The compiled planner's zero-g: no settling while a contact is detected, zero_g_settle_s once
    it is over (0: the paper's zero-g, which never settles)."""
    x = np.zeros(3)
    q = robot.inverse_kinematics(x)
    st = robot.update(q[0::3], np.zeros(3), x_guess=x).core

    def planner(settle_s: float) -> _core.Planner:
        return core_planner(robot, hold(x), ReactionSettings(strategy="zero_g", zero_g_settle_s=settle_s))

    det = _core.Detector(detection_config(DetectionSettings(), armed=True), 1e-3)
    F, zero = np.array([0.0, 15.0, 0.0]), np.zeros(3)
    p = planner(0.1)
    out = p.step(0.1, F, det.update(F, st, zero, zero, h=1e-3), st)
    assert p.mode == _core.Mode.ZERO_G and out.zero_g and out.settle_s == 0.0  # yielding to the contact
    out = p.step(0.2, zero, det.update(zero, st, zero, zero, h=1e-3), st)
    assert out.zero_g and out.settle_s == pytest.approx(0.1)  # contact over: settle
    paper = planner(0.0)
    paper.step(0.1, F, det.update(F, st, zero, zero, h=1e-3), st)
    assert paper.step(0.2, zero, det.update(zero, st, zero, zero, h=1e-3), st).settle_s == 0


@pytest.mark.slow
def test_a_push_in_zero_g_ends_at_rest_within_the_settling_distance(robot):
    """The platform is pushed (60 N for 60 ms, zero-g at detection), then let go. Without
    settling it would coast on (the paper's zero-g); with it, once the estimate is below eps_r,
    M_x xdd = -M_x xd / tau - friction: the rest of the travel is at most v tau."""
    tau = 0.1
    twin = Twin(robot.params, sensors=SensorSettings(seed=3), x0=np.zeros(3))
    settings = ControllerSettings(reaction=ReactionSettings(strategy="zero_g", zero_g_settle_s=tau))
    ctl = Controller(robot, hold(np.zeros(3)), settings)
    body = twin.model.body("platform").id
    meas = twin.last_measurement
    settle_start = None
    for _ in range(1500):
        twin.data.xfrc_applied[body] = [60.0, 0.0, 0, 0, 0, 0] if 0.05 <= meas.t < 0.11 else 0.0
        cmd = ctl.step(meas)
        if settle_start is None and cmd.mode == Mode.ZERO_G and meas.t > 0.11 and not ctl.cycle.detection.detected:
            settle_start = (twin.true_x()[:2].copy(), float(np.linalg.norm(twin.true_xd()[:2])))
        meas = twin.step(cmd.tau)
    assert ctl.mode == Mode.ZERO_G and settle_start is not None
    x0, v0 = settle_start
    assert v0 > 0.05  # it was moving when the settling began
    travel = np.linalg.norm(twin.true_x()[:2] - x0)
    assert travel <= v0 * tau * 1.05 + 1e-3  # 1 mm: the estimate's last cycles and encoder quantisation
    assert np.linalg.norm(twin.true_xd()[:2]) < 1e-3  # at rest
