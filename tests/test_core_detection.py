"""The compiled detection and supervision (parasafe._core: Detector, QuasiStaticPath, Supervisor,
BrakeRelease, SampleClock) against the Python implementations they port (control.detection,
control.squeeze, control.supervisor, Controller._braking and _elapsed).

Equivalence: shipped scenarios run on the twin with the Python controller; every call of its
detector, supervisor checks, safe torques, release filter and sample clock is repeated on the
compiled pieces with the same inputs, and the verdicts (transient, gross, quasi-static, chain,
consistency, free, check results, trips and their times) must be identical in every cycle, the
values equal within TOL. Then each supervisor check on a crafted measurement or state: the same
fault, safe state, time and message text (core_trip_message) as the Python supervisor's; and the
safe torques finite and within the motor limit for any input."""

from __future__ import annotations

import dataclasses
import types
from collections import Counter

import numpy as np
import pytest

import parasafe
from parasafe import _core
from parasafe.control import core_config
from parasafe.control.core_config import clock_config, release_config, supervisor_config
from parasafe.control.core_fill import fill, writable
from parasafe.control.detection import DetectionSettings, ThresholdSettings
from parasafe.control.io import Command, ImuSample, Measurement, core_measurement
from parasafe.control.modes import MODE_LIST, Mode
from parasafe.control.settings import ControllerSettings
from parasafe.control.squeeze import QuasiStaticSettings
from parasafe.control.supervisor import (
    RELEASE_MAX,
    SAFE_STATE,
    Fault,
    MeasurementCheck,
    SupervisorSettings,
    core_trip_message,
)
from parasafe.experiments.build import build
from parasafe.experiments.scenario import load_scenario
from reference.controller import Controller, reference_build
from reference.detection import eps_g as reference_eps_g
from reference.detection import eps_r as reference_eps_r
from reference.detection import exceeds
from reference.squeeze import QuasiStaticPath
from reference.supervisor import Supervisor

# Nm, N, rad: the compiled pieces do the Python's operations in the same order, so they agree to a
# few ulps. What can differ: exp() of the low-pass gains (NumPy's vectorised exp against the C
# library's, 1 ulp) and the order of the three products in J_xqa^T g (BLAS against Eigen); both
# are ~1e-16 relative on values of at most ~100 (Nm, N).
TOL = 1e-12


# ----------------------------------------------------------------------------------- configs


@pytest.fixture(autouse=True)
def _python_cycle():
    """This module's runs use the Python reference cycle whose pieces it compares (tests/reference/controller.py)."""
    with reference_build():
        yield


def detection_config(settings: DetectionSettings, armed: bool = False) -> _core.DetectionConfig:
    """The controller's detector config of ``settings``; thresholds None: ThresholdSettings()'s, as
    the reference detector takes them (the paper's fixed ones). ``armed``: from its first cycle, for
    tests that give a fresh detector one cycle of a contact (the start's rule: test_noise_floor.py)."""
    if settings.thresholds is None:
        settings = dataclasses.replace(settings, thresholds=ThresholdSettings())
    c = core_config.detection_config(settings, kind="momentum")  # kind: only for thresholds None
    if armed:
        c.thresholds.arm_after_s = 0.0
    return c


def core_command(cmd: Command) -> _core.Command:
    c = _core.Command()
    c.tau, c.x, c.x_d, c.F_hat = (np.asarray(a, float) for a in (cmd.tau, cmd.x, cmd.x_d, cmd.F_hat))
    c.mode = _core.Mode(MODE_LIST.index(cmd.mode))
    c.fault = _core.Fault.NONE if cmd.fault is None else _core.Fault[Fault(cmd.fault).name]
    return c


def core_fault(reason: Fault | str | None) -> _core.Fault:
    return _core.Fault.NONE if reason is None else _core.Fault[Fault(reason).name]


def same_trip(py: Supervisor, core: _core.Supervisor) -> None:
    """The same latched fault, safe state and time."""
    assert core.fault == core_fault(py.reason)
    if py.reason is not None:
        assert core.safe_state == _core.Mode(MODE_LIST.index(SAFE_STATE[py.reason]))
        assert core.trip_record.t == py.trip_s or (np.isnan(core.trip_record.t) and np.isnan(py.trip_s))


def same_squeeze(sq, cs: _core.SqueezeReading) -> dict[str, float]:
    """The same verdicts (loaded, chain, consistent, free, above the floor at rest) in a Python and a
    core SqueezeReading; the largest differences of its values."""
    assert (sq.loaded, sq.chain or 0) == (cs.loaded, cs.chain)
    assert np.array_equal(sq.consistent, cs.consistent) and np.array_equal(sq.free, cs.free)
    assert np.array_equal(sq.above_floor, cs.above_floor) and np.array_equal(sq.rest_near, cs.rest_near)
    return {
        "opening torque (Nm)": close(sq.opening_torque, cs.opening_torque),
        "residual (Nm)": close(sq.residual, cs.residual),
        "closed since onset (rad)": close(sq.closed_since_onset, cs.closed_since_onset),
        "squeeze (N)": close(sq.squeeze_N, cs.squeeze_N),
    }


def close(a, b) -> float:
    """Largest |a - b| where both are finite; the non-finite entries must be equal."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    fa, fb = np.isfinite(a), np.isfinite(b)
    assert np.array_equal(fa, fb) and np.array_equal(a[~fa], b[~fb]), (a, b)
    return float(np.max(np.abs(a[fa] - b[fb]), initial=0.0))


# ------------------------------------------------------------------- lock-step on the twin
class Mirror:
    """The compiled pieces beside a Python controller: each hooked call of the controller's detector,
    supervisor, release filter and sample clock is repeated on them with the same inputs and
    compared there. ``worst`` holds the largest value difference per quantity, ``count`` the cycles
    of each verdict."""

    def __init__(self, ctl: Controller):
        s = ctl.settings
        self.ctl = ctl
        self.sup = _core.Supervisor(ctl.robot.core, supervisor_config(s.supervisor))
        self.clock = _core.SampleClock(clock_config(s))
        self.release = _core.BrakeRelease(release_config(s))
        self.detector: _core.Detector | None = None
        self.detection: _core.Detection | None = None
        self.h = s.dt
        self.worst: Counter[str] = Counter()
        self.count: Counter[str] = Counter()
        self._hook_supervisor(ctl.supervisor)
        self._hook_controller(ctl)
        if ctl.detector is not None:
            self._hook_detector(ctl.detector)

    def _worse(self, name: str, err: float) -> None:
        self.worst[name] = max(self.worst[name], err)

    def _hook_controller(self, ctl: Controller) -> None:
        start, elapsed, braking = ctl._start_estimation, ctl._elapsed, ctl._braking

        def start_estimation(has_imu):
            estimator, detector = start(has_imu)
            self._hook_detector(detector)
            return estimator, detector

        def elapsed_hook(t):
            h = elapsed(t)
            assert self.clock.elapsed(t) == h
            self.h = h
            self.count["samples after a loss"] += h > ctl.settings.dt * 1.5
            return h

        def braking_hook(meas, st):
            st_out, release = braking(meas, st)
            if st_out is not None:  # the release filter ran
                assert self.detection is not None
                h = ctl.settings.dt if st is not None else self.h
                c = self.release.update(ctl.cycle.F_hat, self.detection, st_out.xd, h)
                assert (c is None) == (release is None) and self.release.chain == (ctl._brake_squeeze or 0)
                if release is not None:
                    self._worse("release wrench (N, Nm)", close(c, release))
                    self.count["braking, releasing"] += 1
                self.count["braking cycles"] += 1
            return st_out, release

        ctl._start_estimation, ctl._elapsed, ctl._braking = start_estimation, elapsed_hook, braking_hook

    def _hook_detector(self, detector) -> None:
        self.detector = _core.Detector(detection_config(detector.settings), self.ctl.settings.dt)
        update = detector.update

        def update_hook(t, F_hat, st, xd_d, xdd_d, suspected=False, task=True, h=None):
            det = update(t, F_hat, st, xd_d, xdd_d, suspected, task, h)
            c = self.detector.update(F_hat, st.core, xd_d, xdd_d, suspected, task, h=h)
            self.detection = c
            assert (det.transient, det.gross, det.quasi_static, det.chain or 0) == (
                c.transient,
                c.gross,
                c.quasi_static,
                c.chain,
            ), t
            self._worse("eps_r (N, Nm)", close(det.eps_r, c.eps_r))  # with the online noise's raise
            self._worse("noise raise (N, Nm)", close(detector.noise.raise_, self.detector.noise_raise))
            assert self.detector.noise_warned == (detector.noise.warning is not None), t
            self._worse("eps_g (N, Nm)", close(det.eps_g, c.eps_g))
            for name, err in same_squeeze(det.squeeze, c.squeeze).items():
                self._worse(name, err)
            sq = det.squeeze
            self.count["detections"] += 1
            for flag in ("transient", "gross", "quasi_static"):
                self.count[flag] += bool(getattr(det, flag))
            self.count["consistent chain-cycles"] += int(np.sum(sq.consistent))
            self.count["not free chain-cycles"] += int(np.sum(~sq.free))
            return det

        detector.update = update_hook

    def _hook_supervisor(self, sup: Supervisor) -> None:
        check_measurement, check_state, check_torque = sup.check_measurement, sup.check_state, sup.check_torque
        safe_torque, check_overrun = sup.safe_torque, sup.check_overrun
        core = self.sup

        def measurement_hook(m, imu_required=False):
            r = check_measurement(m, imu_required)
            assert core.check_measurement(core_measurement(m), imu_required) == _core.MeasurementCheck[r.name]
            same_trip(sup, core)
            self.count["measurements"] += 1
            self.count["stale measurements"] += r is MeasurementCheck.STALE
            self.count["IMU checked"] += imu_required
            return r

        def state_hook(st, t):
            r = check_state(st, t)
            assert core.check_state(st.core, t) == core_fault(r)
            same_trip(sup, core)
            return r

        def torque_hook(tau, st, t, qd_a):
            r = check_torque(tau, st, t, qd_a)
            self._worse("checked torque (Nm)", close(core.check_torque(tau, st.core, t, qd_a), r))
            same_trip(sup, core)
            return r

        def safe_torque_hook(st, qd_a, release=None):
            r = safe_torque(st, qd_a, release)
            c = core.safe_torque(None if st is None else st.core, qd_a, release)
            self._worse("safe torque (Nm)", close(c, r))
            self.count[f"{sup.safe_state} torques"] += 1
            return r

        def overrun_hook(duration_s, cmd):
            check_overrun(duration_s, cmd)
            core.check_overrun(duration_s, core_command(cmd))
            assert core.overruns == sup.overruns
            same_trip(sup, core)

        sup.check_measurement, sup.check_state, sup.check_torque = measurement_hook, state_hook, torque_hook
        sup.safe_torque, sup.check_overrun = safe_torque_hook, overrun_hook


SCENARIOS = {
    # name: (s run, None: the scenario's duration; the fault the run ends with; its safe state; s of an
    # injected workspace_limit trip, None: none)
    "clamping_chain1_0.05": (2.5, None, None, None),  # detected at 1.61 s, then the elbow opening
    # the wrong chain's zero-g drifted into the workspace limit at 0.69 s; since the release yields to
    # the squeeze where no elbow opening fits, it does not: the same trip is injected, braking after
    "clamping_chain2_0.4": (None, "workspace_limit", "safe_brake", 0.69),
    "link2_collision_chain1_0.4": (None, None, None, None),
    "free_motion_0.42": (None, None, None, None),
}


def _lock_step(
    name: str, duration: float | None = None, trip_at: float | None = None, changes: dict | None = None
) -> Mirror:
    """Runs scenario ``name`` (with ``changes``) for ``duration`` s (default: the scenario's) with the
    compiled pieces mirroring the controller; ``trip_at`` (s): both supervisors trip (workspace_limit)
    then, as a fault the run itself does not reach."""
    sc = load_scenario(name).replace(changes or {})
    setup = build(sc, warn=False)
    ctl = setup.controller
    mirror = Mirror(ctl)
    loop = setup.loop()
    for _ in range(int(round((duration or sc.duration) / setup.twin.control_dt))):
        if trip_at is not None and ctl.supervisor.reason is None and setup.twin.time >= trip_at:
            ctl.supervisor.trip("workspace_limit", setup.twin.time, "injected")
            mirror.sup.trip(_core.Fault.WORKSPACE_LIMIT, setup.twin.time)
        loop.step()
    same_trip(ctl.supervisor, mirror.sup)
    print(f"\n{name}: {dict(mirror.count)}\n  worst: {dict(mirror.worst)}")
    assert mirror.count["detections"] > 0.5 * mirror.count["measurements"]
    assert max(mirror.worst.values()) <= TOL, mirror.worst
    return mirror


@pytest.mark.slow
@pytest.mark.parametrize("name", list(SCENARIOS))
def test_the_compiled_detection_and_supervision_decide_as_the_python_ones_every_cycle(name):
    duration, fault, state, trip_at = SCENARIOS[name]
    mirror = _lock_step(name, duration, trip_at)
    ctl, core = mirror.ctl, mirror.sup
    assert ctl.supervisor.reason == fault and ctl.mode == (state or ctl.planner.mode)
    if fault is not None:
        if trip_at is None:  # an injected trip's message is the test's, not the supervisor's
            assert core_trip_message(core.trip_record) == ctl.supervisor.message
        assert mirror.count["braking cycles"] > 0


@pytest.mark.slow
def test_lost_frames_are_bridged_and_timed_as_in_python():
    """A free motion on a bus that loses 5 % of the frames: the same stale verdicts and the same time
    since the last sample (more than one cycle after a loss) in every cycle."""
    mirror = _lock_step("free_motion_0.42", 0.8, changes={"twin.bus.drop_rate": 0.05})
    assert mirror.count["stale measurements"] > 10 and mirror.count["samples after a loss"] > 10
    assert mirror.ctl.supervisor.reason is None


@pytest.mark.slow
def test_the_compiled_online_noise_floor_rises_and_warns_as_the_python_one():
    """A free motion at 10x sensor noise, no reaction: the online noise raises the floor (the same
    raise every cycle, Mirror) and warns once, in the same cycle on both."""
    changes = {"twin.sensors.noise_scale": 10.0, "controller.reaction.strategy": "none"}
    mirror = _lock_step("free_motion_0.42", 1.0, changes=changes)
    det = mirror.ctl.detector
    assert det.noise.warning is not None and mirror.detector.noise_warned
    assert np.all(mirror.detector.noise_raise > 0.0)


@pytest.mark.slow
def test_the_compiled_release_filter_yields_to_a_squeeze_as_the_python_one():
    """The held hand squeezed at rest in chain 1's elbow, no reaction, then a trip to safe_brake
    (tests/test_squeeze.py, braking never holds a squeeze): the brake yields while the elbow is
    loaded and the release wrench decays after it; the compiled filter gives the same wrench."""
    task_end = 2.43  # s, the scenario's task ends
    mirror = _lock_step(
        "clamping_chain1_0.05",
        duration=task_end + 1.5,
        trip_at=task_end + 0.3,
        changes={"controller.reaction.strategy": "none"},
    )
    assert mirror.count["braking, releasing"] > 100
    assert mirror.count["braking cycles"] > mirror.count["braking, releasing"]  # and the brake took over


# --------------------------------------------------------------- each check on crafted inputs
def _meas(robot, x, seq, t=None, tau=(0.0, 0.0, 0.0), imu=None) -> Measurement:
    q = robot.inverse_kinematics(x)
    t = seq * 1e-3 if t is None else t
    return Measurement(t, seq, q[0::3].copy(), q[1::3].copy(), np.array(tau, float), imu)


def _imu(t, acc=(0.0, 0.0, 9.81)) -> ImuSample:
    return ImuSample(t, 0, np.array(acc, float), np.zeros(3))


def _measure(py, core, m, imu_required=False):
    r = py.check_measurement(m, imu_required)
    assert core.check_measurement(core_measurement(m), imu_required) == _core.MeasurementCheck[r.name]
    same_trip(py, core)
    return r


def _warm(robot, py, core, n=3, imu_required=False):
    for k in range(1, n + 1):
        imu = _imu(k * 1e-3) if imu_required else None
        assert _measure(py, core, _meas(robot, np.zeros(3), k, imu=imu), imu_required) is MeasurementCheck.NEW
    return n


def _state(robot, x):
    q = robot.inverse_kinematics(x)
    return robot.update(q[0::3], np.zeros(3), q_guess=q)


def _check_state(robot, py, core, x, t=0.5):
    st = _state(robot, x)
    r = py.check_state(st, t)
    assert core.check_state(st.core, t) == core_fault(r)
    fault, _ = core.state_violation(st.core)
    assert fault == core_fault(None if py.state_violation(st) is None else py.state_violation(st)[0])


def _nonfinite(field, value):
    def act(robot, py, core):
        k = _warm(robot, py, core)
        m = _meas(robot, np.zeros(3), k + 1)
        setattr(m, field, np.array(value) if field != "t" else value)
        _measure(py, core, m)

    return act


def _range(field, value):
    def act(robot, py, core):
        k = _warm(robot, py, core)
        m = _meas(robot, np.zeros(3), k + 1)
        setattr(m, field, np.array(value))
        _measure(py, core, m)

    return act


def _encoder_jump(robot, py, core):
    k = _warm(robot, py, core)
    m = _meas(robot, np.zeros(3), k + 1)
    m.qa = m.qa + np.array([0.0, 0.08, 0.0])
    _measure(py, core, m)


def _stale(robot, py, core):
    k = _warm(robot, py, core)
    stale = _meas(robot, np.zeros(3), k, t=(k + 1) * 1e-3)
    for _ in range(SupervisorSettings().max_stale_cycles):  # lost frames: bridged
        assert _measure(py, core, stale) is MeasurementCheck.STALE and not core.tripped
    _measure(py, core, stale)


def _imu_case(imu_of_t):
    def act(robot, py, core):
        k = _warm(robot, py, core, imu_required=True)
        t = (k + 1) * 1e-3
        _measure(py, core, _meas(robot, np.zeros(3), k + 1, imu=imu_of_t(t)), imu_required=True)

    return act


def _imu_missing(robot, py, core):
    """Measurements without an IMU sample: bridged while the newest sample is at most imu_max_age_s
    old, then imu_missing (the same cycle on both)."""
    k = _warm(robot, py, core, imu_required=True)
    newest, max_age = k * 1e-3, SupervisorSettings().imu_max_age_s
    for seq in range(k + 1, k + 30):
        t = seq * 1e-3
        r = _measure(py, core, _meas(robot, np.zeros(3), seq, imu=None), imu_required=True)
        assert (r is MeasurementCheck.FAULT) == (t - newest > max_age), t
        if r is MeasurementCheck.FAULT:
            return
    raise AssertionError("a missing IMU never tripped")


def _model_failure(qa_x0):
    """A model update that fails: the Python controller trips with the model's error as its message
    (Controller.step), the compiled supervisor from the failed state (check_model)."""

    def act(robot, py, core):
        qa, x0 = qa_x0(robot)
        try:
            robot.update_unchecked(qa, np.zeros(3), x0)
        except parasafe.SingularityError as exc:
            py.trip("singularity", 0.5, str(exc))
        except parasafe.ParasafeError as exc:
            py.trip("fk_failed", 0.5, str(exc))
        assert core.check_model(robot.core.model_update(qa, np.zeros(3), x0), 0.5)
        assert not core.check_model(_state(robot, np.zeros(3)).core, 0.6)  # a good model trips nothing

    return act


def _type2_singular(robot):
    """qa of the type-II singular pose at x = y = 0 (its measure's minimum over phi near 49 deg)."""
    from scipy.optimize import minimize_scalar

    measure = lambda phi: robot.type2_measure(robot.inverse_kinematics([0.0, 0.0, phi]), [0.0, 0.0, phi])  # noqa: E731
    phi = minimize_scalar(measure, bounds=np.deg2rad([48.8, 49.3]), method="bounded", options={"xatol": 1e-14}).x
    x = np.array([0.0, 0.0, phi])
    return robot.inverse_kinematics(x)[0::3], x


def _type1_pose(robot):
    """On the way from home towards base joint 1, the first pose where leg 1 is nearly stretched."""
    d = robot.base_joints()[0] / np.linalg.norm(robot.base_joints()[0])
    for r in np.linspace(0.0, 0.6, 601):
        x = np.array([*(r * d), 0.0])
        if robot.type1_measure(robot.inverse_kinematics(x)).min() < 0.15:
            return x
    raise AssertionError("no nearly stretched leg on the way")


def _state_case(x_of_robot):
    return lambda robot, py, core: _check_state(robot, py, core, x_of_robot(robot))


def _torque(tau):
    def act(robot, py, core):
        st = _state(robot, np.zeros(3))
        qd = np.array([0.1, -0.2, 0.3])
        r = py.check_torque(np.array(tau, float), st, 0.5, qd)
        assert close(core.check_torque(np.array(tau, float), st.core, 0.5, qd), r) <= TOL

    return act


def _overrun(robot, py, core):
    cmd = Command(np.zeros(3), Mode.TASK, np.zeros(3), np.zeros(3), np.zeros(3))
    for duration in (0.5e-3, 2e-3):
        py.check_overrun(duration, cmd)
        core.check_overrun(duration, core_command(cmd))
        assert core.overruns == py.overruns and core.last_command is not None


def _home_distance(robot):
    return robot.chain_distance(_state(robot, np.zeros(3)))


PHI_TYPE2 = np.deg2rad(48.5)  # rad: at x = y = 0 the type-II measure is below 0.05 here (singular at 49 deg)

# (fault, the supervisor's settings, the robot: None the bench, else its active limits in deg, the action)
CASES = [
    ("measurement_nonfinite", {}, None, _nonfinite("qa", [np.nan, 0.4, 0.4])),
    ("measurement_nonfinite", {}, None, _nonfinite("qp", [2.1, np.inf, 2.1])),
    ("measurement_nonfinite", {}, None, _nonfinite("tau", [0.0, -np.inf, 0.0])),
    ("measurement_nonfinite", {}, None, _nonfinite("t", float("nan"))),
    ("measurement_range", {}, None, _range("qa", [4.0, 0.4, 0.4])),
    ("measurement_range", {}, None, _range("tau", [0.0, 90.0, 0.0])),
    ("encoder_jump", {}, None, _encoder_jump),
    ("stale_measurement", {}, None, _stale),
    ("imu_missing", {}, None, _imu_missing),
    ("imu_nonfinite", {}, None, _imu_case(lambda t: _imu(t, (0.0, np.nan, 9.81)))),
    ("imu_stale", {}, None, _imu_case(lambda t: _imu(t - 0.02))),
    ("fk_failed", {}, None, _model_failure(lambda r: (np.array([2.6, -2.6, 2.6]), np.zeros(3)))),
    ("singularity", {}, None, _model_failure(_type2_singular)),
    ("singularity_type1", {"workspace_xy": 10.0}, None, _state_case(_type1_pose)),
    (
        "singularity_type2",
        {"workspace_phi": np.pi},
        None,
        _state_case(lambda r: np.array([0.0, 0.0, np.deg2rad(48.5)])),
    ),
    ("joint_limit", {}, (-30.0, 27.0), _state_case(lambda r: np.zeros(3))),
    ("workspace_limit", {}, None, _state_case(lambda r: np.array([0.26, 0.0, 0.0]))),
    ("workspace_limit", {}, None, _state_case(lambda r: np.array([0.0, 0.0, np.deg2rad(41.0)]))),
    ("self_collision", {"chain_distance_min": "home + 1 cm"}, None, _state_case(lambda r: np.zeros(3))),
    ("torque_nonfinite", {}, None, _torque([0.0, np.nan, 1.0])),
    ("torque_limit", {}, None, _torque([0.0, 51.0, -3.0])),
    ("overrun", {"overrun": "trip", "cycle_budget_s": 1e-3}, None, _overrun),
]


def _pair(robot, settings):
    return Supervisor(robot, settings), _core.Supervisor(robot.core, supervisor_config(settings))


@pytest.mark.parametrize("fault, settings, limits, act", CASES, ids=[f"{c[0]}-{i}" for i, c in enumerate(CASES)])
def test_each_check_trips_as_the_python_one_with_the_same_message(robot, fault, settings, limits, act):
    if limits is not None:
        robot = parasafe.Robot(robot.params.with_changes(active_limits=np.deg2rad(limits)))
    if settings.get("chain_distance_min") == "home + 1 cm":
        settings = {"chain_distance_min": _home_distance(robot) + 0.01}
    py, core = _pair(robot, SupervisorSettings(**settings))
    act(robot, py, core)
    assert py.reason == fault
    same_trip(py, core)
    assert core_trip_message(core.trip_record) == py.message
    # latched: a later fault changes nothing
    py.check_torque(np.full(3, np.nan), _state(robot, np.zeros(3)), 9.0, np.zeros(3))
    core.check_torque(np.full(3, np.nan), _state(robot, np.zeros(3)).core, 9.0, np.zeros(3))
    assert py.reason == fault
    same_trip(py, core)
    assert core_trip_message(core.trip_record) == py.message
    # reset: nothing tripped, nothing counted
    py.reset()
    core.reset()
    assert not core.tripped and core.fault == _core.Fault.NONE and core.overruns == 0 and core.stale == 0
    assert core.last_command is None


def test_every_fault_a_typed_measurement_can_carry_is_tripped_by_a_case():
    """Every fault but imu_invalid (a malformed IMU sample: not a typed core measurement) is reached
    by a crafted case above; each has the safe state of SAFE_STATE."""
    reached = {_core.Fault[Fault(f).name] for f, *_ in CASES}
    assert reached == set(_core.Fault) - {_core.Fault.NONE, _core.Fault.IMU_INVALID}
    for f in Fault:
        assert _core.safe_state_of(_core.Fault[f.name]) == _core.Mode(MODE_LIST.index(SAFE_STATE[f]))
    assert _core.safe_state_of(_core.Fault.NONE) == _core.Mode.TASK


def test_a_good_measurement_state_and_torque_trip_nothing(robot):
    py, core = _pair(robot, SupervisorSettings())
    k = _warm(robot, py, core, n=5, imu_required=True)
    _check_state(robot, py, core, np.array([0.1, -0.05, 0.2]), t=k * 1e-3)
    tau = np.array([1.0, -2.0, 49.9])
    assert np.array_equal(core.check_torque(tau, _state(robot, np.zeros(3)).core, 0.1, np.zeros(3)), tau)
    assert not core.tripped and py.reason is None


# ----------------------------------------------------------------------------- safe torques
def test_safe_torques_are_the_python_ones_finite_and_within_the_motor_limit_for_any_input(robot):
    """Each safe state (and none) on random poses, joint velocities up to 1000 rad/s and release
    wrenches up to 1000 N, with NaN and inf mixed in, a missing model and one with NaN gravity."""
    rng = np.random.default_rng(0)
    lim = robot.params.torque_limit
    nan_gravity = parasafe.Robot(robot.params.with_changes(gravity=np.full(3, np.nan)))
    faults = {
        None: None,
        "safe_zero_g": "torque_limit",
        "safe_brake": "workspace_limit",
        "safe_torque_off": "encoder_jump",
    }
    bad = np.array([np.nan, np.inf, -np.inf])
    seen = Counter()
    for state, fault in faults.items():
        py, core = _pair(robot, SupervisorSettings())
        if fault is not None:
            py.trip(fault, 0.0)
            core.trip(_core.Fault[Fault(fault).name], 0.0)
        for _ in range(150):
            x = rng.uniform([-0.15, -0.15, -0.5], [0.15, 0.15, 0.5])
            st = _state(nan_gravity if rng.random() < 0.15 else robot, x) if rng.random() > 0.1 else None
            qd = rng.normal(size=3) * 10.0 ** rng.uniform(-2, 3)
            release = None if rng.random() < 0.3 else rng.normal(size=3) * 10.0 ** rng.uniform(-1, 3)
            if rng.random() < 0.2:
                qd[rng.integers(3)] = rng.choice(bad)
            if release is not None and rng.random() < 0.2:
                release[rng.integers(3)] = rng.choice(bad)
            r = py.safe_torque(st, qd, release)
            c = core.safe_torque(None if st is None else st.core, qd, release)
            assert np.all(np.isfinite(c)) and np.all(np.abs(c) <= lim)
            assert close(c, r) <= TOL
            seen[state, bool(np.all(np.abs(c) < lim)), release is not None] += 1
    assert all(seen["safe_brake", within, released] > 0 for within in (True, False) for released in (True, False))


def test_the_brake_adds_the_clipped_release_wrench_with_the_release_damping(robot):
    """safe_brake with a release: J_xqa^T (g_x + clip(F, +-RELEASE_MAX)) - release_damping qd_a."""
    py, core = _pair(robot, SupervisorSettings())
    core.trip(_core.Fault.WORKSPACE_LIMIT, 0.0)
    st = _state(robot, np.array([0.05, 0.02, 0.1]))
    qd, F = np.array([0.2, -0.1, 0.05]), np.array([30.0, -5.0, -3.0])
    expected = st.J_xqa.T @ (st.g + np.clip(F, -RELEASE_MAX, RELEASE_MAX)) - SupervisorSettings().release_damping * qd
    np.testing.assert_allclose(core.safe_torque(st.core, qd, F), expected, rtol=0, atol=1e-12)
    braking = st.J_xqa.T @ st.g - SupervisorSettings().brake_damping * qd
    np.testing.assert_allclose(core.safe_torque(st.core, qd, None), braking, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------------------- detection
def test_the_config_fields_are_the_settings_fields():
    """fill() asserts that every writable field of each config is a settings field by the same name."""
    assert writable(_core.DetectionConfig()) == {f.name for f in dataclasses.fields(DetectionSettings)}
    c = detection_config(DetectionSettings())
    assert c.quasi_static.elbow_torque_Nm == QuasiStaticSettings().elbow_torque_Nm
    assert np.array_equal(c.thresholds.floor, ThresholdSettings().floor)  # nested configs are filled in place
    assert supervisor_config(SupervisorSettings(overrun="trip")).overrun == "trip"
    with pytest.raises(ValueError):
        _core.SupervisorConfig().overrun = "panic"


def test_thresholds_are_the_reference_ones():
    """eps_r, eps_g and exceeds on random commanded motions with gains, and the test's boundary
    (|F_j| = eps_j is a detection, Algorithm 1's >=)."""
    rng = np.random.default_rng(1)
    th = ThresholdSettings(
        floor=(3.0, 4.0, 0.4), accel_gain=(0.5, 0.4, 0.05), velocity_gain=(2.0, 3.0, 0.2), eps_g_min=(30.0, 30.0, 3.0)
    )
    c = fill(_core.ThresholdConfig(), th)
    for _ in range(300):
        xd, xdd = rng.normal(size=3) * 0.5, rng.normal(size=3) * 10.0
        e_r = reference_eps_r(th, xd, xdd)
        e_g = reference_eps_g(th, e_r)
        assert np.array_equal(_core.eps_r(c, xd, xdd), e_r) and np.array_equal(_core.eps_g(c, e_r), e_g)
        F = rng.normal(size=3) * e_r
        assert _core.exceeds(F, e_r) == exceeds(F, e_r)
    eps = np.array([10.0, 10.0, 1.0])
    assert _core.exceeds(np.array([0.0, -10.0, 0.0]), eps) and not _core.exceeds(np.array([9.99, -9.99, 0.99]), eps)
    nan = np.array([np.nan, 0.0, 0.0])  # NaN propagates into eps_g as in np.maximum
    assert np.isnan(_core.eps_g(c, nan)[0]) and np.isnan(reference_eps_g(th, nan)[0])


@pytest.mark.parametrize(
    "changes, with_accel",
    [
        ({}, True),
        ({}, False),
        ({"time_constant_s": 0.0, "accel_hold_s": 0.0, "dwell_s": 0.0}, True),
        ({"enabled": False}, True),
    ],
)
def test_the_squeeze_path_is_the_python_one_through_a_squeeze_and_its_release(robot, changes, with_accel):
    """A 30 N squeeze of each chain's elbow that grows, holds and fades, with noise and a commanded
    acceleration pulse: the same verdicts every cycle (dwell, hysteresis, onset, free), the values
    within TOL. Without xdd_d the held acceleration is left as it is."""
    from test_chain import elbow_squeeze

    rng = np.random.default_rng(2)
    settings = dataclasses.replace(QuasiStaticSettings(), **changes)
    x = np.array([0.02, -0.01, 0.05])
    st = _state(robot, x)
    q = robot.inverse_kinematics(x)
    seen = Counter()
    for chain in (1, 2, 3):
        W = elbow_squeeze(robot, q, x, chain, 30.0, 0.07)
        py, core = QuasiStaticPath(settings), _core.QuasiStaticPath(fill(_core.QuasiStaticConfig(), settings))
        for k in range(600):
            scale = min(k / 150, 1.0) if k < 300 else max(1.0 - (k - 300) / 150, 0.0)
            F = scale * W + rng.normal(size=3) * [0.3, 0.3, 0.03]
            xdd = np.array([8.0, -4.0, 2.0]) if 100 <= k < 130 else np.zeros(3)
            h = 3e-3 if k % 37 == 0 else 1e-3  # now and then a sample after two lost frames
            r = py.update(F, st, xdd, h) if with_accel else py.update(F, st, h=h)
            c = core.update(F, st.core, xdd, h=h) if with_accel else core.update(F, st.core, h=h)
            assert max(same_squeeze(r, c).values()) <= TOL, (chain, k)
            assert core.threshold() == py.threshold()
            seen["loaded"] += r.loaded
            seen["not free"] += int(np.sum(~r.free))
            seen["above floor"] += int(np.sum(r.above_floor))
        core.reset()  # as new
        assert core.threshold() == settings.elbow_torque_Nm
        fresh = QuasiStaticPath(settings).update(W, st)
        assert max(same_squeeze(fresh, core.update(W, st.core, h=1e-3)).values()) == 0.0
    assert (seen["loaded"] > 300 and seen["not free"] > 300 and seen["above floor"] > 300) == settings.enabled, seen


def test_the_sample_clock_is_the_controllers():
    """The time since the previous sample: dt first, then t - t_last within [dt, (max_stale_cycles + 1) dt]."""
    settings = ControllerSettings()
    py = types.SimpleNamespace(settings=settings, _t_last=None)
    core = _core.SampleClock(clock_config(settings))
    for t in (0.0, 0.001, 0.002, 0.005, 0.0052, 0.02, 0.019, 0.021):
        assert core.elapsed(t) == Controller._elapsed(py, t)
    core.reset()
    assert core.elapsed(5.0) == settings.dt
