"""The threshold's hold (control.settings ThresholdSettings.motion_hold_s, docs/estimators.md "The
threshold's hold"): while the robot follows its task, eps_r's motion terms are held at their peak and
decay with the task impedance's 1 / omega, because the robot, and the model error it carries, follows
a drop of the commanded acceleration with that lag."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import parasafe
from parasafe import _core
from parasafe.control.core_fill import fill
from parasafe.control.detection import eps_r_series
from parasafe.control.estimators import default_thresholds
from parasafe.control.settings import STIFFNESS_DEFAULT, ThresholdSettings
from parasafe.studies.soak import Soak, SoakSettings
from reference.detection import HeldThreshold

DT = 1e-3
TH = ThresholdSettings(
    floor=(4.0, 4.0, 0.4), accel_gain=(2.0, 1.5, 0.3), velocity_gain=(1.0, 2.0, 0.1), motion_hold_s=(0.04, 0.03, 0.02)
)


def test_the_default_hold_is_the_task_impedances_time_constant_in_phi_and_none_on_x_y():
    """phi: 1 / omega = sqrt(M_x,phiphi / K_phi) of the task impedance at the home pose, to 1 ms;
    x, y: not held (their floors hold the lag's error, docs/estimators.md)."""
    robot = parasafe.load_robot()
    x = np.asarray(robot.home_x, float)
    M = robot.mass_matrix(robot.inverse_kinematics(x), x)
    hold = ThresholdSettings().motion_hold_s
    assert hold[:2] == (0.0, 0.0)
    assert hold[2] == pytest.approx(np.sqrt(M[2, 2] / STIFFNESS_DEFAULT[2]), abs=1e-3)


def test_after_the_commanded_acceleration_drops_the_motion_term_decays_exponentially():
    """A 50 ms push at constant acceleration and speed, then nothing commanded: eps_r is the unheld
    threshold while the term grows, and floor + peak exp(-t / motion_hold_s) after the drop."""
    n_push, n = 50, 200
    xd = np.zeros((n, 3))
    xdd = np.zeros((n, 3))
    xd[:n_push], xdd[:n_push] = [0.3, -0.2, 0.5], [4.0, -3.0, 8.0]
    eps = eps_r_series(TH, xd, xdd, DT)
    floor = np.asarray(TH.floor)
    peak = np.asarray(TH.accel_gain) * np.abs(xdd[0]) + np.asarray(TH.velocity_gain) * np.abs(xd[0])
    np.testing.assert_allclose(eps[:n_push], np.broadcast_to(floor + peak, (n_push, 3)), rtol=1e-12)
    k = np.arange(1, n - n_push + 1)[:, None] * DT
    np.testing.assert_allclose(eps[n_push:], floor + peak * np.exp(-k / np.asarray(TH.motion_hold_s)), rtol=1e-12)
    # never below the unheld threshold, and zero hold is the unheld one
    unheld = eps_r_series(dataclasses.replace(TH, motion_hold_s=(0.0, 0.0, 0.0)), xd, xdd, DT)
    assert np.all(eps >= unheld) and np.array_equal(unheld[n_push:], np.broadcast_to(floor, (n - n_push, 3)))


def test_outside_a_task_the_threshold_is_the_cycles_own():
    """After a held peak, one cycle with ``hold`` false (a reaction, a safe state) gives the unheld
    threshold, and the hold starts again from there."""
    h = _core.HeldThreshold(fill(_core.ThresholdConfig(), TH))
    big, none = np.array([5.0, 5.0, 5.0]), np.zeros(3)
    h.update(none, big, h=DT)
    assert np.all(h.update(none, none, h=DT) > np.asarray(TH.floor))
    np.testing.assert_array_equal(h.update(none, none, False, h=DT), TH.floor)
    np.testing.assert_array_equal(h.update(none, none, h=DT), TH.floor)


def test_after_lost_frames_the_hold_decays_with_the_time_that_passed():
    """A sample 3 cycles after the last (two frames lost) decays the held term by exp(-3 dt / tau),
    as three samples one cycle apart do: the hold counts time, not samples."""
    big, none = np.array([5.0, 5.0, 5.0]), np.zeros(3)
    late, steady = (_core.HeldThreshold(fill(_core.ThresholdConfig(), TH)) for _ in range(2))
    for h in (late, steady):
        h.update(none, big, h=DT)
    after_loss = late.update(none, none, h=3 * DT)
    for _ in range(3):
        every_cycle = steady.update(none, none, h=DT)
    np.testing.assert_allclose(after_loss, every_cycle, rtol=1e-12)
    peak = np.asarray(TH.accel_gain) * 5.0
    np.testing.assert_allclose(after_loss, np.asarray(TH.floor) + peak * np.exp(-3 * DT / np.asarray(TH.motion_hold_s)))


def test_the_core_holds_as_the_reference_every_cycle():
    """Random commanded motions, the task flag switching: the core's HeldThreshold and the test's
    reference agree to rounding."""
    rng = np.random.default_rng(4)
    core = _core.HeldThreshold(fill(_core.ThresholdConfig(), TH))
    ref = HeldThreshold(TH)
    for k in range(3000):
        xd, xdd = rng.normal(size=3) * (k % 97 < 40), rng.normal(size=3) * 10.0 * (k % 61 < 20)
        task = k % 500 < 400
        h = DT * (1 + k % 3) if k % 11 == 0 else DT  # now and then a sample after lost frames
        np.testing.assert_allclose(
            core.update(xd, xdd, task, h=h), ref.update(xd, xdd, task, h), rtol=1e-12, atol=1e-12
        )


def _episode(seed: int, episode: int, settings: tuple = ()):
    """The soak to ``episode``; that episode's row, its notes and (t, |F^|/eps_r per axis) per cycle."""
    soak = Soak(SoakSettings(seed=seed, settings=settings))
    soak.run_to(episode)
    ratio: list[list[float]] = []

    def record(_k, twin, cmd) -> None:
        assert soak.loop is not None
        det = soak.loop.controller.cycle.detection
        if det is not None and det.armed:
            ratio.append([twin.time, *(np.abs(cmd.F_hat) / det.eps_r)])

    soak.on_step = record
    row = soak.episode(episode)
    return row, list(soak.last_events.notes), np.array(ratio)


@pytest.mark.slow
def test_the_soaks_transient_false_detection_at_a_tasks_end_is_the_impedances_lag_and_the_hold_clears_it():
    """Episode 29 of the soak at seed 2 (contact-free): without the hold the transient path fires
    0.1 s after the task's end on M_z, as the commanded acceleration has ramped to zero while the
    platform still settles; with the hold nothing is detected and F^ stays below eps_r throughout."""
    hold = default_thresholds("fusion").motion_hold_s
    assert hold[2] > 0
    unheld = (("controller.detection.thresholds.motion_hold_s", [0.0, 0.0, 0.0]),)
    row0, _, ratio0 = _episode(2, 29, unheld)
    assert row0["obstacle"] is None and row0["false_detection"], row0
    assert ratio0[:, 1:].max() >= 1.0
    row, notes, ratio = _episode(2, 29)
    # the same motion: the same goal, from where the episode before settled (to a mm and a mrad)
    assert row["goal"] == row0["goal"]
    np.testing.assert_allclose(row["start"], row0["start"], atol=1e-3)
    assert row["obstacle"] is None and not row["detected"] and not row["false_detection"], (row, notes)
    assert ratio[:, 1:].max() < 1.0
