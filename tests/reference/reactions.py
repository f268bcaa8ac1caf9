"""The reaction strategies as Python planned them before the core (src/core/reactions.cpp)
replaced them (control/reactions.py states each): the reference the core is compared with."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from parasafe.contact.clamping import elbow_angle_rate
from parasafe.contact.classify import Classification
from parasafe.contact.elbow_opening import Margins, opening_step
from parasafe.contact.line_of_action import opening_target, retraction_target
from parasafe.control.settings import MotionLimits, ReactionSettings, Strategy, SupervisorSettings
from parasafe.model.robot import ModelState, Robot

_REACTION = ReactionSettings()


@dataclass
class ReactionContext:
    """Everything a strategy may use, at the cycle of detection."""

    t: float
    F_hat: np.ndarray  # (3,) the estimate that crossed the threshold
    st: ModelState  # this cycle's model state (measured pose, J_qx, ...)
    robot: Robot  # the controller's model
    task_pose: np.ndarray  # (3,) the preplanned task's desired pose at t (line 19's orientation)
    distance: float  # m, d_react of eq. (15)
    opening_angle: float  # rad, |gamma| of eq. (20)
    classification: Classification | None = None  # the classifier's answer, when it was asked
    chain: int | None = None  # the chain to open (the quasi-static path's, else the classification's), 1..3
    squeeze: bool = False  # the quasi-static path found chain ``chain``'s elbow loaded
    elbow_opening_angle: float = _REACTION.elbow_opening_angle  # rad, how far elbow_opening opens q_cl,i
    clearance: float = _REACTION.clearance  # m, elbow_opening: each link face near the elbow moves off the object
    margins: Margins = field(default_factory=lambda: SupervisorSettings().margins())  # limits a reaction stays inside


@dataclass
class ReactionPlan:
    """What the reaction does: a target pose reached by a jerk-limited trajectory, or zero-g."""

    name: Strategy  # what was executed, for logs and metrics: retraction, retraction+structure_opening, ...
    target: np.ndarray | None  # (3,) the reaction's end pose; None: zero-g
    notes: list[str] = field(default_factory=list)

    @property
    def zero_g(self) -> bool:
        return self.target is None


class ReactionStrategy:
    """Base of the reaction strategies. ``needs_chain``: asks the classifiers (lines 9-16)."""

    name: ClassVar[Strategy]
    needs_chain: ClassVar[bool] = False
    reacts: ClassVar[bool] = True  # False: detection only

    def plan(self, ctx: ReactionContext) -> ReactionPlan:
        raise NotImplementedError


def _retracted(ctx: ReactionContext) -> np.ndarray:
    """(2,) the retraction target of eq. (15) from the measured position."""
    return retraction_target(ctx.st.x, ctx.F_hat, ctx.distance)


def _opened(ctx: ReactionContext, chain: int) -> float:
    """The orientation of eq. (20) that opens chain ``chain``'s clamping angle pi - qp_i."""
    return opening_target(ctx.st.x[2], elbow_angle_rate(ctx.st.J_qx, chain), ctx.opening_angle)


class NoReaction(ReactionStrategy):
    name = Strategy.NONE
    reacts = False

    def plan(self, ctx: ReactionContext) -> ReactionPlan:  # pragma: no cover - the planner never asks
        raise AssertionError("strategy 'none' does not react")


class ZeroG(ReactionStrategy):
    name = Strategy.ZERO_G

    def plan(self, ctx: ReactionContext) -> ReactionPlan:
        return ReactionPlan(Strategy.ZERO_G, None)


class Retraction(ReactionStrategy):
    name = Strategy.RETRACTION

    def plan(self, ctx: ReactionContext) -> ReactionPlan:
        return ReactionPlan(Strategy.RETRACTION, np.array([*_retracted(ctx), ctx.task_pose[2]]))


class StructureOpening(ReactionStrategy):
    """Eq. (20) for the classified chain, the translation held at the measured position. Without
    a chain (the classifier said collision) the robot holds the measured pose ("hold")."""

    name = Strategy.STRUCTURE_OPENING
    needs_chain = True

    def plan(self, ctx: ReactionContext) -> ReactionPlan:
        x = ctx.st.x
        if ctx.chain is None:
            return ReactionPlan(
                Strategy.HOLD,
                np.array([x[0], x[1], ctx.task_pose[2]]),
                [f"{ctx.t:.3f} s: structure opening without a chain; orientation kept"],
            )
        return ReactionPlan(Strategy.STRUCTURE_OPENING, np.array([x[0], x[1], _opened(ctx, ctx.chain)]))


class RetractionStructureOpening(ReactionStrategy):
    name = Strategy.RETRACTION_STRUCTURE_OPENING
    needs_chain = True

    def plan(self, ctx: ReactionContext) -> ReactionPlan:
        xy = _retracted(ctx)
        if ctx.chain is None:
            return ReactionPlan(
                Strategy.RETRACTION,
                np.array([*xy, ctx.task_pose[2]]),
                [f"{ctx.t:.3f} s: structure opening without a chain; orientation kept"],
            )
        return ReactionPlan(Strategy.RETRACTION_STRUCTURE_OPENING, np.array([*xy, _opened(ctx, ctx.chain)]))


class ElbowOpening(ReactionStrategy):
    """Opens chain i's clamping angle by ``elbow_opening_angle`` with the whole platform pose, link 1
    of chain i turning away from the object, inside the supervisor's limits
    (``contact.elbow_opening.opening_step``). Without a chain: the retraction of eq. (15); without
    a step inside the limits: zero-g."""

    name = Strategy.ELBOW_OPENING
    needs_chain = True

    def plan(self, ctx: ReactionContext) -> ReactionPlan:
        if ctx.chain is None:
            plan = Retraction().plan(ctx)
            plan.notes.append(f"{ctx.t:.3f} s: elbow opening without a chain; retraction instead")
            return plan
        return elbow_opening_plan(ctx, ctx.chain)


def elbow_opening_plan(ctx: ReactionContext, chain: int) -> ReactionPlan:
    """The elbow-opening reaction for ``chain`` from the measured state (zero-g if no step fits)."""
    step = opening_step(ctx.robot, ctx.st.q, ctx.st.x, chain, ctx.elbow_opening_angle, ctx.clearance, ctx.margins)
    notes = [f"{ctx.t:.3f} s: {n}" for n in step.notes]
    if step.target is None:
        return ReactionPlan(Strategy.ZERO_G, None, notes)
    return ReactionPlan(Strategy.ELBOW_OPENING, step.target, notes)


class Auto(ReactionStrategy):
    """Algorithm 1 with the classifiers: collision -> retraction (line 19), clamping (classified, or
    a squeeze the quasi-static path found) -> the clamping reaction with its chain (lines 15-17).

    The clamping reaction is the elbow opening: measured on the same 36 runs (chains 1-3 at 0.05,
    0.25 and 0.4 m/s, the ISO/TS 15066 hand fixed and held, each from the desired and the measured
    pose; ``parasafe.studies.clamping``, docs/clamping.md) it is the only reaction that releases
    every run itself within 110 ms without a zero-g fallback, a fault or a push on the hand after
    the release (largest link force 21 N held, 147 N fixed: the first peak before detection). The
    paper's retraction + structure opening releases as often and faster on the held hand (30 vs 67 ms
    median) but falls back to zero-g on every fixed-mount run (eps_g) and pushes the held hand with
    up to 34 N after releasing it; the retraction drives the links into a fixed hand (350 N, supervisor
    trips); structure opening alone releases none by itself (|d qp_i / d phi| <= 0.2)."""

    name = Strategy.AUTO
    needs_chain = True
    collision: ClassVar[type[ReactionStrategy]] = Retraction
    clamping: ClassVar[type[ReactionStrategy]] = ElbowOpening

    def plan(self, ctx: ReactionContext) -> ReactionPlan:
        clamping = ctx.squeeze or (ctx.classification is not None and ctx.classification.clamping)
        return (self.clamping if clamping else self.collision)().plan(ctx)


def _acceleration_capacity(st: ModelState, u: np.ndarray, cap: float) -> float:
    """The largest k >= 0 such that the platform accelerations +-k u (u (3,): m/s^2, m/s^2, rad/s^2)
    keep every motor within ``cap`` (Nm) on top of the bias torques J_xqa^T (c_x + g_x + F_fr,x):
    tau = J_xqa^T F (virtual work)."""
    J_T = st.J_xqa.T
    bias = J_T @ (st.C @ st.xd + st.g + st.F_fr)
    best = np.inf
    for sign in (-1.0, 1.0):
        per = J_T @ (st.M @ (sign * u))  # Nm per unit of k
        for p, b in zip(per, bias):
            if abs(p) > 1e-12:
                best = min(best, (cap - np.sign(p) * b) / abs(p))
    return max(float(best), 0.0)


def motor_limited(
    limits: MotionLimits,
    st: ModelState,
    torque_limit: float,
    margin: float,
    direction: np.ndarray | None = None,
) -> MotionLimits:
    """``limits`` with the acceleration limits lowered to what the motors can give now.

    The reaction's acceleration a needs the motor wrench M_x a on top of the bias c_x + g_x + F_fr,x
    (tau = J_xqa^T F, virtual work); every motor must stay within ``margin`` x its limit (the
    impedance terms come on top: the margin keeps room for them). The contact's own force is not
    held against the motors: it pushes the robot the way the reaction goes (away from the contact)
    and helps it brake (measured: counting it as a load left a 1.5 m/s impact only a few m/s^2 of
    braking, and the platform ran 6 cm on into the person). The box of the requested per-axis
    limits (+-a_x, +-a_y, +-a_phi) is scaled until all its corners are within the motors' reach;
    along ``direction`` (3,), the line the reaction moves on (a trajectory from the measured state
    brakes and reverses along it), an axis keeps what the motors give along that line, up to the
    requested limit. Every jerk limit scales with its acceleration (the same rise time).
    """
    cap = margin * torque_limit
    a = np.asarray(limits.acceleration, float)
    corners = [a * np.array([sx, sy, sp]) for sx in (-1.0, 1.0) for sy in (-1.0, 1.0) for sp in (-1.0, 1.0)]
    a_new = min(1.0, min(_acceleration_capacity(st, c, cap) for c in corners)) * a
    if direction is not None and np.linalg.norm(direction) > 1e-9:
        u = np.abs(np.asarray(direction, float)) / np.linalg.norm(direction)
        along = _acceleration_capacity(st, np.asarray(direction, float) / np.linalg.norm(direction), cap)
        a_new = np.maximum(a_new, np.minimum(a, along * u))
    a_new = np.maximum(a_new, 1e-3 * a)  # never a zero limit: Ruckig needs > 0
    scale = a_new / a
    return MotionLimits(limits.velocity, tuple(a_new), tuple(np.asarray(limits.jerk) * scale))


STRATEGIES: dict[Strategy, type[ReactionStrategy]] = {
    s.name: s for s in (NoReaction, ZeroG, Retraction, StructureOpening, RetractionStructureOpening, ElbowOpening, Auto)
}


def make_strategy(name: str) -> ReactionStrategy:
    from parasafe.errors import InputError

    if name not in STRATEGIES:
        raise InputError(f"reaction strategy must be one of {', '.join(STRATEGIES)}, got {name!r}")
    return STRATEGIES[Strategy(name)]()
