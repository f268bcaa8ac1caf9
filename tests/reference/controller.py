"""The controller's cycle as Python ran it before the compiled cycle (src/core/controller.cpp)
replaced it: the independent slow reference the equivalence tests of the core's pieces hook into
(tests/test_core_detection.py, test_core_estimation.py, test_core_planner.py). ``reference_build``
makes ``experiments.build`` construct this controller instead of the package's."""

from __future__ import annotations

import dataclasses
import logging
import math
import time
from contextlib import contextmanager
from dataclasses import dataclass, field

import numpy as np

from parasafe import _core
from parasafe.contact.classify import Classifier
from parasafe.control.impedance import impedance_force, zero_g_force
from parasafe.control.io import Command, Measurement
from parasafe.control.modes import Mode
from parasafe.control.planner import PlannerEvents
from parasafe.control.settings import ControllerSettings, default_thresholds, positive3, resolve_kind
from parasafe.control.supervisor import MeasurementCheck
from parasafe.control.trajectory import PlannedTrajectory, hold
from parasafe.errors import ParasafeError, SingularityError
from parasafe.model.robot import ModelState, Robot
from reference.detection import Detection, Detector
from reference.estimators import ReferenceEstimator, make_reference_estimator
from reference.filters import VelocityEstimator
from reference.planner import ReactivePlanner
from reference.supervisor import Supervisor

log = logging.getLogger("parasafe.control")

from parasafe.control.core_config import RELEASE_DONE_N, RELEASE_FILTER_S  # noqa: E402


@dataclass
class CycleState:
    """What the last cycle computed (for logging and the supervisor)."""

    model: ModelState | None = None
    F_hat: np.ndarray = field(default_factory=lambda: np.zeros(3))
    x_d: np.ndarray = field(default_factory=lambda: np.zeros(3))
    detection: Detection | None = None
    duration_s: float = 0.0


class Controller:
    """Cartesian impedance control with an estimator of the external wrench, contact detection and
    the reactive motion planner. ``step(measurement) -> command`` is one 1 kHz cycle: a
    ``control.io.Measurement`` (s, rad, Nm) in, a ``control.io.Command`` (motor torques in Nm, the
    mode, the pose in m, m, rad, the estimated wrench in N, N, Nm) out. docs/controller_api.md
    shows it in a robot loop of one's own."""

    def __init__(
        self,
        robot: Robot,
        task: PlannedTrajectory,
        settings: ControllerSettings = ControllerSettings(),
        classifier: Classifier | None = None,
    ):
        """A controller of ``robot`` (its model: kinematics, dynamics) that follows ``task`` (the
        desired pose over time, m, m, rad, from ``control.trajectory``), configured by ``settings``
        (SI units). ``classifier`` tells collision from clamping and names the chain (Algorithm 1);
        None: the reaction settings' fallback. Raises ``InputError`` for bad settings."""
        self.robot = robot
        self.settings = settings
        self.K = positive3("stiffness", settings.stiffness)
        self.D_xi = positive3("damping_ratio", settings.damping_ratio)
        self.classifier = classifier
        self.supervisor = Supervisor(robot, settings.supervisor, settings.dt)
        self.warnings: list[str] = []  # one-line warnings of the run (metrics.json "warnings")
        self.previous_events: list[PlannerEvents] = []  # the planner's events before each reset()
        self._start(task)

    def _start(self, task: PlannedTrajectory) -> None:
        """Everything a run starts from: the velocity filter, the estimator and detector, the
        planner on ``task``, the pose guess (the next sample's passive encoders seed the forward
        kinematics), the supervisor's trip and the cycle's state."""
        s = self.settings
        self.velocity = VelocityEstimator(3, s.dt)
        # "auto" is resolved here, by the declared sensors (EstimatorSettings.platform_imu): a first
        # frame that happens to lack an IMU sample must not pick the estimator for the whole run
        self.estimator: ReferenceEstimator
        self.detector: Detector
        self._start_estimation(has_imu=s.estimator.platform_imu)
        self.planner = ReactivePlanner(
            self.robot,
            task,
            self.K,
            s.reaction,
            self.classifier,
            s.supervisor.margins(),
            s.detection.quasi_static.lever_m,
            s.detection.quasi_static.max_distance_m,
            s.detection.quasi_static.rest_torque_Nm,
        )
        self.supervisor.reset()
        self.cycle = CycleState(x_d=task.at(task.start_time)[0])
        self._x_guess: np.ndarray | None = None
        self._t_last: float | None = None  # time stamp of the last new sample
        self._brake_squeeze: int | None = None  # while braking: the chain whose elbow is being released
        self._release_F = np.zeros(3)  # while braking: the filtered wrench the brake adds to release it
        self._no_model_logged = False  # a safe state without a model is logged once
        self._noise_warned = False
        self._model_fresh = False  # the last cycle's model came from that cycle's sample

    def reset(self, task: PlannedTrajectory | None = None) -> str | None:
        """Back to ``task`` mode after a trip (or at any time), only from rest: the robot's model of
        the last cycle, updated from that cycle's sample, moving slower than ``rest_speed`` on every
        axis. Re-initialises the velocity filter, the estimator and detector, the planner (on
        ``task``, by default holding the pose the robot rests at from the last sample's time), the
        pose guess and the supervisor; the planner's events so far go to ``previous_events``.
        Returns None once reset, else the one-line reason it refuses (nothing changed); both are
        logged."""
        st, s = self.cycle.model, self.settings
        if st is None or not self._model_fresh:
            why = "reset refused: no model of the robot from the last sample (forward kinematics or the sensors failed)"
        elif np.any(np.abs(st.xd) >= s.reaction.rest_speed):
            speed = ", ".join(f"{v:.3g}" for v in st.xd)
            rest = s.reaction.rest_speed
            why = f"reset refused: the robot is moving (xd = [{speed}] m/s, m/s, rad/s; rest below {rest:g})"
        else:
            why = None
        if why is not None:
            log.warning("%s", why)
            return why
        t = self._t_last if self._t_last is not None else 0.0
        was = self.mode
        self.previous_events.append(self.planner.events)
        assert st is not None  # checked above
        self._start(task if task is not None else hold(st.x, t))
        log.warning("t=%.3f s: reset from %s at rest: back to task", t, was)
        return None

    def _start_estimation(self, has_imu: bool) -> tuple[ReferenceEstimator, Detector]:
        """The estimator (``control.estimators.resolve_kind``: "auto" by ``has_imu``) and the detector
        with the thresholds it was tuned for, unless the settings name others."""
        s = self.settings
        self.estimator_kind = resolve_kind(s.estimator.kind, has_imu)
        self.estimator = estimator = make_reference_estimator(s.estimator, s.dt, self.robot, has_imu)
        detection = s.detection
        if detection.thresholds is None:
            detection = dataclasses.replace(detection, thresholds=default_thresholds(self.estimator_kind))
        self.detector = detector = Detector(detection, s.dt)
        return estimator, detector

    def _estimation(self, meas: Measurement) -> tuple[ReferenceEstimator, Detector]:
        """The estimator and the detector (made at construction)."""
        return self.estimator, self.detector

    @property
    def events(self) -> PlannerEvents:
        """What the planner saw and did so far (detection, classification, reaction, with times in s)."""
        return self.planner.events

    @property
    def mode(self) -> Mode:
        """The supervisor's safe state once it has tripped, else Algorithm 1's mode."""
        return self.supervisor.safe_state or self.planner.mode

    def step(self, meas: Measurement) -> Command:
        """One cycle. Never raises for bad data: a fault puts the robot into a safe state."""
        t_start = time.perf_counter()
        estimator, detector = self._estimation(meas)
        sup = self.supervisor
        check = sup.check_measurement(meas, imu_required=estimator.uses_imu)
        if check is MeasurementCheck.STALE and sup.last_command is not None:
            return sup.last_command  # bridge a lost frame with the last command
        st: ModelState | None = None
        h = self.settings.dt
        if check is MeasurementCheck.NEW and not sup.tripped:
            # time since the last new sample: 1 ms, or more after lost frames (bridged above);
            # differentiating and integrating over 1 ms would double the velocity after a lost frame
            h = self._elapsed(meas.t)
            qd_a = self.velocity.update(meas.qa, h)
            try:
                if self._x_guess is None:  # first cycle: seed from the measured passive joints
                    q_guess = np.stack([meas.qa, meas.qp, np.zeros(3)], 1).reshape(-1)
                    st = self.robot.update(meas.qa, qd_a, q_guess=q_guess)
                else:  # measurement checked by the supervisor above
                    st = self.robot.update_unchecked(meas.qa, qd_a, self._x_guess)
            except SingularityError as exc:
                sup.trip("singularity", meas.t, str(exc))
            except ParasafeError as exc:
                sup.trip("fk_failed", meas.t, str(exc))
            if st is not None:
                self._x_guess = st.x
                sup.check_state(st, meas.t)
        if sup.tripped or st is None:  # st is None only once tripped: a stale sample returned above
            # Every safe state acts on the robot as it moves now: each new sample that passed the
            # checks updates the velocity, the model and the estimate (never the trip cycle's).
            release = None
            if check is MeasurementCheck.NEW:
                if sup.safe_state == Mode.SAFE_BRAKE:
                    st, release = self._braking(meas, st)
                else:
                    st = self._tracking(meas, st)[0]
            tau = sup.safe_torque(st, self.velocity.value, release)
            x = st.x if st is not None else np.full(3, np.nan)
            return self._finish(Command(tau, self.mode, x, self.cycle.x_d, self.cycle.F_hat, sup.reason), st, t_start)
        F_m_measured = _core.solve3(st.J_xqa.T, np.asarray(meas.tau, float))  # J_xqa^-T tau
        F_hat = estimator.update(st, F_m_measured, h, getattr(meas, "imu", None), meas.t)
        _, xd_d, xdd_d = self.planner.desired(meas.t)
        det = detector.update(meas.t, F_hat, st, xd_d, xdd_d, task=self.planner.mode == Mode.TASK, h=h)
        if detector.noise.warning is not None and not self._noise_warned:
            self._noise_warned = True  # once: the noise is above the calibrated level, the thresholds rise
            log.warning("%s", detector.noise.warning)
            self.warnings.append(detector.noise.warning)
        out = self.planner.step(meas.t, F_hat, det, st)
        if out.zero_g:
            F_m = zero_g_force(st, out.settle_s)
        else:
            F_m = impedance_force(st, out.K, self.D_xi, out.x_d, out.xd_d, out.xdd_d)
        tau = st.J_xqa.T @ F_m
        tau = sup.check_torque(tau, st, meas.t, self.velocity.value)
        self.cycle.F_hat, self.cycle.x_d, self.cycle.detection = F_hat, out.x_d, det
        return self._finish(Command(tau, self.mode, st.x, out.x_d, F_hat, sup.reason), st, t_start)

    def _braking(self, meas: Measurement, st: ModelState | None) -> tuple[ModelState | None, np.ndarray | None]:
        """While braking (safe_brake) on valid measurements: the velocity and the model follow the
        robot (the brake damps the measured velocity, not the one at the trip), and the squeeze path
        keeps watching; a loaded elbow returns the estimated contact wrench, which the brake adds so
        that the robot yields to the squeeze (never a trapped hand, control.supervisor)."""
        st, det, h = self._tracking(meas, st)
        if st is None or det is None:
            return None, None
        F_hat = self.cycle.F_hat
        # the chain loaded, until its elbow torque is back below the squeeze's onset level; a release
        # only once the brake has slowed the robot (where the estimate is free of dynamic model error)
        slow = bool(np.all(np.abs(st.xd) < self.settings.reaction.rest_speed))
        if det.quasi_static and slow:
            self._brake_squeeze = det.chain
        elif self._brake_squeeze is not None and det.squeeze is not None and det.squeeze.free[self._brake_squeeze - 1]:
            self._brake_squeeze = None
        # The wrench the brake adds goes through a first-order low-pass (RELEASE_FILTER_S): fed back
        # raw, a fast estimator's noise and latency (the IMU fusion: 1-2 ms) drive the yielding robot
        # and it never comes to rest (measured: 0.1 rad/s left 1 s after the release). Once the elbow
        # reads free the added wrench decays with the same time constant instead of vanishing: the
        # last newtons of a squeeze are below what the estimate resolves, and stopping the yield at
        # once left 0.6 N squeezed, held by the drives' friction.
        target = F_hat if self._brake_squeeze is not None else np.zeros(3)
        self._release_F += (1.0 - math.exp(-h / RELEASE_FILTER_S)) * (target - self._release_F)
        if self._brake_squeeze is None and np.max(np.abs(self._release_F)) < RELEASE_DONE_N:
            self._release_F = np.zeros(3)
            return st, None
        return st, self._release_F.copy()

    def _tracking(self, meas: Measurement, st: ModelState | None) -> tuple[ModelState | None, Detection | None, float]:
        """In a safe state, on a new sample that passed the checks: the velocity, the model and the
        estimate follow the robot (``st``: this cycle's model when the trip came in this cycle, None
        in the cycles after). (None, None) when the model cannot be updated: the safe state then damps
        the measured motor velocities alone (control.supervisor), logged once. Also returns the time
        since the previous sample (s)."""
        estimator, detector = self._estimation(meas)
        h = self.settings.dt
        if st is None:  # the cycles after the trip
            h = self._elapsed(meas.t)
            qd_a = self.velocity.update(meas.qa, h)
            if self._x_guess is not None:
                try:
                    st = self.robot.update_unchecked(meas.qa, qd_a, self._x_guess)
                except ParasafeError as exc:
                    if not self._no_model_logged:
                        log.warning("t=%.3f s, %s without a model (%s): joint-space damping", meas.t, self.mode, exc)
                        self._no_model_logged = True
            if st is None:
                return None, None, h
            self._x_guess = st.x
        F_m_measured = _core.solve3(st.J_xqa.T, np.asarray(meas.tau, float))
        F_hat = estimator.update(st, F_m_measured, h, getattr(meas, "imu", None), meas.t)
        zero = np.zeros(3)
        det = detector.update(meas.t, F_hat, st, zero, zero, True, False, h)  # a safe state learns no noise
        self.cycle.F_hat, self.cycle.detection = F_hat, det
        return st, det, h

    def _elapsed(self, t: float) -> float:
        """s since the previous new sample, from the time stamps; the nominal cycle for the
        first sample, and within [dt, (max_stale_cycles + 1) dt] (the supervisor trips beyond)."""
        dt = self.settings.dt
        last, self._t_last = self._t_last, float(t)
        if last is None:
            return dt
        n_max = self.settings.supervisor.max_stale_cycles + 1
        return float(min(max(t - last, dt), n_max * dt))

    def _finish(self, cmd: Command, st: ModelState | None, t_start: float) -> Command:
        self._model_fresh = st is not None
        self.cycle.model = st if st is not None else self.cycle.model
        self.cycle.duration_s = time.perf_counter() - t_start
        self.supervisor.check_overrun(self.cycle.duration_s, cmd)
        return cmd


@contextmanager
def reference_build():
    """Within: ``experiments.build`` makes this module's Controller (the Python cycle)."""
    import parasafe.experiments.build as build_module

    original = build_module.Controller
    build_module.Controller = Controller  # type: ignore[misc, assignment]
    try:
        yield
    finally:
        build_module.Controller = original  # type: ignore[misc]
