"""Momentum observer on the twin: a known external wrench is estimated with first-order error dynamics."""

import numpy as np
import pytest

import parasafe
from parasafe.control.controller import Controller, ControllerSettings
from parasafe.control.estimators import EstimatorSettings
from parasafe.control.planner import ReactionSettings
from parasafe.control.trajectory import hold
from parasafe.sim.sensors import SensorSettings
from parasafe.sim.twin import Twin

K_O = 20.0  # 1/s: time constant 50 ms
T_ON = 0.2  # s


def _run(wrench_of_t, duration, x0=np.zeros(3), frictionless=False):
    """Hold x0 under impedance control (no reaction) while the twin's platform feels wrench(t).
    Twin and controller share the nominal parameters: no model error, no sensor noise."""
    robot = parasafe.load_robot()
    if frictionless:
        robot = parasafe.Robot(
            robot.params.with_changes(
                active_viscous=[0.0] * 3, active_coulomb=[0.0] * 3, passive_viscous=[0.0] * 3, passive_coulomb=[0.0] * 3
            )
        )
    twin = Twin(robot.params, sensors=SensorSettings(torque_noise=0.0, noise_scale=0.0), x0=x0)
    ctl = Controller(
        robot,
        hold(x0),
        ControllerSettings(estimator=EstimatorSettings(gain=(K_O,) * 3), reaction=ReactionSettings(strategy="none")),
    )
    body = twin.model.body("platform").id
    meas = twin.last_measurement
    t, est, true = [], [], []
    for _ in range(int(duration / 1e-3)):
        w = wrench_of_t(meas.t)
        twin.data.xfrc_applied[body] = [w[0], w[1], 0.0, 0.0, 0.0, w[2]]
        cmd = ctl.step(meas)
        t.append(meas.t)
        est.append(cmd.F_hat.copy())
        true.append(w)
        meas = twin.step(cmd.tau)
    return np.array(t), np.array(est), np.array(true)


@pytest.fixture(scope="module")
def step_response():
    F = np.array([20.0, -12.0, 1.5])
    return F, _run(lambda t: F if t >= T_ON else np.zeros(3), 1.2)


def test_step_time_constant_within_10_percent(step_response):
    F, (t, est, _) = step_response
    for j in range(3):
        after = t >= T_ON
        reached = t[after][np.argmax(est[after, j] / F[j] >= 1 - np.exp(-1))]
        tau = reached - T_ON
        assert tau == pytest.approx(1 / K_O, rel=0.10), f"axis {j}: time constant {tau * 1e3:.1f} ms"


def test_step_steady_state_within_5_percent(step_response):
    F, (t, est, _) = step_response
    steady = est[t >= T_ON + 10 / K_O].mean(axis=0)
    np.testing.assert_allclose(steady, F, rtol=0.05)


def test_step_response_has_no_overshoot(step_response):
    """First-order error dynamics approach the step from below, without overshoot (5 % allowed for
    the friction and the 30 Hz velocity filter, which the ideal first order does not have)."""
    F, (t, est, _) = step_response
    after = t >= T_ON
    ratio = est[after] / F
    assert np.all(ratio.max(axis=0) <= 1.05), ratio.max(axis=0)
    assert np.all(ratio.min(axis=0) >= -0.02), ratio.min(axis=0)


def test_no_estimate_before_the_wrench(step_response):
    F, (t, est, _) = step_response
    assert np.all(np.abs(est[t < T_ON]) < 0.02 * np.abs(F))


def test_ramp_is_followed_with_the_lag_of_a_first_order_filter():
    """A ramp r t through a first-order lag: after the transient the estimate is r (t - 1/k_o).

    Under the ramp the robot yields slowly (about 20 mm/s); at such joint speeds the model's
    smoothed Coulomb friction (tanh, see model.Robot.friction) differs from MuJoCo's dry friction by
    up to ~10 % of 0.6 Nm, which shifts the lag by -35 %..+45 % per axis. That is model error;
    without friction the lag is 1/k_o within 1 % on every axis, which is what is asserted here."""
    r = np.array([40.0, 25.0, 2.0])  # N/s, N/s, Nm/s
    t, est, true = _run(lambda t: r * max(t - T_ON, 0.0), 0.8, frictionless=True)
    late = t >= T_ON + 6 / K_O
    expected = r * (t[late] - T_ON - 1 / K_O)[:, None]
    for j in range(3):  # within 5 % of the value, or of the lag r / k_o itself
        tol = 0.05 * np.maximum(np.abs(expected[:, j]), np.abs(r[j]) / K_O)
        assert np.all(np.abs(est[late, j] - expected[:, j]) <= tol), f"axis {j}"


def test_ramp_with_friction_lags_by_the_coulomb_mismatch():
    """With friction the ramp's apparent lag is off 1/k_o by -35 .. +45 % per axis (README): the
    robot yields slowly under the ramp (~20 mm/s), its joints turn at a few 0.01 rad/s, and there the
    model's smoothed Coulomb friction, fc tanh(qd / 0.02 rad/s), is short of the twin's dry friction
    (fc once sliding) by up to a quarter of fc. That shortfall, F_fr,model - F_fr,true (read from
    MuJoCo's friction constraints), is a wrench the model does not explain: the observer passes it
    through the same first-order lag as the external wrench. Estimate = lag(F_ext + F_fr,model -
    F_fr,true) within 5 % of the lag r / k_o, where lag(F_ext) alone misses by more."""
    from scipy.signal import lfilter

    from helpers import wrench_run

    r = np.array([40.0, 25.0, 2.0])
    t, est, F_ext, fr_true, fr_model, ctl = wrench_run(
        EstimatorSettings(gain=(K_O,) * 3), lambda t: r * max(t - T_ON, 0.0), 0.8
    )
    b, a = ctl.estimator.wrench_response()[0]
    lag = lambda u: lfilter(b, a, u, axis=0)  # noqa: E731
    late = t >= T_ON + 6 / K_O
    tol = 0.05 * np.abs(r) / K_O
    with_friction = np.abs(est - lag(F_ext + fr_model - fr_true))[late].max(axis=0)
    without = np.abs(est - lag(F_ext))[late].max(axis=0)
    assert np.all(with_friction <= tol), (with_friction, tol)
    assert np.all(without > tol), (without, tol)  # the friction mismatch is what shifts the lag
