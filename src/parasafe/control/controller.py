"""One 1 kHz control cycle: sensors -> model -> estimator -> detection -> Algorithm 1 -> impedance law -> torques.

The cycle is compiled (``parasafe._core.Controller``, src/core/controller.cpp; docs/core.md): this
class builds it from the settings (``control.core_config``), hands it each measurement and reads
back what it computed. No MuJoCo here: the same compiled cycle runs on the robot's real-time
computer (the bridge's control process drives it without Python); the twin is one backend that
calls ``step``.
"""

from __future__ import annotations

import dataclasses
import logging
import math

import numpy as np

from .. import _core
from ..contact.classify import Classifier
from ..errors import InputError
from ..model.robot import ModelState, Robot
from .core_config import compiled_events, compiled_warnings, controller_config
from .estimators import Estimator, make_estimator
from .io import Command, ImuSample, Measurement, command_from_core, core_measurement
from .modes import MODE_LIST, Mode
from .planner import PlannerEvents
from .reactions import needs_chain
from .settings import (
    ControllerSettings,
    DetectionSettings,
    QuasiStaticSettings,
    ThresholdSettings,
    default_thresholds,
    positive3,
    resolve_kind,
)
from .supervisor import SAFE_STATE, Fault, core_trip_message
from .trajectory import PlannedTrajectory, hold

log = logging.getLogger("parasafe.control")

__all__ = ["Controller", "ControllerSettings", "CycleState"]  # ControllerSettings: declared in control.settings


class CycleState:
    """What the last cycle computed (for logging and the supervisor): the latest model, the
    estimate, the desired pose, the detection and the cycle's compute time."""

    def __init__(self, core: _core.Controller):
        self._core = core
        self._model: ModelState | None = None
        self._model_cycle = -1

    @property
    def model(self) -> ModelState | None:
        if self._model_cycle != self._core.cycles:  # built once per cycle, on demand
            st = self._core.model
            self._model = None if st is None else ModelState.of(st)
            self._model_cycle = self._core.cycles
        return self._model

    @property
    def F_hat(self) -> np.ndarray:
        return np.array(self._core.F_hat)

    @property
    def x_d(self) -> np.ndarray:
        return np.array(self._core.x_d)

    @property
    def detection(self) -> _core.Detection | None:
        return self._core.detection

    @property
    def duration_s(self) -> float:
        return float(self._core.duration_s)

    @property
    def max_cpu_s(self) -> float:
        """s, the largest CPU time of a cycle since the start: its computation without preemption."""
        return float(self._core.max_cpu_s)

    @property
    def cpu_overruns(self) -> int:
        """Cycles whose CPU time exceeded the cycle budget (the supervisor's ``overruns`` count the
        wall-clock ones, preemption included)."""
        return int(self._core.cpu_overruns)

    @property
    def max_duration_s(self) -> float:
        """s, the largest compute time of a cycle since the start (or the last reset)."""
        return float(self._core.max_duration_s)


class SupervisorState:
    """The compiled supervisor's trip as Python reads it: ``reason`` (a ``Fault``), ``safe_state``,
    ``trip_s``, ``message``, ``overruns``; ``trip`` injects one."""

    def __init__(self, controller: Controller):
        self._ctl = controller
        self.s = controller.settings.supervisor
        self._message: str | None = None  # a trip the Python side made (what the core cannot type)

    @property
    def _core(self) -> _core.Supervisor:
        return self._ctl.core.supervisor

    @property
    def tripped(self) -> bool:
        return bool(self._core.tripped)

    @property
    def reason(self) -> Fault | None:
        return Fault[self._core.fault.name] if self._core.tripped else None

    @property
    def safe_state(self) -> Mode | None:
        return SAFE_STATE[self.reason] if self.reason is not None else None

    @property
    def trip_s(self) -> float | None:
        t = self._core.trip_record.t
        return None if not self.tripped or math.isnan(t) else float(t)

    @property
    def message(self) -> str:
        if not self.tripped:
            return ""
        return self._message if self._message is not None else core_trip_message(self._core.trip_record)

    @property
    def overruns(self) -> int:
        return int(self._core.overruns)

    def trip(self, reason: Fault | str, t: float, message: str = "") -> Fault:
        """Trip with ``reason`` at ``t`` (s) unless tripped already (the first trip latches)."""
        if not self.tripped:
            self._core.trip(_core.Fault[Fault(reason).name], float(t))
            self._message = message
            self._ctl._log_trip()
        reason_now = self.reason
        assert reason_now is not None
        return reason_now


class PlannerState:
    """The compiled planner as Python reads it: the task, the trajectory being followed, Algorithm
    1's mode and the events."""

    def __init__(self, controller: Controller, task: PlannedTrajectory):
        self._ctl = controller
        self.task = task

    @property
    def mode(self) -> Mode:
        return MODE_LIST[int(self._ctl.core.planner.mode)]

    @property
    def events(self) -> PlannerEvents:
        return compiled_events(self._ctl.core, self._ctl.classifier)

    @property
    def trajectory(self) -> PlannedTrajectory:
        return PlannedTrajectory.from_core(self._ctl.core.planner.trajectory)

    def desired(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(x_d, xd_d, xdd_d) of the trajectory being followed at t (before this cycle's decision)."""
        return self._ctl.core.planner.desired(t)


class SqueezeState:
    """The compiled quasi-static path: its settings and the threshold it reads now (Nm)."""

    def __init__(self, settings: QuasiStaticSettings, core: _core.Controller):
        self.settings = settings
        self._core = core

    def threshold(self) -> float:
        return float(self._core.detector.squeeze_threshold)


@dataclasses.dataclass(frozen=True)
class DetectorState:
    """The detection's settings as the compiled detector runs them (the thresholds resolved for the
    estimator) and its quasi-static path."""

    settings: DetectionSettings
    thresholds: ThresholdSettings
    squeeze: SqueezeState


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
        if needs_chain(settings.reaction.strategy) and classifier is None:
            raise InputError(
                f"strategy {settings.reaction.strategy!r} needs a classifier (an FNN model or the scenario oracle) "
                "for the chain"
            )
        # "auto" is resolved here, by the declared sensors (EstimatorSettings.platform_imu): a first
        # frame that happens to lack an IMU sample must not pick the estimator for the whole run
        has_imu = settings.estimator.platform_imu
        self.estimator_kind = resolve_kind(settings.estimator.kind, has_imu)
        # the estimator's design (its gains, from the settings); the compiled cycle runs it
        self.estimator: Estimator = make_estimator(settings.estimator, settings.dt, robot, has_imu)
        thresholds = settings.detection.thresholds or default_thresholds(self.estimator_kind)
        config = controller_config(settings, robot, self.K, self.D_xi, self.estimator)
        core_classifier = None if classifier is None else classifier.core  # type: ignore[attr-defined]
        self.core = _core.Controller(robot.core, task.core, config, core_classifier)
        self.detector = DetectorState(
            dataclasses.replace(settings.detection, thresholds=thresholds),
            thresholds,
            SqueezeState(settings.detection.quasi_static, self.core),
        )
        self.supervisor = SupervisorState(self)
        self.cycle = CycleState(self.core)
        self.warnings: list[str] = []  # one-line warnings of the run (metrics.json "warnings")
        self.previous_events: list[PlannerEvents] = []  # the planner's events before each reset()
        self._start(task)

    def _start(self, task: PlannedTrajectory) -> None:
        self.planner = PlannerState(self, task)
        self.supervisor._message = None
        self._trip_logged = self._no_model_logged = self._noise_logged = False
        self._t_last: float | None = None

    def reset(self, task: PlannedTrajectory | None = None) -> str | None:
        """Back to ``task`` mode after a trip (or at any time), only from rest: the robot's model of
        the last cycle, updated from that cycle's sample, moving slower than ``rest_speed`` on every
        axis. Re-initialises the velocity filter, the estimator and detector, the planner (on
        ``task``, by default holding the pose the robot rests at from the last sample's time), the
        pose guess and the supervisor; the planner's events so far go to ``previous_events``.
        Returns None once reset, else the one-line reason it refuses (nothing changed); both are
        logged."""
        st, s = self.cycle.model, self.settings
        if st is None or not self.core.model_fresh:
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
        assert st is not None  # checked above
        t = self._t_last if self._t_last is not None else 0.0
        was = self.mode
        self.previous_events.append(self.events)
        task = task if task is not None else hold(st.x, t)
        self.core.restart(task.core)
        self._start(task)
        log.warning("t=%.3f s: reset from %s at rest: back to task", t, was)
        return None

    @property
    def events(self) -> PlannerEvents:
        """What the planner saw and did so far (detection, classification, reaction, with times in s)."""
        return self.planner.events

    @property
    def mode(self) -> Mode:
        """The supervisor's safe state once it has tripped, else Algorithm 1's mode."""
        return MODE_LIST[int(self.core.mode)]

    def step(self, meas: Measurement) -> Command:
        """One cycle. Never raises for bad data: a fault puts the robot into a safe state."""
        typed = _exactly_typed(meas)
        rejected = None if typed else _malformed(meas, self.estimator.uses_imu)
        if rejected is None:
            # an IMU sample the estimator does not use is not looked at (malformed or not)
            with_imu = typed or self.estimator.uses_imu or _imu_typed(meas)
            cmd = self.core.step(core_measurement(meas if typed else _as_arrays(meas, with_imu), with_imu=with_imu))
            if math.isfinite(float(meas.t)):
                self._t_last = float(meas.t)
        else:
            fault, t, message = rejected
            was_tripped = self.supervisor.tripped
            cmd = self.core.reject(t, _core.Fault[fault.name])
            if not was_tripped:
                self.supervisor._message = message
        self.report()
        return command_from_core(cmd)

    def report(self) -> None:
        """Log, once each, what the compiled cycle did that the log states: the trip, the noise
        warning (also kept in ``warnings``), a safe state without a model. ``step`` calls it; call it
        after driving ``core`` directly (the bridge's real-time loop does)."""
        core = self.core
        if core.supervisor.tripped and not self._trip_logged:
            self._log_trip()
        if core.noise_warned and not self._noise_logged:
            self._noise_logged = True  # once: the noise is above the calibrated level, the thresholds rise
            for w in compiled_warnings(core, self.settings):
                log.warning("%s", w)
                self.warnings.append(w)
        if core.no_model and not self._no_model_logged:
            self._no_model_logged = True
            log.warning("t=%.3f s, %s without a model: joint-space damping", self._t_last or 0.0, self.mode)

    def _log_trip(self) -> None:
        sup = self.supervisor
        if self._trip_logged or not sup.tripped:
            return
        self._trip_logged = True
        t = sup.trip_s if sup.trip_s is not None else float("nan")
        log.warning("supervisor trip at t=%.3f s: %s -> %s. %s", t, sup.reason, sup.safe_state, sup.message)


# The checks run every cycle: the exact types the twin and the bridge hand over pass at once.

_FLOAT64 = np.dtype(np.float64)


def _f3(x: object) -> bool:
    return type(x) is np.ndarray and x.dtype is _FLOAT64 and x.shape == (3,)


def _exactly_typed(m: Measurement) -> bool:
    """A Python int counter, a float time stamp and float64 (3,) arrays, and an IMU sample, if any,
    likewise: what ``_malformed`` would pass, told in a fraction of its time."""
    if not (type(m.seq) is int and type(m.t) is float and _f3(m.qa) and _f3(m.qp) and _f3(m.tau)):
        return False
    imu = getattr(m, "imu", None)
    if imu is None:
        return True
    return type(imu) is ImuSample and (type(imu.seq) is int and type(imu.t) is float and _f3(imu.acc) and _f3(imu.gyro))


def _as_arrays(m: Measurement, with_imu: bool) -> Measurement:
    """A measurement the full check typed, with its numbers as the float64 arrays the core takes."""
    f = lambda x: np.asarray(x, dtype=float)  # noqa: E731
    imu = getattr(m, "imu", None) if with_imu else None
    if imu is not None:
        imu = ImuSample(float(imu.t), int(imu.seq), f(imu.acc), f(imu.gyro))
    return Measurement(float(m.t), int(m.seq), f(m.qa), f(m.qp), f(m.tau), imu)


def _is_real(x: object) -> bool:
    """A real scalar (Python or NumPy number, not bool)."""
    if type(x) is float or type(x) is int:
        return True
    return not isinstance(x, bool | np.bool_) and isinstance(x, int | float | np.integer | np.floating)


def _is_integer(x: object) -> bool:
    if type(x) is int:
        return True
    return not isinstance(x, bool | np.bool_) and isinstance(x, int | np.integer)


def _shaped(*arrays: object) -> bool:
    for x in arrays:
        if type(x) is not np.ndarray:
            try:
                x = np.asarray(x)
            except (TypeError, ValueError):
                return False
        if x.shape != (3,) or x.dtype.kind not in "iuf":
            return False
    return True


def _malformed(m: Measurement, imu_required: bool) -> tuple[Fault, float, str] | None:
    """What the compiled cycle cannot even type, as the trip it is (fault, t, message): a counter or a
    time stamp that is no number, arrays that are no numbers of shape (3,), and (where the estimator
    uses it) an IMU sample without a time stamp or with acc, gyro of another shape. None: typed."""
    t = float(m.t) if _is_real(m.t) else float("nan")
    if not _is_integer(m.seq):
        return Fault.MEASUREMENT_RANGE, t, f"sequence number must be an integer, got {m.seq!r}"
    if not _is_real(m.t):
        return Fault.MEASUREMENT_RANGE, t, f"time stamp must be a number, got {m.t!r}"
    if not _shaped(m.qa, m.qp, m.tau):
        return Fault.MEASUREMENT_RANGE, t, "measurement arrays must be numbers of shape (3,)"
    if imu_required and not _imu_typed(m):
        return Fault.IMU_INVALID, t, "IMU sample must have a time stamp and acc, gyro of shape (3,)"
    return None


def _imu_typed(m: Measurement) -> bool:
    """No IMU sample, or one with a time stamp, a counter and acc, gyro of shape (3,)."""
    imu = getattr(m, "imu", None)
    if imu is None:
        return True
    ok = _is_real(getattr(imu, "t", None)) and _is_integer(getattr(imu, "seq", None))
    return ok and _shaped(getattr(imu, "acc", None), getattr(imu, "gyro", None))
