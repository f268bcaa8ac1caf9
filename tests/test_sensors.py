"""Sensors of the twin as on the bench: quantised encoders, noisy torque read-back (seeded), and
the controller's velocity estimate (finite difference + first-order 30 Hz low-pass)."""

from __future__ import annotations

import numpy as np
import pytest

from parasafe import _core
from parasafe.control.controller import ControllerSettings
from parasafe.control.core_fill import fill
from parasafe.control.filters import VELOCITY_CUTOFF_HZ
from parasafe.errors import InputError
from parasafe.sim.sensors import Sensors, SensorSettings
from parasafe.sim.twin import Twin


def _is_multiple(values, step) -> bool:
    k = np.asarray(values) / step
    return bool(np.all(np.abs(k - np.round(k)) < 1e-6))


@pytest.mark.parametrize("active, passive", [(2**20, 2**14), (4096, 1000), (1000, 4096)])
def test_encoders_round_each_angle_to_their_resolution(active, passive):
    """Each encoder reports its angle rounded to 2 pi / counts: a multiple of that step, within half
    a step of the truth, and really rounded (errors up to nearly half a step, not a finer grid)."""
    sensors = Sensors(SensorSettings(active_counts=active, passive_counts=passive, torque_noise=0.0))
    rng = np.random.default_rng(active + passive)
    angles = rng.uniform(-np.pi, np.pi, (3000, 2, 3))
    reads = [sensors.read(k * 1e-3, qa, qp, np.zeros(3)) for k, (qa, qp) in enumerate(angles)]
    for which, counts in ((0, active), (1, passive)):
        step = 2 * np.pi / counts
        q = np.array([r.qp if which else r.qa for r in reads])
        err = np.abs(q - angles[:, which])
        assert _is_multiple(q, step)
        assert err.max() <= step / 2 * (1 + 1e-9)
        assert err.max() > 0.45 * step


@pytest.mark.parametrize(
    "bad",
    [
        dict(active_counts=0),
        dict(passive_counts=2.5),
        dict(active_counts="4096"),
        dict(torque_noise=-0.1),
        dict(noise_scale=float("nan")),
        dict(torque_noise="a"),
        dict(seed=-1),
    ],
)
def test_sensor_settings_reject_bad_values_naming_them(bad):
    ((name, value),) = bad.items()
    with pytest.raises(InputError, match=f"SensorSettings.{name}") as info:
        SensorSettings(**bad)
    assert repr(value) in str(info.value)


def test_twin_encoders_report_multiples_of_their_resolution(robot):
    settings = SensorSettings(active_counts=4096, passive_counts=1000, seed=1)
    twin = Twin(robot.params, sensors=settings, x0=[0.02, -0.01, 0.05])
    for _ in range(20):
        meas = twin.step(np.array([1.0, -0.5, 0.7]))
        assert _is_multiple(meas.qa, 2 * np.pi / 4096)
        assert _is_multiple(meas.qp, 2 * np.pi / 1000)
        q = twin.true_q()
        assert np.all(np.abs(meas.qa - q[0::3]) <= np.pi / 4096 + 1e-12)
        assert np.all(np.abs(meas.qp - q[1::3]) <= np.pi / 1000 + 1e-12)
    # the default active encoders (2^20 counts) of the bench
    meas = Twin(robot.params).step(np.zeros(3))
    assert _is_multiple(meas.qa, 2 * np.pi / 2**20)
    assert _is_multiple(meas.qp, 2 * np.pi / 2**14)


@pytest.mark.parametrize("sigma, scale", [(0.05, 1.0), (0.05, 3.0), (0.2, 1.0)])
def test_torque_read_back_noise_has_the_configured_standard_deviation(sigma, scale):
    """N = 20000 samples per motor: the sample mean is within 5 sigma/sqrt(N) of the applied
    torque and the sample standard deviation within 3 % (6 x its own 1/sqrt(2N) spread) of
    torque_noise * noise_scale."""
    sensors = Sensors(SensorSettings(torque_noise=sigma, noise_scale=scale, seed=11))
    tau = np.array([1.5, -2.0, 0.25])
    n = 20000
    reads = np.array([sensors.read(k * 1e-3, np.zeros(3), np.zeros(3), tau).tau for k in range(n)])
    s = sigma * scale
    noise = reads - tau
    assert np.all(np.abs(noise.mean(axis=0)) <= 5 * s / np.sqrt(n))
    np.testing.assert_allclose(noise.std(axis=0, ddof=1), s, rtol=0.03)
    assert abs(np.corrcoef(noise[:, 0], noise[:, 1])[0, 1]) < 0.05  # independent channels
    assert abs(np.corrcoef(noise[:-1, 0], noise[1:, 0])[0, 1]) < 0.05  # white


def test_noise_free_sensors_return_the_applied_torque():
    sensors = Sensors(SensorSettings(noise_scale=0.0))
    tau = np.array([1.0, 2.0, 3.0])
    assert np.array_equal(sensors.read(0.0, np.zeros(3), np.zeros(3), tau).tau, tau)


def _measurements(robot, seed, n=50):
    twin = Twin(robot.params, sensors=SensorSettings(seed=seed), x0=[0.0, 0.0, 0.0])
    rng = np.random.default_rng(0)  # same torques for every seed
    return np.array([np.concatenate([(m := twin.step(rng.normal(0.0, 2.0, 3))).tau, m.qa, m.qp]) for _ in range(n)])


def test_sensor_noise_is_reproducible_with_the_seed_and_differs_with_another(robot):
    a, b, c = _measurements(robot, 5), _measurements(robot, 5), _measurements(robot, 6)
    assert np.array_equal(a, b)  # same seed: bit-identical readings
    assert not np.allclose(a[:, :3], c[:, :3])  # other seed: other torque noise
    np.testing.assert_array_equal(a[:, 3:], c[:, 3:])  # ...on the same physics (encoders)


def core_velocity(dt: float) -> _core.VelocityEstimator:
    return _core.VelocityEstimator(fill(_core.VelocityEstimatorConfig(), dt=dt, cutoff_hz=VELOCITY_CUTOFF_HZ))


@pytest.mark.parametrize("f_hz", [2.0, 10.0, 30.0, 60.0])
def test_velocity_estimate_is_a_first_order_30hz_low_pass_of_the_velocity(f_hz):
    """q = A sin(w t) sampled at 1 kHz: after the transient the estimate is a sine of amplitude
    A w / sqrt(1 + (f/f_c)^2) and phase -atan(f/f_c) relative to the true velocity A w cos(w t)
    (f_c = 30 Hz: -3 dB and -45 deg at 30 Hz). The 1 kHz discretisation (backward difference,
    half a sample late, and the exact-pole low-pass y += alpha (u - y), half a sample early)
    leaves < 3e-5 in amplitude and < 0.01 rad of phase up to 60 Hz (asserted: 1e-3 and 0.01 rad);
    against the exact discrete transfer function (1 - z^-1)/T * alpha / (1 - (1 - alpha) z^-1)
    the fit agrees to 1e-6."""
    T, A = 1e-3, 0.3
    w = 2 * np.pi * f_hz
    est = core_velocity(T)  # the compiled filter the cycle runs, the sine on every axis
    t = np.arange(0, 1.0, T)
    v = np.array([est.update(np.full(3, A * np.sin(w * tk)), T)[0] for tk in t])
    keep = t > 0.3  # 0.3 s >> 5.3 ms time constant
    basis = np.stack([np.cos(w * t[keep]), np.sin(w * t[keep])], axis=1)
    (c, s), *_ = np.linalg.lstsq(basis, v[keep], rcond=None)
    assert np.max(np.abs(basis @ [c, s] - v[keep])) < 1e-6 * A * w  # a pure sine: linear filter
    gain = (c - 1j * s) / (A * w)  # v = Re(gain * A w e^{jwt})
    fc = VELOCITY_CUTOFF_HZ
    amplitude, phase = abs(gain), np.angle(gain)
    print(
        f"{f_hz:5.1f} Hz: amplitude {amplitude:.5f} (first order {1 / np.sqrt(1 + (f_hz / fc) ** 2):.5f}), "
        f"phase {np.rad2deg(phase):.3f} deg (first order {-np.rad2deg(np.arctan(f_hz / fc)):.3f})"
    )
    assert amplitude == pytest.approx(1 / np.sqrt(1 + (f_hz / fc) ** 2), abs=1e-3)
    assert phase == pytest.approx(-np.arctan(f_hz / fc), abs=0.01)
    z = np.exp(1j * w * T)
    alpha = 1 - np.exp(-2 * np.pi * fc * T)
    H = (1 - 1 / z) / T * alpha / (1 - (1 - alpha) / z) / (1j * w)
    assert abs(gain - H) < 1e-6


def test_velocity_estimate_of_a_ramp_converges_to_the_slope():
    est = core_velocity(1e-3)
    slope = np.array([0.5, -1.0, 2.0])
    for k in range(200):
        v = est.update(slope * k * 1e-3, 1e-3)
    np.testing.assert_allclose(v, slope, rtol=1e-9)
    assert np.array_equal(core_velocity(1e-3).update(np.ones(3), 1e-3), np.zeros(3))  # first sample: zero


@pytest.mark.parametrize("dt", [0.0, float("nan"), -1e-3, "1e-3", True])
def test_the_controllers_cycle_rejects_a_bad_period_naming_it(dt):
    """The velocity filter runs on the controller's dt (its cutoff is the fixed VELOCITY_CUTOFF_HZ):
    a bad dt is refused where it is set, one line naming it and its value."""
    with pytest.raises(InputError, match="controller dt") as info:
        ControllerSettings(dt=dt)
    assert repr(dt) in str(info.value)
