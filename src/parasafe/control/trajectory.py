"""Jerk-limited platform trajectories: the preplanned task motion and the
smooth reaction trajectory of Algorithm 1, line 21.

The paper (Sec. III-E, footnote 5) specifies the reaction trajectory as
"jerk-limited ... consisting of trapezoidal acceleration profiles". Such
profiles are exactly what Ruckig computes (time-optimal, third order), so every
trajectory here is a Ruckig trajectory computed once and then sampled.

Platform coordinates are ``x = [x (m), y (m), phi (rad)]``. A
:class:`PlannedTrajectory` is sampled with absolute time by the 1 kHz control
loop: ``p, v, a = traj.at(t)``. Before its start it holds the initial state,
after its end the final state (at rest at ``target``).

Three constructors:

- :func:`plan_point_to_point` -- the preplanned task: rest to rest along the
  straight line in (x, y, phi), peak translational speed = ``speed``.
- :func:`plan_reaction` -- from the current (desired) state, which may be
  moving, to rest at the reaction target; per-axis limits, synchronized.
- :func:`hold` -- ``x_d = x``, ``xd_d = 0``, ``xdd_d = 0`` (zero-g, Algorithm 1
  line 3).

No MuJoCo here: this runs on the robot's real-time computer.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import ruckig
from numpy.typing import ArrayLike

from .. import _core
from ..errors import InputError
from .settings import REACTION_LIMITS_DEFAULT, TASK_LIMITS_DEFAULT, MotionLimits

__all__ = [
    "MotionLimits",
    "PlannedTrajectory",
    "Segments",
    "REACTION_LIMITS_DEFAULT",
    "TASK_LIMITS_DEFAULT",
    "hold",
    "plan_point_to_point",
    "plan_reaction",
]

_OK = (ruckig.Result.Working, ruckig.Result.Finished)


# --------------------------------------------------------------------------- validation


def _positive(name: str, value: float) -> float:
    """``value`` as a finite float > 0, else InputError naming ``name`` (also for a caller that
    passes something else than a number)."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r}: must be a finite number > 0") from None
    if not (math.isfinite(v) and v > 0.0):
        raise InputError(f"{name} = {value!r}: must be a finite number > 0")
    return v


def _finite(name: str, value: float) -> float:
    """``value`` as a finite float, else InputError naming ``name``."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r}: must be a finite number") from None
    if not math.isfinite(v):
        raise InputError(f"{name} = {value!r}: must be a finite number")
    return v


def _vec3(name: str, value: object) -> np.ndarray:
    """``value`` as a new float array of shape (3,) with finite entries."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} = {value!r}: must be 3 finite numbers [x, y, phi]") from None
    if arr.shape != (3,):
        raise InputError(f"{name} = {value!r}: must have shape (3,) [x, y, phi], got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise InputError(f"{name} = {value!r}: entries must be finite")
    return arr


def _pose(name: str, value: object) -> np.ndarray:
    """A platform pose [x m, y m, phi rad]: phi beyond +-pi is refused, as it is almost surely
    degrees (the API takes radians; scenario files take degrees)."""
    arr = _vec3(name, value)
    if abs(arr[2]) > np.pi:
        raise InputError(
            f"{name} phi = {arr[2]:g} rad ({np.rad2deg(arr[2]):.0f} deg) is beyond +-pi: the Python API takes "
            f"radians (scenario files take degrees); {arr[2]:g} deg would be {np.deg2rad(arr[2]):.4f} rad"
        )
    return arr


# --------------------------------------------------------------------------- trajectory


BRAKE_PHASES = 2  # Ruckig's brake pre-phase: at most two phases of constant jerk
PROFILE_PHASES = 7  # Ruckig's profile: seven phases of constant jerk


@dataclass(frozen=True)
class Segments:
    """A trajectory as the phases of constant jerk of Ruckig's profiles: the form the controller
    core samples (``PlannedTrajectory.at``, the core's ``Trajectory``), exact at any time.

    ``n`` degrees of freedom: 0 (``hold``), 1 (a path parameter s mapped onto the line
    ``origin + delta * s``) or 3 (x, y, phi). Per degree of freedom d: the brake pre-phase of
    ``brake_duration[d]`` s (two phases of ``brake_t[d]`` s, start state and jerk ``brake_pvaj[d]``
    (2, 4): p, v, a, j), then seven phases of ``t[d]`` s (start states and jerks ``pvaj[d]`` (7, 4)),
    then the final state ``final[d]`` (p, v, a) integrated with zero jerk. Times are relative to
    ``start_time``; before it the trajectory holds ``initial`` (3, 3: rows p, v, a), from
    ``start_time + duration`` on it rests at ``target``."""

    start_time: float
    duration: float
    initial: np.ndarray
    target: np.ndarray
    origin: np.ndarray
    delta: np.ndarray
    brake_duration: np.ndarray
    brake_t: np.ndarray
    brake_pvaj: np.ndarray
    t: np.ndarray
    pvaj: np.ndarray
    final: np.ndarray

    @property
    def n_dof(self) -> int:
        return int(self.t.shape[0])

    @property
    def line(self) -> bool:
        return self.n_dof == 1


def _segments(
    start_time: float,
    duration: float,
    initial: tuple[np.ndarray, np.ndarray, np.ndarray],
    target: np.ndarray,
    trajectory: ruckig.Trajectory | None,
    origin: np.ndarray | None = None,
    delta: np.ndarray | None = None,
) -> Segments:
    """The phases of ``trajectory``'s profiles (one section: a trajectory without waypoints)."""
    profiles = [] if trajectory is None else list(trajectory.profiles[0])
    n = len(profiles)
    brake_duration, brake_t = np.zeros(n), np.zeros((n, BRAKE_PHASES))
    brake_pvaj, t = np.zeros((n, BRAKE_PHASES, 4)), np.zeros((n, PROFILE_PHASES))
    pvaj, final = np.zeros((n, PROFILE_PHASES, 4)), np.zeros((n, 3))
    for d, pr in enumerate(profiles):
        b = pr.brake
        brake_duration[d] = b.duration
        if b.duration > 0.0:
            brake_t[d] = b.t
            brake_pvaj[d] = np.column_stack([b.p, b.v, b.a, b.j])
        t[d] = pr.t
        pvaj[d] = np.column_stack([pr.p[:PROFILE_PHASES], pr.v[:PROFILE_PHASES], pr.a[:PROFILE_PHASES], pr.j])
        final[d] = (pr.pf, pr.vf, pr.af)
    zero = np.zeros(3)
    return Segments(
        start_time=float(start_time),
        duration=float(duration),
        initial=np.array(initial, dtype=float),
        target=np.array(target, dtype=float),
        origin=zero if origin is None else np.array(origin, dtype=float),
        delta=zero if delta is None else np.array(delta, dtype=float),
        brake_duration=brake_duration,
        brake_t=brake_t,
        brake_pvaj=brake_pvaj,
        t=t,
        pvaj=pvaj,
        final=final,
    )


class PlannedTrajectory:
    """A computed platform trajectory, sampled with absolute time.

    Built by :func:`plan_point_to_point`, :func:`plan_reaction`, :func:`hold` or
    :meth:`from_segments`; not meant to be constructed directly. Sampling never re-plans: it
    evaluates the phases of the Ruckig trajectory (``segments``) and, for a path-parameter
    motion, maps the scalar parameter onto the line.

    Attributes (read-only): ``start_time`` (s, absolute), ``duration`` (s),
    ``end_time`` (s), ``target`` ((3,), the final pose, reached at rest), ``segments``.
    """

    __slots__ = ("_seg", "_core", "_start_time", "_end_time", "_target")

    def __init__(self, segments: Segments):
        self._seg = segments
        s = segments
        self._core = _core.Trajectory(
            s.start_time,
            s.duration,
            s.initial,
            s.target,
            s.origin,
            s.delta,
            np.ascontiguousarray(s.brake_duration),
            np.ascontiguousarray(s.brake_t),
            np.ascontiguousarray(s.brake_pvaj),
            np.ascontiguousarray(s.t),
            np.ascontiguousarray(s.pvaj),
            np.ascontiguousarray(s.final),
        )
        self._start_time = float(segments.start_time)
        self._end_time = self._core.end_time
        self._target = np.array(segments.target, dtype=float)

    @classmethod
    def from_core(cls, core: _core.Trajectory) -> PlannedTrajectory:
        """The trajectory the core planned (``_core.reaction_trajectory``)."""
        initial, origin, delta, brake_duration, brake_t, brake_pvaj, t, pvaj, final = core.phases()
        n = core.n_dof
        seg = Segments(
            start_time=float(core.start_time),
            duration=float(core.duration),
            initial=np.array(initial, dtype=float),
            target=np.array(core.target, dtype=float),
            origin=np.array(origin, dtype=float),
            delta=np.array(delta, dtype=float),
            brake_duration=np.array(brake_duration, dtype=float).reshape(n),
            brake_t=np.array(brake_t, dtype=float).reshape(n, BRAKE_PHASES),
            brake_pvaj=np.array(brake_pvaj, dtype=float).reshape(n, BRAKE_PHASES, 4),
            t=np.array(t, dtype=float).reshape(n, PROFILE_PHASES),
            pvaj=np.array(pvaj, dtype=float).reshape(n, PROFILE_PHASES, 4),
            final=np.array(final, dtype=float).reshape(n, 3),
        )
        return cls(seg)

    @classmethod
    def from_segments(cls, segments: Segments) -> PlannedTrajectory:
        """The trajectory of ``segments`` (e.g. recorded from another one's ``segments``)."""
        return cls(segments)

    @property
    def segments(self) -> Segments:
        return self._seg

    @property
    def start_time(self) -> float:
        return self._start_time

    @property
    def duration(self) -> float:
        return float(self._seg.duration)

    @property
    def end_time(self) -> float:
        return self._end_time

    @property
    def target(self) -> np.ndarray:
        return self._target.copy()

    @property
    def core(self) -> _core.Trajectory:
        """The compiled trajectory the controller core samples."""
        return self._core

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired ``(position, velocity, acceleration)``, each (3,), at absolute
        time ``t``. Holds the initial state for ``t <= start_time`` and the final
        state (``target``, at rest) for ``t >= end_time``. Returns new arrays."""
        if t != t:  # NaN
            raise InputError(f"t = {t!r}: must be a time, not NaN")
        return self._core.at(t)

    def __repr__(self) -> str:
        return (
            f"PlannedTrajectory(start_time={self._start_time!r}, duration={self.duration!r}, "
            f"target={self._target.tolist()!r})"
        )


def _line_profile(
    start: tuple[float, float, float], target: float, limits: tuple[float, float, float], what: str
) -> ruckig.Trajectory:
    """One-DOF Ruckig profile on a line: from (position, velocity, acceleration) ``start`` to rest at
    ``target`` within (velocity, acceleration, jerk) ``limits``."""
    inp = ruckig.InputParameter(1)
    inp.current_position, inp.current_velocity, inp.current_acceleration = ([v] for v in start)
    inp.target_position, inp.target_velocity, inp.target_acceleration = [target], [0.0], [0.0]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = ([v] for v in limits)
    return _solve(inp, what)


def _solve(inp: ruckig.InputParameter, what: str) -> ruckig.Trajectory:
    """Run Ruckig on ``inp``; InputError (with the input) unless it succeeds."""
    n = inp.degrees_of_freedom
    traj = ruckig.Trajectory(n)
    try:
        result = ruckig.Ruckig(n).calculate(inp, traj)
    except ruckig.RuckigError as exc:
        raise InputError(f"{what}: ruckig found no trajectory: {str(exc).strip()}") from None
    if result not in _OK:
        raise InputError(f"{what}: ruckig returned {result!s} for the input:{inp!r}")
    return traj


# --------------------------------------------------------------------------- planners


def hold(p: ArrayLike, t0: float = 0.0) -> PlannedTrajectory:
    """Stand still at ``p`` from ``t0`` on: ``x_d = p``, zero velocity and
    acceleration, duration 0 (zero-g, Algorithm 1 line 3: ``x_d = x``)."""
    p = _vec3("p", p)
    t0 = _finite("t0", t0)
    zero = np.zeros(3)
    return PlannedTrajectory(_segments(t0, 0.0, (p, zero, zero), p, None))


def plan_point_to_point(
    start: ArrayLike,
    goal: ArrayLike,
    speed: float,
    t0: float = 0.0,
    accel: float = TASK_LIMITS_DEFAULT.acceleration[0],
    jerk: float = TASK_LIMITS_DEFAULT.jerk[0],
    rot_speed: float | None = None,
    *,
    rot_accel: float | None = None,
    rot_jerk: float | None = None,
) -> PlannedTrajectory:
    """Rest-to-rest motion from ``start`` to ``goal`` (each ``[x, y, phi]``)
    along the straight line in (x, y, phi), starting at absolute time ``t0``.

    ``speed`` (m/s), ``accel`` (m/s^2) and ``jerk`` (m/s^3) limit the
    translational path: the peak ``||xd_t||`` equals ``speed`` whenever the
    path is long enough to reach it. The rotation follows the same path
    parameter proportionally, limited by ``rot_speed`` / ``rot_accel`` /
    ``rot_jerk`` (rad/s, rad/s^2, rad/s^3; None = the phi entries of
    ``TASK_LIMITS_DEFAULT``). If those bind first (a large rotation over a short
    distance), the whole motion slows down and the peak speed stays below
    ``speed``. A pure rotation uses the rotational limits only.

    Implementation: one-DOF Ruckig on the path fraction ``sigma`` in [0, 1]
    (path length / L, or rotation angle / |dphi| for a pure rotation, scaled so
    that one parameter serves both and Ruckig always works on an O(1) range);
    its limits are the tightest of ``limit_i / |displacement_i|`` over the
    translation (length L) and the rotation. The path is straight by
    construction.
    """
    start = _pose("start", start)
    goal = _pose("goal", goal)
    speed = _positive("speed", speed)
    accel = _positive("accel", accel)
    jerk = _positive("jerk", jerk)
    t0 = _finite("t0", t0)
    rv = TASK_LIMITS_DEFAULT.velocity[2] if rot_speed is None else _positive("rot_speed", rot_speed)
    ra = TASK_LIMITS_DEFAULT.acceleration[2] if rot_accel is None else _positive("rot_accel", rot_accel)
    rj = TASK_LIMITS_DEFAULT.jerk[2] if rot_jerk is None else _positive("rot_jerk", rot_jerk)

    delta = goal - start
    length = math.hypot(delta[0], delta[1])
    angle = abs(delta[2])
    if length == 0.0 and angle == 0.0:
        return hold(goal, t0)

    vmax = amax = jmax = math.inf
    if length > 0.0:
        vmax, amax, jmax = speed / length, accel / length, jerk / length
    if angle > 0.0:
        vmax, amax, jmax = min(vmax, rv / angle), min(amax, ra / angle), min(jmax, rj / angle)

    what = f"plan_point_to_point(start={start.tolist()}, goal={goal.tolist()}, speed={speed})"
    traj = _line_profile((0.0, 0.0, 0.0), 1.0, (vmax, amax, jmax), what)
    zero = np.zeros(3)
    return PlannedTrajectory(_segments(t0, traj.duration, (start, zero, zero), goal, traj, start, delta))


def plan_reaction(
    p0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    target: ArrayLike,
    limits: MotionLimits = REACTION_LIMITS_DEFAULT,
    t0: float = 0.0,
) -> PlannedTrajectory:
    """Time-optimal jerk-limited motion from the state ``(p0, v0, a0)`` at
    absolute time ``t0`` to rest at ``target`` (Algorithm 1, line 21), with the
    per-axis ``limits``. Continuous in position, velocity and acceleration at
    ``t0``.

    The start state may exceed ``limits`` (e.g. the interrupted task moved
    faster than the reaction may). Ruckig then prepends a braking phase: jerk
    at ``-jerk`` until the acceleration reaches ``-acceleration``, held until
    the velocity is back within its limit, then the normal profile. During that
    phase the velocity is above its limit (decreasing; it can still rise by
    ``a0^2 / (2 jerk)`` first when ``a0`` points along ``v0``), while
    acceleration and jerk stay within theirs (an over-limit ``a0`` is likewise
    brought back at full jerk). That is the fastest a jerk-limited motion can
    return within limits, so it is used as is.

    Straight when it can be: when the start state is at rest or moving along the line to the target
    (velocity and acceleration parallel to it), the motion is one jerk-limited profile of the path
    length along that line, with the tightest of ``limit_k / |u_k|`` over the axes (u the line's
    unit direction): the time-optimal motion on the line. (Ruckig's own ``Phase`` synchronization
    falls back to per-axis profiles when the axes' limits differ much, e.g. fast translation and
    slow rotation, and the path then leaves the line.) Otherwise all axes finish together
    (``Time`` synchronization) and the path is not a line.

    Planned by the core (``_core.reaction_trajectory``, Ruckig's C++ library), as the cycle plans
    it. Raises InputError if Ruckig finds no trajectory (the message holds the input).
    """
    p0 = _vec3("p0", p0)
    v0 = _vec3("v0", v0)
    a0 = _vec3("a0", a0)
    target = _vec3("target", target)
    if not isinstance(limits, MotionLimits):
        raise InputError(f"limits = {limits!r}: must be a MotionLimits")
    t0 = _finite("t0", t0)

    core = _core.reaction_trajectory(p0, v0, a0, target, core_limits(limits), t0)
    if core is None:
        raise InputError(
            f"plan_reaction(p0={p0.tolist()}, v0={v0.tolist()}, a0={a0.tolist()}, target={target.tolist()}, "
            f"limits={limits}): ruckig found no trajectory"
        )
    return PlannedTrajectory.from_core(core)


def return_on_line(
    p0: ArrayLike,
    v0: ArrayLike,
    a0: ArrayLike,
    limits: MotionLimits = REACTION_LIMITS_DEFAULT,
    t0: float = 0.0,
    return_share: float = 1.0,
) -> PlannedTrajectory | None:
    """The brake back (``_core.return_on_line``): from the state ``(p0, v0, a0)`` at ``t0`` on the
    line of ``v0`` back to rest at ``p0``, time-optimal and jerk-limited within ``limits`` (as
    ``plan_reaction``'s on a line; ``a0`` taken along ``v0``), the acceleration along ``v0`` (the
    return's arrival) at ``return_share`` of them. None when ``v0`` is zero or Ruckig finds no
    trajectory."""
    p0, v0, a0 = _vec3("p0", p0), _vec3("v0", v0), _vec3("a0", a0)
    if not isinstance(limits, MotionLimits):
        raise InputError(f"limits = {limits!r}: must be a MotionLimits")
    share = _finite("return_share", return_share)
    if not 0 < share <= 1:
        raise InputError(f"return_share = {return_share!r}: must be in (0, 1]")
    core = _core.return_on_line(p0, v0, a0, core_limits(limits), _finite("t0", t0), share)
    return None if core is None else PlannedTrajectory.from_core(core)


def core_limits(limits: MotionLimits) -> _core.MotionLimits:
    """``limits`` as the core reads them."""
    return _core.MotionLimits(*(np.asarray(v, float) for v in (limits.velocity, limits.acceleration, limits.jerk)))
