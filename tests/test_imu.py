"""The platform IMU of the twin: MuJoCo's accelerometer and gyro read the platform's motion, the part's
noise, offsets, rate and latency are modelled as stated, and the controller handles IMU faults."""

import dataclasses

import mujoco
import numpy as np
import pytest

import parasafe
from helpers import frictionless
from parasafe.control.controller import Controller, ControllerSettings
from parasafe.control.estimators import EstimatorSettings, ImuMount
from parasafe.control.io import ImuSample
from parasafe.control.modes import Mode
from parasafe.control.planner import ReactionSettings
from parasafe.control.trajectory import hold
from parasafe.sim.imu import Imu, ImuSettings
from parasafe.sim.twin import Twin

MOUNT = ImuMount((0.05, -0.035), np.deg2rad(30.0))


def _rot(a):
    return np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])


def test_accelerometer_and_gyro_read_the_platform_motion():
    """Semi-implicit Euler moves the platform so that its second difference over a substep is the
    acceleration of the substep: (x_(n+1) - 2 x_n + x_(n-1)) / h^2 = a_n, and MuJoCo computes the
    step's sensors at its start. The IMU 6 cm off the origin then reads, in its frame turned by
    phi + 30 deg, a_n + alpha_n perp(r) - omega_n^2 r and +9.81 m/s^2 along z (the bench is
    horizontal); its gyro reads omega_n. Joint damping is left out, as the implicit integrator
    treats it otherwise."""
    params = frictionless(parasafe.load_robot().params)
    twin = Twin(params, x0=np.zeros(3), imu=ImuSettings(mount=MOUNT))
    m, d = twin.model, twin.data
    h = m.opt.timestep
    q0 = twin.true_q()[0::3].copy()
    x, acc, gyro = [twin.true_x()], [], []
    for n in range(1200):  # 0.6 s of a joint-space wobble: the platform translates and turns
        target = q0 + 0.06 * np.sin(2 * np.pi * np.array([3.0, 4.0, 5.0]) * n * h)
        d.ctrl[:] = 300.0 * (target - twin.true_q()[0::3]) - 8.0 * twin.true_qd_a()
        mujoco.mj_step(m, d)
        _, a_s, g_s = twin.imu_reading()
        acc.append(a_s)
        gyro.append(g_s)
        x.append(twin.true_x())
    x, acc, gyro = np.array(x), np.array(acc), np.array(gyro)
    a = (x[2:] - 2 * x[1:-1] + x[:-2]) / h**2  # a_n for n = 1 .. N-1
    w = (x[1:-1, 2] - x[:-2, 2]) / h  # omega_n: the velocity the step starts from
    phi = x[1:-1, 2]
    r = np.array([_rot(p) @ MOUNT.position for p in phi])
    perp = np.stack([-r[:, 1], r[:, 0]], axis=1)
    a_site = a[:, :2] + a[:, 2:3] * perp - w[:, None] ** 2 * r
    expected = np.array([_rot(-(p + MOUNT.yaw)) @ v for p, v in zip(phi, a_site)])
    reading = acc[1:]  # the reading of step n -> n+1 belongs to n
    assert np.abs(a[:, :2]).max() > 1.0 and np.abs(a[:, 2]).max() > 20.0  # it moved and turned
    np.testing.assert_allclose(reading[:, :2], expected, atol=1e-6 * np.abs(expected).max())
    np.testing.assert_allclose(reading[:, 2], -params.gravity[2], atol=1e-9)
    np.testing.assert_allclose(gyro[1:, 2], w, atol=1e-6 * np.abs(w).max())
    np.testing.assert_allclose(gyro[:, :2], 0.0, atol=1e-9)


def test_imu_noise_and_offsets_are_the_data_sheets():
    """At rest: the samples scatter with sigma = noise density x sqrt(ODR / 2) about the true
    reading plus an offset within the data sheet's +-20 mg / +-1 deg/s. With n = 4000 samples the
    sample sigma is within 5 / sqrt(2 n) = 5.6 % of sigma and the mean within 5 sigma / sqrt(n)."""
    s = ImuSettings(seed=3)
    imu = Imu(s, 1e-3)
    n = 4000
    samples = [imu.read(k * 1e-3, np.array([0.0, 0.0, 9.81]), np.zeros(3)) for k in range(n)]
    acc = np.array([x.acc for x in samples])[s.latency_cycles :]
    gyro = np.array([x.gyro for x in samples])[s.latency_cycles :]
    for data, density, offset, true in (
        (acc, s.accel_noise_density, s.accel_offset, np.array([0, 0, 9.81])),
        (gyro, s.gyro_noise_density, s.gyro_offset, np.zeros(3)),
    ):
        sigma = density * np.sqrt(s.odr_hz / 2)
        np.testing.assert_allclose(data.std(axis=0), sigma, rtol=5 / np.sqrt(2 * len(data)))
        bias = data.mean(axis=0) - true
        assert np.all(np.abs(bias) <= offset + 5 * sigma / np.sqrt(len(data)))
    again = Imu(s, 1e-3).read(0.0, np.array([0.0, 0.0, 9.81]), np.zeros(3))
    np.testing.assert_array_equal(again.acc, samples[0].acc)  # seeded
    other = Imu(dataclasses.replace(s, seed=4), 1e-3).read(0.0, np.array([0.0, 0.0, 9.81]), np.zeros(3))
    assert not np.allclose(other.acc, samples[0].acc)


def test_imu_rate_and_latency():
    """A 500 Hz part read at 1 kHz gives a new sample every other cycle (held in between, same
    counter); with a latency of two cycles the controller sees the sample taken two cycles ago."""
    imu = Imu(ImuSettings(odr_hz=500.0, latency_cycles=2, noise_scale=0.0), 1e-3)
    out = [imu.read(k * 1e-3, np.full(3, float(k)), np.zeros(3)) for k in range(12)]
    for k in range(2, 12):
        taken = k - 2  # the newest sample two cycles back ...
        taken -= taken % 2  # ... from a cycle the part sampled in
        assert out[k].t == pytest.approx(taken * 1e-3)
        assert out[k].acc[0] == taken
        assert out[k].seq == taken // 2 + 1
    with pytest.raises(parasafe.ParasafeError, match="odr_hz"):
        Imu(ImuSettings(odr_hz=300.0), 1e-3)


def test_measurement_carries_the_imu_sample_of_the_previous_cycle():
    twin = Twin(parasafe.load_robot().params, x0=np.zeros(3))
    m0 = twin.last_measurement
    m1 = twin.step(np.zeros(3))
    m2 = twin.step(np.zeros(3))
    assert m0.imu is not None and m0.imu.t == 0.0
    assert m2.imu.t == pytest.approx(m1.t - twin.model.opt.timestep)  # one cycle of latency
    assert Twin(parasafe.load_robot().params, x0=np.zeros(3), imu=None).last_measurement.imu is None


# -------------------------------------------------------------------------------- IMU faults


def _controller(kind):
    robot = parasafe.load_robot()
    settings = ControllerSettings(estimator=EstimatorSettings(kind=kind), reaction=ReactionSettings("none"))
    return Controller(robot, hold(np.zeros(3)), settings)


def _cycles(ctl, twin, n, edit=None):
    meas, cmds = twin.last_measurement, []
    for k in range(n):
        if edit is not None:
            meas = edit(k, meas)
        cmd = ctl.step(meas)
        assert np.all(np.isfinite(cmd.tau)) and np.all(np.abs(cmd.tau) <= twin.params.torque_limit)
        cmds.append(cmd)
        meas = twin.step(cmd.tau)
    return cmds


@pytest.mark.parametrize("kind", ["momentum", "kalman"])
def test_an_estimator_without_imu_does_not_need_one(kind):
    twin = Twin(parasafe.load_robot().params, x0=np.zeros(3), imu=None)
    ctl = _controller(kind)
    _cycles(ctl, twin, 50, edit=lambda k, m: dataclasses.replace(m, imu=None if k % 2 else m.imu))
    assert ctl.supervisor.reason is None


@pytest.mark.parametrize(
    "edit, fault",
    [
        (lambda k, m: dataclasses.replace(m, imu=None), "imu_missing"),
        (lambda k, m: dataclasses.replace(m, imu=dataclasses.replace(m.imu, acc=np.full(3, np.nan))), "imu_nonfinite"),
        (lambda k, m: dataclasses.replace(m, imu=dataclasses.replace(m.imu, gyro=np.zeros(2))), "imu_invalid"),
        (lambda k, m: dataclasses.replace(m, imu=ImuSample(0.0, 1, np.zeros(3), np.zeros(3))), "imu_stale"),
    ],
)
def test_a_bad_imu_sample_brakes_the_fusion_safely(edit, fault):
    """The fusion needs the IMU: a non-finite, malformed or stale (older than 10 ms) sample trips the
    supervisor into the brake (encoders and model still hold), with finite torques; missing samples
    are bridged until the newest one is older than imu_max_age_s."""
    twin = Twin(parasafe.load_robot().params, x0=np.zeros(3))
    ctl = _controller("fusion")
    newest = []
    cmds = _cycles(ctl, twin, 60, edit=lambda k, m: edit(k, m) if k >= 20 else (newest.append(m.imu.t), m)[1])
    assert ctl.supervisor.reason == fault
    assert cmds[-1].mode == Mode.SAFE_BRAKE
    if fault == "imu_missing":  # the first cycle (1 ms apart) whose newest sample is too old
        max_age = ctl.settings.supervisor.imu_max_age_s
        assert max_age < ctl.supervisor.trip_s - newest[-1] <= max_age + 1e-3 + 1e-9
    else:
        assert ctl.supervisor.trip_s == pytest.approx(0.02)


def test_auto_with_a_declared_imu_runs_the_fusion_when_the_first_frame_has_no_sample():
    """ "auto" is resolved at construction by the declared sensors, not by the first frame: a robot
    that declares its platform IMU runs the fusion even when the first bus frame carries no IMU
    sample (and its first cycles lack one), and the supervisor bridges those cycles."""
    twin = Twin(parasafe.load_robot().params, x0=np.zeros(3))
    settings = ControllerSettings(
        estimator=EstimatorSettings(kind="auto", platform_imu=True), reaction=ReactionSettings("none")
    )
    ctl = Controller(parasafe.load_robot(), hold(np.zeros(3)), settings)
    assert ctl.estimator_kind == "fusion"
    _cycles(ctl, twin, 200, edit=lambda k, m: dataclasses.replace(m, imu=None) if k < 3 else m)
    assert ctl.estimator.name == "fusion" and ctl.estimator.uses_imu
    assert ctl.supervisor.reason is None and not ctl.events.detection_s
