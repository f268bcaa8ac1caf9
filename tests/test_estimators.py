"""Estimators of the external wrench on the twin: each follows a step and a ramp wrench as its own
analytic response says, and none reports a contact in a fast free motion with model error."""

import numpy as np
import pytest
from scipy import signal

import parasafe
from helpers import frictionless, wrench_run
from parasafe.control.controller import Controller, ControllerSettings
from parasafe.control.estimators import (
    EstimatorSettings,
    FusionSettings,
    ImuMount,
    KalmanSettings,
    MomentumKalman,
    default_thresholds,
    make_estimator,
)
from parasafe.control.planner import ReactionSettings
from parasafe.control.trajectory import plan_point_to_point
from parasafe.sim.builder import TIMESTEP
from parasafe.sim.imu import ImuSettings
from parasafe.sim.runner import ClosedLoop
from parasafe.sim.sensors import SensorSettings
from parasafe.sim.settings import ParameterPerturbation
from parasafe.sim.twin import CONTROL_DT, Twin

T_ON = 0.2  # s
STEP = np.array([20.0, -12.0, 1.5])  # N, N, Nm
RAMP = np.array([40.0, 25.0, 2.0])  # N/s, N/s, Nm/s
# The twin integrates a 1 ms cycle in n = 2 semi-implicit Euler substeps: under a constant
# acceleration a the platform moves h v + h^2 a (n + 1) / (2 n), so a finite difference over the
# cycle sees (n + 1) / (2 n) = 3/4 of the cycle's momentum gain (1/2 in continuous physics).
N_SUB = round(CONTROL_DT / TIMESTEP)
SHARE = (N_SUB + 1) / (2 * N_SUB)
# Fine encoders and no noise: the responses are those of the filters, not of the quantisation.
IDEAL = SensorSettings(active_counts=2**30, torque_noise=0.0, noise_scale=0.0)


def _expected(responses, F_ext):
    return np.stack([signal.lfilter(b, a, F_ext[:, j]) for j, (b, a) in enumerate(responses)], axis=1)


@pytest.fixture(scope="module")
def runs():
    """Step and ramp for the kalman filter and the fusion, on a frictionless twin = model."""
    params = frictionless(parasafe.load_robot().params)
    out = {}
    for kind in ("kalman", "fusion"):
        for name, wrench in (("step", lambda t: STEP * (t >= T_ON)), ("ramp", lambda t: RAMP * max(t - T_ON, 0.0))):
            t, F_hat, F_ext, *_, ctl = wrench_run(EstimatorSettings(kind=kind), wrench, 0.45, params, IDEAL)
            out[kind, name] = (t, F_hat, F_ext, ctl.estimator)
    return out


# ----------------------------------------------------------------------------------- kalman


def test_kalman_filter_is_the_kalman_bucy_filter_in_the_slow_limit():
    """For omega h << 1 the steady-state filter of the sampled model is the continuous Kalman-Bucy
    filter of a double integrator with white-noise input: damping 1/sqrt(2), natural frequency
    (q / (sigma_p^2 h))^(1/4), whatever the axis's inertia."""
    h, omega = 1e-3, 50.0  # rad/s: omega h = 0.05
    inertia = np.array([3.9, 3.9, 0.052])
    sigma_v = np.array([1e-3, 1e-3, 7e-3])
    q = omega**4 * (inertia * sigma_v) ** 2 * h
    est = MomentumKalman(KalmanSettings(velocity_noise=sigma_v, wrench_rate_density=np.sqrt(q)), h, inertia)
    np.testing.assert_allclose(est.damping, 1 / np.sqrt(2), rtol=0.01)
    np.testing.assert_allclose(est.omega, omega, rtol=0.02)


def test_kalman_default_follows_a_ramp_with_the_lag_of_its_second_order_dynamics(runs):
    """F^'' + K1 F^' + K2 F^ = K2 F_ext follows a ramp r t with the lag K1 / K2 = sqrt(2) / omega
    (~3 ms; the discrete filter's own poles give K1, K2). The continuous form holds to within half
    a control cycle: the discrete filter's zero and the finite difference's timing are finer."""
    t, F_hat, F_ext, est = runs["kalman", "ramp"]
    late = t >= T_ON + 30 / est.omega.min()
    lag = est.K1 / est.K2
    np.testing.assert_allclose(lag, np.sqrt(2) / est.omega, rtol=1e-3)
    expected = RAMP * (t[late, None] - T_ON - lag)
    tol = RAMP * CONTROL_DT / 2
    assert np.all(np.abs(F_hat[late] - expected) <= tol), np.abs(F_hat[late] - expected).max(axis=0)


@pytest.mark.parametrize("name", ["step", "ramp"])
def test_kalman_on_the_twin_is_its_transfer_function(runs, name):
    """The twin's estimate is the filter's closed-form transfer function applied to the wrench (the
    model is the twin's, so nothing else enters), within 2 % of the wrench's size: what the
    analysis leaves out is M_x's change while the robot yields and the loops' constraint compliance."""
    t, F_hat, F_ext, est = runs["kalman", name]
    expected = _expected(est.wrench_response(SHARE), F_ext)
    size = np.abs(F_ext).max(axis=0)
    assert np.all(np.abs(F_hat - expected) <= 0.02 * size), np.abs(F_hat - expected).max(axis=0) / size


# ----------------------------------------------------------------------------------- fusion


def test_fusion_sees_nothing_before_the_wrench_reaches_it(runs):
    """The encoder cycle after the wrench is the first to feel it, and its IMU sample arrives the
    IMU's latency later: until then the estimate is zero."""
    t, F_hat, F_ext, est = runs["fusion", "step"]
    blind = (t >= T_ON) & (t < T_ON + (1 + est.settings.imu_latency_cycles) * CONTROL_DT - 1e-9)
    assert blind.sum() == 1 + est.settings.imu_latency_cycles
    assert np.all(np.abs(F_hat[blind]) <= 0.01 * np.abs(STEP))


@pytest.mark.parametrize("name", ["step", "ramp"])
def test_fusion_on_the_twin_is_its_transfer_function(runs, name):
    """x, y: the estimate is the acceleration filter's response, late by one cycle and the IMU's
    latency, within 2 % of the wrench. phi: the angular acceleration comes from the gyro and the FK
    angle, whose cycle step the twin's integrator makes 3/4 h^2 alpha where the filter assumes
    1/2: the pose gain K[alpha, phi] turns that quarter into an error of K h^2 / 4 of the angular
    acceleration per cycle, over the ~10 cycles the phi response takes."""
    t, F_hat, F_ext, est = runs["fusion", name]
    expected = _expected(est.wrench_response(), F_ext)
    size = np.abs(F_ext).max(axis=0)
    err = np.abs(F_hat - expected).max(axis=0)
    assert np.all(err[:2] <= 0.02 * size[:2]), err / size
    k_pose = est.K_phi[2, 0]  # rad/s^2 per rad of pose innovation
    phi_budget = 10 * k_pose * CONTROL_DT**2 * (SHARE - 0.5) * size[2]
    assert err[2] <= phi_budget, (err[2], phi_budget)


def test_fusion_compensates_an_imu_off_the_platform_origin():
    """An IMU 6 cm off the origin, turned by 30 deg, reads alpha x r - omega^2 r on top of the
    origin's acceleration. Told its mounting, the filter estimates the wrench an IMU at the origin
    gives once the transient of a step has passed; during it the x and y estimates miss at most
    M_x |r| alpha of the tangential acceleration the phi filter has not caught up with (one
    accelerometer cannot tell it from a translation)."""
    params = frictionless(parasafe.load_robot().params)
    mount = ImuMount((0.05, -0.035), np.deg2rad(30.0))
    F = np.array([8.0, -5.0, 3.0])
    wrench = lambda t: F * (t >= T_ON)  # noqa: E731 - the platform turns too
    est = EstimatorSettings(kind="fusion", fusion=FusionSettings(mount=mount))
    t, F_off = _run_with_mount(params, est, ImuSettings(mount=mount), wrench)
    _, F_origin = _run_with_mount(params, EstimatorSettings(kind="fusion"), ImuSettings(), wrench)
    err = np.abs(F_off - F_origin)
    settled = t >= t[-1] - 0.05
    assert np.all(err[settled].max(axis=0) <= 0.02 * np.abs(F)), err[settled].max(axis=0)
    robot = parasafe.Robot(params)
    M = robot.mass_matrix(robot.home_q, robot.home_x)
    alpha = abs(np.linalg.solve(M, F)[2])  # rad/s^2 at the step
    bound = M.diagonal()[:2] * np.hypot(*mount.position) * alpha
    assert np.all(err[:, :2].max(axis=0) <= bound), (err[:, :2].max(axis=0), bound)


def _run_with_mount(params, est, imu, wrench):
    from parasafe.control.trajectory import hold

    robot = parasafe.Robot(params)
    twin = Twin(params, sensors=IDEAL, x0=np.zeros(3), imu=imu)
    ctl = Controller(robot, hold(np.zeros(3)), ControllerSettings(estimator=est, reaction=ReactionSettings("none")))
    body = twin.model.body("platform").id
    meas, t, F = twin.last_measurement, [], []
    for _ in range(400):
        w = wrench(meas.t)
        twin.data.xfrc_applied[body] = [w[0], w[1], 0, 0, 0, w[2]]
        cmd = ctl.step(meas)
        t.append(meas.t)
        F.append(cmd.F_hat.copy())
        meas = twin.step(cmd.tau)
    return np.array(t), np.array(F)


# ------------------------------------------------------------------------------ free motion


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["momentum", "kalman", "fusion"])
def test_no_detection_in_a_fast_free_motion_with_model_error(kind):
    """A 1.5 m/s motion across the workspace on a twin with the default model error (5 % masses
    and inertias, 20 % friction) and sensor noise: the estimator's default thresholds see no
    contact, and the supervisor has nothing to say."""
    true, nominal = ParameterPerturbation(seed=5).apply(parasafe.load_robot().params)
    start, goal = np.array([-0.15, -0.18, np.deg2rad(-8.0)]), np.array([0.15, 0.18, np.deg2rad(8.0)])
    twin = Twin(true, sensors=SensorSettings(seed=5), x0=start)
    task = plan_point_to_point(start, goal, 1.5, accel=12.0, jerk=200.0)
    settings = ControllerSettings(estimator=EstimatorSettings(kind=kind), reaction=ReactionSettings("retraction"))
    ctl = Controller(parasafe.Robot(nominal), task, settings)
    log = ClosedLoop(twin, ctl).run(task.duration + 0.3)
    assert np.linalg.norm(log["xd"][:, :2], axis=1).max() > 1.2  # it was fast
    assert ctl.events.detection_s is None, (kind, ctl.events.detection_s, np.abs(log["F_hat"]).max(axis=0))
    assert ctl.supervisor.reason is None


def test_estimator_settings_reject_bad_values():
    with pytest.raises(parasafe.ParasafeError, match="estimator must be one of"):
        EstimatorSettings(kind="oracle")
    with pytest.raises(parasafe.ParasafeError, match="wrench_rate_density"):
        KalmanSettings(wrench_rate_density=(1.0, -1.0, 1.0))
    with pytest.raises(parasafe.ParasafeError, match="jerk_density"):
        FusionSettings(jerk_density=(1.0, float("nan"), 1.0))
    with pytest.raises(parasafe.ParasafeError, match="needs the robot model"):
        make_estimator(EstimatorSettings(kind="kalman"), 1e-3)


@pytest.mark.parametrize("imu, kind", [(ImuSettings(), "fusion"), (None, "kalman")])
def test_the_auto_estimator_is_the_best_the_sensors_allow(robot, imu, kind):
    """The default ("auto"): the IMU fusion on a robot whose measurements carry a platform IMU
    sample, the momentum Kalman filter on one with the paper's sensors alone; each with the
    thresholds it was tuned for. Neither trips the supervisor."""
    twin = Twin(robot.params, imu=imu, x0=np.zeros(3))
    task = plan_point_to_point(np.zeros(3), np.array([0.0, 0.05, 0.0]), 0.2)
    declared = EstimatorSettings(kind="auto", platform_imu=imu is not None)  # the robot's declared sensors
    ctl = Controller(robot, task, ControllerSettings(estimator=declared, reaction=ReactionSettings(strategy="none")))
    assert ControllerSettings().estimator.kind == "auto" and ctl.estimator_kind == kind  # at construction
    ClosedLoop(twin, ctl).run(0.3)
    assert ctl.estimator_kind == kind and ctl.estimator.name == kind
    assert ctl.detector.thresholds == default_thresholds(kind)
    assert ctl.supervisor.reason is None and not ctl.events.detection_s
