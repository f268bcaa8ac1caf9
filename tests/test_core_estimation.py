"""The core's state estimation against the Python implementations it replaces: the velocity filter,
the momentum observer, the momentum Kalman filter, the IMU fusion (with its fixed-capacity queues)
and the stiffness blend, driven with the inputs the controller gave them in twin runs of shipped
scenarios (default fusion estimator, kalman, momentum, lost frames with a delay, IMU samples
missing) and with synthetic IMU streams."""

from __future__ import annotations

import dataclasses
import math
from contextlib import contextmanager
from functools import cache

import numpy as np
import pytest

from parasafe import _core
from parasafe.control.core_config import estimator_gains
from parasafe.control.core_fill import fill_some as fill
from parasafe.control.estimators import FusionSettings, ImuFusion
from parasafe.control.estimators.steady_state import integrator_chain
from parasafe.control.filters import VELOCITY_CUTOFF_HZ
from parasafe.control.impedance import STIFFNESS_BLEND_S
from parasafe.control.io import ImuSample
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario
from reference.controller import reference_build
from reference.estimators import (
    ReferenceImuFusion,
    ReferenceMomentumKalman,
    ReferenceMomentumObserver,
    make_reference_estimator,
)
from reference.filters import VelocityEstimator
from reference.impedance import StiffnessSchedule

# Agreement of the estimates, N and Nm. Both sides do the same operations in the same order except
# the small matrix products (NumPy hands them to BLAS, Eigen unrolls them), which sum in another
# order: the states differ by a few ulps. The fusion's largest gain from the pose to the
# acceleration (phi's, 4.6e4 1/s^2) turns one ulp of the FK pose (2.8e-17 m at 0.2 m) into
# 1.3e-12 m/s^2, about 1e-11 N through M_x; 1e-9 N is a hundred such ulps and 1e-10 of the
# 10-50 N contact wrenches replayed here.
TOL_WRENCH = 1e-9
# Elementwise operations only (velocity filter, stiffness blend): equal up to the exp of the libm
# NumPy and C++ each use (1 ulp of alpha).
RTOL_ELEMENTWISE = 1e-14

# name -> (scenario, simulated seconds: through the first contact, its detection and the reaction, overrides)
CASES = {
    "fusion": ("clamping_chain1_0.4_fixed", 0.45, {}),
    "kalman": ("link2_collision_chain2_0.4", 0.4, {"controller.estimator.kind": "kalman"}),
    "momentum": ("link2_collision_chain2_0.4", 0.4, {"controller.estimator.kind": "momentum"}),
    "fusion_lost_frames": ("clamping_chain1_0.4_fixed", 0.45, {"twin.bus.drop_rate": 0.1, "twin.bus.delay_cycles": 2}),
}


@pytest.fixture(autouse=True)
def _python_cycle():
    """This module's runs use the Python reference cycle whose pieces it compares (tests/reference/controller.py)."""
    with reference_build():
        yield


@dataclasses.dataclass
class Recording:
    """What the controller's estimator, velocity filter and stiffness schedule were called with."""

    controller: object
    estimator: list[tuple]  # (ModelState, F_m, h, ImuSample | None, t, F_hat)
    velocity: list[tuple]  # (qa, h, value)
    stiffness: list[tuple]  # ("init", K, blend) | ("set", K_new, t) | ("at", t, K)


@contextmanager
def patched(cls, name, wrapper):
    original = getattr(cls, name)
    setattr(cls, name, wrapper(original))
    try:
        yield
    finally:
        setattr(cls, name, original)


@cache
def recorded(case: str) -> Recording:
    """A twin run of ``CASES[case]``, with every estimator, velocity and stiffness call recorded."""
    name, duration, overrides = CASES[case]
    sc = load_scenario(name)
    sc = sc.replace(overrides) if overrides else sc
    est: list[tuple] = []
    vel: list[tuple] = []
    stiff: list[tuple] = []

    def estimator_update(original):
        def update(self, st, F_m, dt=None, imu=None, t=None):
            out = original(self, st, F_m, dt, imu, t)
            est.append((st, np.array(F_m, float), dt, imu, t, out.copy()))
            return out

        return update

    def velocity_update(original):
        def update(self, q, dt=None):
            out = original(self, q, dt)
            vel.append((np.array(q, float), dt, out.copy()))
            return out

        return update

    def stiffness_init(original):
        def init(self, K, blend=STIFFNESS_BLEND_S):
            original(self, K, blend)
            stiff.append(("init", np.array(K, float), blend))

        return init

    def stiffness_set(original):
        def set_(self, K_new, t):
            original(self, K_new, t)
            stiff.append(("set", np.array(K_new, float), t))

        return set_

    def stiffness_at(original):
        def at(self, t):
            out = original(self, t)
            stiff.append(("at", t, out.copy()))
            return out

        return at

    with (
        patched(ReferenceImuFusion, "update", estimator_update),
        patched(ReferenceMomentumKalman, "update", estimator_update),
        patched(ReferenceMomentumObserver, "update", estimator_update),
        patched(VelocityEstimator, "update", velocity_update),
        patched(StiffnessSchedule, "__init__", stiffness_init),
        patched(StiffnessSchedule, "set", stiffness_set),
        patched(StiffnessSchedule, "at", stiffness_at),
    ):
        loop = build(sc, warn=False).loop()
        loop.run(duration)
    return Recording(loop.controller, est, vel, stiff)


# ----------------------------------------------------------------------------- building the core's
def python_estimator(rec: Recording):
    """A fresh Python (reference) estimator like the recorded controller's."""
    ctl = rec.controller
    s = ctl.settings
    return make_reference_estimator(dataclasses.replace(s.estimator, kind=ctl.estimator_kind), s.dt, ctl.robot, True)


def core_estimator(est, robot) -> _core.Estimator:
    """The core's Estimator with the settings and the Python-designed gains of ``est``, filled as the
    controller fills its config (``control.core_config.estimator_gains``)."""
    c = _core.ControllerConfig()
    estimator_gains(c, est)
    if c.estimator == _core.EstimatorKind.MOMENTUM:
        return _core.Estimator(c.momentum)
    if c.estimator == _core.EstimatorKind.KALMAN:
        return _core.Estimator(c.kalman, c.kalman_gains, robot.core)
    return _core.Estimator(c.fusion, c.fusion_gains, robot.core)


def core_imu(sample: ImuSample | None) -> _core.ImuSample | None:
    if sample is None:
        return None
    c = _core.ImuSample()
    c.t, c.seq, c.acc, c.gyro = float(sample.t), int(sample.seq), np.asarray(sample.acc), np.asarray(sample.gyro)
    return c


def replay(rec: Recording, imus=None, stamps=None):
    """The recorded estimator inputs through a fresh Python estimator and the core's, with the IMU
    samples ``imus`` and time stamps ``stamps`` in place of the recorded ones if given. Returns
    (F_hat Python, F_hat core, per-cycle queue lengths and lags (Python, core) for the fusion, the
    core estimator)."""
    py = python_estimator(rec)
    cc = core_estimator(py, rec.controller.robot)
    imus = [c[3] for c in rec.estimator] if imus is None else imus
    stamps = [c[4] for c in rec.estimator] if stamps is None else stamps
    F_py, F_cc, q_py, q_cc = [], [], [], []
    for (st, F_m, h, _, _, _), imu, t in zip(rec.estimator, imus, stamps, strict=True):
        F_py.append(py.update(st, F_m, h, imu, t).copy())
        F_cc.append(cc.update(st.core, F_m, h, core_imu(imu), t))
        if isinstance(py, ReferenceImuFusion):
            q_py.append((len(py._records), len(py._imu), py.lag_s))
            f = cc.fusion
            q_cc.append((f.records_waiting, f.imu_pending, f.lag_s))
    return np.array(F_py), np.array(F_cc), np.array(q_py), np.array(q_cc), cc


# ----------------------------------------------------------------------------- integrator chain
def test_the_designs_integrator_chain_is_the_cores_closed_form():
    """steady_state.integrator_chain (the gains' design) is the core's function, A_ij = h^(j-i)/(j-i)!;
    the fusion's nominal transition is built from it."""
    for h in (1e-3, 2e-3, 0.0137, 1.0):
        for n in (1, 2, 3, 4, 5):
            A = np.eye(n)
            for i in range(n):
                for j in range(i + 1, n):
                    A[i, j] = h ** (j - i) / math.factorial(j - i)
            assert np.array_equal(integrator_chain(h, n), A)
            assert np.array_equal(_core.integrator_chain(h, n), A)
    est = ImuFusion(FusionSettings(), 1e-3)
    assert np.array_equal(est.A[:3, :3], _core.integrator_chain(est.dt, 3))
    with pytest.raises(ValueError, match="order must be >= 1"):
        _core.integrator_chain(1e-3, 0)


# ----------------------------------------------------------------------------- velocity filter
def core_velocity(dt: float) -> _core.VelocityEstimator:
    return _core.VelocityEstimator(fill(_core.VelocityEstimatorConfig(), dt=dt, cutoff_hz=VELOCITY_CUTOFF_HZ))


def test_velocity_filter_matches_python_with_lost_frames():
    rec = recorded("fusion_lost_frames")
    dt = rec.controller.settings.dt
    hs = {round(h / dt) for _, h, _ in rec.velocity}
    assert {1, 2} <= hs  # lost frames: the step is 2 dt after one
    py, cc = VelocityEstimator(3, dt), core_velocity(dt)
    for q, h, recorded_value in rec.velocity:
        v_py, v_cc = py.update(q, h), cc.update(q, h)
        assert np.array_equal(v_py, recorded_value)
        np.testing.assert_allclose(v_cc, v_py, rtol=RTOL_ELEMENTWISE, atol=1e-15)
    np.testing.assert_allclose(cc.value, py.value, rtol=RTOL_ELEMENTWISE)


def test_velocity_filter_is_the_exact_discretisation_of_the_low_pass():
    """A constant velocity v from the first sample on: the backward difference is v, held between
    samples (zero-order hold), so at every sample the output is the continuous low-pass's step
    response v (1 - exp(-2 pi f_c (t_k - t_0))), also across irregular steps (lost frames)."""
    dt, v = 1e-3, np.array([0.3, -0.2, 1.5])
    rng = np.random.default_rng(3)
    steps = dt * rng.choice([1, 1, 1, 2, 3], size=200)
    t = np.concatenate([[0.0], np.cumsum(steps)])
    cc = core_velocity(dt)
    assert cc.alpha == pytest.approx(1.0 - math.exp(-2.0 * math.pi * VELOCITY_CUTOFF_HZ * dt), rel=1e-15)
    assert np.array_equal(cc.update(v * t[0], dt), np.zeros(3))  # the first sample gives zero
    for k in range(1, t.size):
        out = cc.update(v * t[k], t[k] - t[k - 1])
        exact = v * (1.0 - math.exp(-2.0 * math.pi * VELOCITY_CUTOFF_HZ * t[k]))
        np.testing.assert_allclose(out, exact, rtol=1e-12)
    cc.reset(np.zeros(3))  # differentiates against the given sample
    np.testing.assert_allclose(cc.update(v * dt, dt), v * cc.alpha, rtol=1e-15)
    cc.reset()
    assert np.array_equal(cc.update(v, dt), np.zeros(3))


# ----------------------------------------------------------------------------- the three estimators
@pytest.mark.parametrize("case", sorted(CASES))
def test_estimator_matches_python_on_a_twin_run(case):
    rec = recorded(case)
    kind = rec.controller.estimator_kind
    assert kind == {"kalman": "kalman", "momentum": "momentum"}.get(case, "fusion")
    assert rec.controller.events.detection_s is not None  # the replay covers a contact and its reaction
    F_py, F_cc, q_py, q_cc, cc = replay(rec)
    assert np.array_equal(F_py, np.array([c[5] for c in rec.estimator]))  # the replay is the run
    assert np.abs(F_py).max() > 10.0  # a contact wrench, not only noise
    assert np.abs(F_cc - F_py).max() < TOL_WRENCH
    assert cc.kind.name.lower() == kind and cc.uses_imu == (kind == "fusion")
    if kind == "fusion":
        assert np.array_equal(q_cc[:, :2], q_py[:, :2])  # records waiting and IMU samples pending
        np.testing.assert_allclose(q_cc[:, 2], q_py[:, 2], rtol=0, atol=1e-15)  # lag_s
        assert q_cc[:, 2].max() >= rec.controller.settings.dt  # late by the IMU's latency
        assert cc.fusion.imu_dropped == 0
    # reset: the same inputs again give the same estimates
    cc.reset()
    again = [cc.update(st.core, F_m, h, core_imu(imu), t) for st, F_m, h, imu, t, _ in rec.estimator]
    assert np.array_equal(np.array(again), F_cc)


def test_fusion_matches_python_with_imu_samples_missing_and_stale():
    """20 % of the IMU samples missing, a gap longer than max_wait_cycles, and a stretch where the
    bus repeats the last sample (same seq): the records wait for their samples, then are filtered
    without; Python and the core agree on every estimate, queue length and lag."""
    rec = recorded("fusion")
    wait = rec.controller.settings.estimator.fusion.max_wait_cycles
    dt = rec.controller.settings.dt
    rng = np.random.default_rng(5)
    imus = [c[3] for c in rec.estimator]
    imus = [None if rng.random() < 0.2 else s for s in imus]
    gap = range(150, 150 + 3 * wait)
    for k in gap:
        imus[k] = None
    for k in range(300, 320):
        imus[k] = imus[299]
    F_py, F_cc, q_py, q_cc, cc = replay(rec, imus=imus)
    assert np.abs(F_cc - F_py).max() < TOL_WRENCH
    assert np.array_equal(q_cc[:, :2], q_py[:, :2])
    np.testing.assert_allclose(q_cc[:, 2], q_py[:, 2], rtol=0, atol=1e-15)
    # in the gap each record waits max_wait_cycles and is then filtered without its sample
    np.testing.assert_allclose(q_cc[gap.stop - 1, 2], wait * dt, rtol=1e-9)
    assert q_cc[:, 0].max() == wait == cc.fusion.capacity - 1


def test_a_cycle_without_its_imu_sample_holds_the_estimate():
    """The IMU samples of the 20 cycles after the largest steps of the motor wrench removed (the
    reaction's torque steps): each such cycle has no measured acceleration, so F^ holds its last
    value (eq. 4 then gives the acceleration from the model), on both sides; it lags the estimate
    with every sample by at most 1.5 one-cycle changes of it (the hold, then the next sample's
    correction). Predicting the acceleration kinematically instead read M_x times the torque step:
    90 N of F^ in free space on a lost frame."""
    rec = recorded("fusion")
    F_m = np.array([c[1] for c in rec.estimator])
    F_full = np.array([c[5] for c in rec.estimator])
    steps = np.argsort(np.abs(np.diff(F_m, axis=0)).max(axis=1))[::-1][:20] + 1
    assert np.abs(np.diff(F_m, axis=0)).max() > 50.0  # the recording has torque steps to miss
    imus = [c[3] for c in rec.estimator]
    for k in steps:
        imus[k] = None
    F_py, F_cc, *_ = replay(rec, imus=imus)
    assert np.abs(F_cc - F_py).max() < TOL_WRENCH
    # from the fifth cycle on (before it the first records wait for their samples)
    held = np.all(F_cc[5:] == F_cc[4:-1], axis=1)
    assert held.sum() == len(steps) and not np.all(F_full[5:] == F_full[4:-1], axis=1).any()
    one_cycle = np.abs(np.diff(F_full, axis=0)).max()
    assert np.abs(F_cc - F_full).max() <= 1.5 * one_cycle, (np.abs(F_cc - F_full).max(), one_cycle)


def test_fusion_without_time_stamps_matches_python():
    """Without ``t`` (as the braking path calls it) the record's time is the last record's + h."""
    rec = recorded("fusion")
    F_py, F_cc, *_ = replay(rec, stamps=[None] * len(rec.estimator))
    assert np.abs(F_cc - F_py).max() < TOL_WRENCH


# ----------------------------------------------------------------------------- fusion's queues
def drive(rec: Recording, n: int, imu_of):
    """n cycles of the recorded model states (cyclically) through a Python and a core fusion, with
    the IMU sample ``imu_of(k, t_k)`` (or None) in cycle k; per cycle (records, IMU samples) of
    each and the core's F^."""
    py = python_estimator(rec)
    cc = core_estimator(py, rec.controller.robot).fusion
    dt = py.dt
    sizes_py, sizes_cc, F = [], [], []
    for k in range(n):
        st, F_m, _, _, _, _ = rec.estimator[k % len(rec.estimator)]
        t = k * dt
        imu = imu_of(k, t)
        py.update(st, F_m, dt, imu, t)
        F.append(cc.update(st.core, F_m, dt, core_imu(imu), t))
        sizes_py.append((len(py._records), len(py._imu)))
        sizes_cc.append((cc.records_waiting, cc.imu_pending))
        assert cc.capacity == py.settings.max_wait_cycles + 1
    return np.array(sizes_py), np.array(sizes_cc), np.array(F), cc


def imu_sample(k: int, t_sample: float) -> ImuSample:
    """The k-th sample of an IMU at rest on the horizontal bench, taken at t_sample."""
    return ImuSample(t_sample, k, np.array([0.01, -0.02, 9.81]), np.array([0.0, 0.0, 1e-3]))


def test_fusion_queues_stay_bounded_when_imu_samples_never_arrive():
    rec = recorded("fusion")
    wait = rec.controller.settings.estimator.fusion.max_wait_cycles
    sizes_py, sizes_cc, F, cc = drive(rec, 300, lambda k, t: None)
    assert np.array_equal(sizes_cc, sizes_py)
    assert sizes_cc[:, 0].max() == wait and sizes_cc[:, 1].max() == 0
    assert np.all(np.isfinite(F))
    assert cc.lag_s == pytest.approx(wait * rec.controller.settings.dt)  # filtered without, after waiting


def test_fusion_queues_stay_bounded_with_bursts_of_late_samples():
    """A bus that delivers the IMU in bursts: the latency jumps between 0 and max_wait_cycles + 3
    cycles from one cycle to the next (samples out of order, repeated, too late). The core agrees
    with Python on every queue length: at most max_wait_cycles + 1 entries, nothing dropped."""
    rec = recorded("fusion")
    wait = rec.controller.settings.estimator.fusion.max_wait_cycles
    dt = rec.controller.settings.dt
    rng = np.random.default_rng(11)
    latency = rng.integers(0, wait + 4, size=400)
    sizes_py, sizes_cc, F, cc = drive(rec, 400, lambda k, t: imu_sample(k - latency[k], t - latency[k] * dt))
    assert np.array_equal(sizes_cc, sizes_py)
    assert sizes_cc.max() <= wait + 1 and cc.imu_dropped == 0
    assert np.all(np.isfinite(F))


def test_fusion_imu_ring_drops_the_oldest_when_samples_run_ahead_of_the_encoders():
    """An IMU clock 20 cycles ahead of the encoders' for 200 cycles, then no samples: Python's queue
    grows with the offset, the core's ring stays at its capacity by dropping the oldest pending
    sample (and counts it); the newest it kept are paired once the encoder cycles reach their stamps."""
    rec = recorded("fusion")
    dt = rec.controller.settings.dt
    ahead, n = 20, 200
    sizes_py, sizes_cc, F, cc = drive(rec, n + 30, lambda k, t: imu_sample(k, t + ahead * dt) if k < n else None)
    assert sizes_py[:, 1].max() > cc.capacity  # what the core bounds
    assert sizes_cc[:, 1].max() == cc.capacity
    assert cc.imu_dropped == n - cc.capacity  # none could be paired before: all but the kept dropped
    # the kept samples are the newest (stamped (n - 1 + ahead - i) dt): still pending until the
    # encoders reach the first of them, all paired when they reach the last
    first = n - cc.capacity + ahead
    assert sizes_cc[first - 1, 1] == cc.capacity and sizes_cc[first + cc.capacity - 1, 1] == 0
    assert np.all(np.isfinite(F))


# ----------------------------------------------------------------------------- stiffness blend
def test_stiffness_schedule_matches_python():
    """The recorded schedule of a clamping run with a reaction (the softer stiffness blended in),
    then random changes, blends of zero and negative length, and times before a change."""
    events = recorded("fusion").stiffness
    assert [e[0] for e in events].count("set") >= 1
    kind, K0, blend = events[0]
    assert kind == "init"
    cc = _core.StiffnessSchedule(fill(_core.StiffnessScheduleConfig(), blend=blend), K0)
    for kind, a, b in events[1:]:
        if kind == "set":
            cc.set(a, b)
        else:
            np.testing.assert_allclose(cc.at(a), b, rtol=RTOL_ELEMENTWISE)
    rng = np.random.default_rng(2)
    for blend in (STIFFNESS_BLEND_S, 0.0, -1.0):
        K0 = rng.uniform(100, 3000, 3)
        py, cc = (
            StiffnessSchedule(K0, blend),
            _core.StiffnessSchedule(fill(_core.StiffnessScheduleConfig(), blend=blend), K0),
        )
        t = 0.0
        for _ in range(200):
            t += rng.uniform(0, 0.004)
            if rng.random() < 0.1:
                K_new = rng.uniform(100, 3000, 3)
                py.set(K_new, t)
                cc.set(K_new, t)
            probe = t + rng.uniform(-0.005, 0.02)
            np.testing.assert_allclose(cc.at(probe), py.at(probe), rtol=RTOL_ELEMENTWISE)
            assert np.array_equal(cc.target, py.target)
        cc.reset(K0)
        assert np.array_equal(cc.at(t), K0)


# ----------------------------------------------------------------------------- construction
def test_estimator_refuses_bad_configs(robot):
    with pytest.raises(ValueError, match="max_wait_cycles"):
        _core.ImuFusion(fill(_core.FusionConfig(), dt=1e-3, max_wait_cycles=0), _core.FusionGains(), robot.core)
    with pytest.raises(ValueError, match="gain dt"):
        _core.Estimator(fill(_core.MomentumConfig(), gain=np.full(3, 2000.0), dt=1e-3))
    with pytest.raises(ValueError, match="cutoff_hz"):
        _core.VelocityEstimator(fill(_core.VelocityEstimatorConfig(), dt=1e-3, cutoff_hz=0.0))
    e = _core.Estimator(fill(_core.MomentumConfig(), gain=np.full(3, 20.0), dt=1e-3))
    assert e.kind == _core.EstimatorKind.MOMENTUM and not e.uses_imu and e.fusion is None and e.lag_s == 0.0
