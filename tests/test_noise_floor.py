"""The detection floor follows the estimate's online noise (control.detection.NoiseMonitor): at 3x sensor
noise the free motions that the thresholds fitted at 1x false-detect run without a detection, at
10x the controller warns once that its noise is above the calibrated level and states the delay the
raised floor costs, and `parasafe calibrate` fits the calibrated level from logs."""

from __future__ import annotations

import numpy as np
import pytest

from parasafe import _core
from parasafe.control.core_fill import fill
from parasafe.control.detection import CONTACT_RAMP_PER_S, noise_level
from parasafe.control.settings import ThresholdSettings, default_thresholds
from parasafe.experiments.run import run
from parasafe.experiments.scenario import load_scenario


@pytest.mark.parametrize("name", ["free_motion_1.0", "free_motion_1.5"])
def test_free_motion_at_3x_noise_is_not_detected(name):
    """At 3x sensor noise (twin.sensors.noise_scale) the 1x thresholds alone false-detect these
    motions (mostly on M_z); the floor raised by the online noise does not, and the noise stays below
    the warning level (noise_warn_ratio: 3x the calibrated level)."""
    sc = load_scenario(name).replace({"twin.sensors.noise_scale": 3.0})
    res = run(sc, warn=False)
    det = res.metrics.detection_s
    assert det is None or det != det, det  # no detection (None or NaN)
    eps = res.log["eps_r_t"][np.all(np.isfinite(res.log["eps_r_t"]), axis=1)]
    # the motion runs along y at constant x and phi: there eps_r without the raise is the floor
    floor = np.asarray(default_thresholds("fusion").floor)
    assert np.all(eps[:, [0, 2]] >= floor[[0, 2]] - 1e-12)  # raised, never lowered
    assert eps[:, 2].max() > floor[2] + 0.1  # M_z's floor rose by more than 0.1 Nm
    assert not [w for w in res.metrics.warnings if "noise" in w]


def test_at_10x_noise_the_controller_warns_once_with_the_delay_it_costs():
    """At 10x noise the online noise stays above 3x the calibrated level: one warning line in
    metrics.json and the log, with the raise and the delay it costs a contact ramping at
    CONTACT_RAMP_PER_S (raise / ramp)."""
    sc = load_scenario("free_motion_0.42").replace(
        {"twin.sensors.noise_scale": 10.0, "controller.reaction.strategy": "none", "duration": 0.8}
    )
    res = run(sc, warn=False)
    noisy = [w for w in res.metrics.warnings if "calibrated level" in w]
    assert len(noisy) == 1, res.metrics.warnings
    raised = [float(v) for v in noisy[0].split("raised by [")[1].split("]")[0].split(",")]
    delay = float(noisy[0].split("detected up to ")[1].split(" ms")[0])
    assert min(raised) > 0.0
    assert delay == pytest.approx(max(1e3 * np.array(raised) / CONTACT_RAMP_PER_S), abs=0.06)


@pytest.mark.parametrize("name", ["free_motion_0.42", "free_motion_0.05", "free_motion_diagonal_0.42"])
def test_at_10x_noise_the_start_is_no_contact(name):
    """The estimator starts from one sample and the raised floor needs samples of the noise: armed
    from the first cycle, the second cycle's F^ read M_z 1.15 x eps_r at 10x noise and two of these
    free motions reacted in free space. Armed after arm_after_s, none does, and once armed the
    estimate stays inside the 1.5 margin the thresholds were fitted with (1 / 1.5 of eps_r)."""
    sc = load_scenario(name).replace({"twin.sensors.noise_scale": 10.0, "duration": 1.0})
    res = run(sc, warn=False)
    assert res.metrics.detection_s is None, res.metrics.detection_s
    t, F, eps = res.log["t"], res.log["F_hat"], res.log["eps_r_t"]
    armed = t >= default_thresholds("fusion").arm_after_s
    assert np.abs(F[armed] / eps[armed]).max() < 1 / 1.5 * 1.3  # the fit's margin, with 30 % of it left
    # it arms well before the robot has moved: micrometres from its start
    assert np.abs(res.log["x"][~armed][:, :2] - res.log["x"][0, :2]).max() < 1e-4


def test_the_monitor_learns_every_sample_until_the_detector_arms():
    """Noise 5x the calibrated level, over the arming's 10 cycles (300 seeds): gated at the
    calibrated level most samples are left out and 1 run in 20 ends below 0.3 sigma; learned from
    every sample the running mean ends near sigma (its median within 25 %), 19 runs in 20 above
    0.6 sigma (a chi-square of 9 degrees of freedom has its 5th percentile at 0.37: sqrt 0.61)."""
    th = ThresholdSettings(noise=(0.5, 0.5, 0.05))
    s = 5 * np.asarray(th.noise)
    n = round(default_thresholds("fusion").arm_after_s / 1e-3)
    assert n == 10
    gated, ungated = [], []
    for seed in range(300):
        rng = np.random.default_rng(seed)
        g, u = (_core.NoiseMonitor(fill(_core.ThresholdConfig(), th), 1e-3) for _ in range(2))
        for _ in range(n):
            F = rng.normal(0.0, s)
            g.update(F, False)
            u.update(F, False, gated=False)
        gated.append(g.sigma / s)
        ungated.append(u.sigma / s)
    assert np.all(np.percentile(gated, 5, axis=0) < 0.3)
    assert np.all(np.abs(np.median(ungated, axis=0) - 1.0) < 0.25)
    assert np.all(np.percentile(ungated, 5, axis=0) > 0.6)


def test_the_monitor_measures_white_noise_and_ignores_a_contact_onset():
    """On white noise of sigma s the monitor's sigma converges to s (within 10 % after 5 windows) and
    raises the floor by noise_gain (s - noise); a contact's ramp (1 N/ms) on top, flagged detected
    once above the threshold, leaves the variance where it was (gated, then frozen)."""
    rng = np.random.default_rng(0)
    th = ThresholdSettings(noise=(0.5, 0.5, 0.05))
    dt, s = 1e-3, np.array([1.5, 0.5, 0.15])
    mon = _core.NoiseMonitor(fill(_core.ThresholdConfig(), th), dt)  # the compiled cycle's
    n = int(5 * th.noise_window_s / dt) * 2
    for _ in range(n):
        mon.update(rng.normal(0.0, s), False)
    np.testing.assert_allclose(mon.sigma, s, rtol=0.1)
    np.testing.assert_allclose(mon.raise_, th.noise_gain * np.maximum(mon.sigma - np.asarray(th.noise), 0))
    before = np.array(mon.sigma)
    for i in range(200):  # a 1 N/ms ramp on x: detected once above 10 N
        F = rng.normal(0.0, s) + np.array([1.0 * i, 0.0, 0.0])
        mon.update(F, bool(abs(F[0]) >= 10.0))
    assert mon.sigma[0] <= 1.1 * before[0]
    # the offline fit (parasafe calibrate) is the same monitor: the level of that noise
    F = rng.normal(0.0, s, size=(3000, 3))
    np.testing.assert_allclose(noise_level(F, dt), s, rtol=0.25)
    assert np.all(noise_level(F, dt) >= s * 0.95)  # the largest the monitor reached, not its mean


def test_the_floor_is_never_below_six_online_sigmas():
    """White noise on F^ just below the calibrated level (phi's sigma 0.094 Nm against 0.097, the
    fusion at 2x sensor noise in the soak): noise_gain x what exceeds the level raises nothing, and
    the 0.46 Nm floor would be 4.9 sigma; noise_sigmas keeps floor + raise at 6 sigma of the online
    noise. An axis without a calibrated level (0) is never raised."""
    th = default_thresholds("fusion")
    assert th.noise_sigmas == 6.0
    rng = np.random.default_rng(3)
    sigma = np.array([0.30, 0.30, 0.094])  # N, N, Nm: below the calibrated 0.55, 0.55, 0.097
    for noise, expect_raised in ((th.noise, True), ((0.0, 0.0, 0.0), False)):
        monitor = _core.NoiseMonitor(fill(_core.ThresholdConfig(), th, noise=np.asarray(noise, float)), 1e-3)
        for _ in range(3000):
            monitor.update(rng.normal(size=3) * sigma, False)
        online = monitor.sigma
        if expect_raised:
            assert online[2] < th.noise[2]  # below the calibrated level: the old rule raised nothing
            assert th.floor[2] + monitor.raise_[2] == pytest.approx(6.0 * online[2], rel=1e-9)
            assert np.all(np.asarray(th.floor[:2]) >= 6.0 * online[:2]) and np.all(monitor.raise_[:2] == 0.0)
        else:
            assert np.all(monitor.raise_ == 0.0)
