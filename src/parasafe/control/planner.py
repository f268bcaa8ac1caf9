"""The reactive motion planner, Algorithm 1 of the paper: its rules (it runs in the core,
src/core/planner.cpp), and what it records (``PlannerEvents``).

Per cycle, with the detector's verdict on the estimated wrench F^ (``control.detection``):

  1-3   |F^_j| >= eps_g,j for any j  -> zero-g: F_m = g_x, x_d = x, xd_d = xdd_d = 0
  4-21  |F^_j| >= eps_r,j for any j  -> reaction: softer K_t (5), then what the strategy
        (``control.reactions``) plans: line of action (6-7), retraction target (8), features
        d (9-13), clamping FNN (14), chain FNN and structure opening (15-17) or the task's
        orientation (19), and a jerk-limited trajectory to the new target (21)
  22-23 otherwise                    -> follow the preplanned task trajectory

Lines 4-21 run once, in the cycle in which the contact is detected; the
reaction trajectory then runs to its end and the robot holds its target.
Re-planning every cycle while |F^| > eps_r would chase the estimate's
direction while the contact unloads, and would restart the trajectory from a
new state each millisecond. Zero-g (lines 1-3) is checked every cycle, also
during a reaction, and latches: a reaction the estimate says is
disadvantageous is never resumed. For the same reason (our addition, the
paper is silent): a contact still detected ``persist_s`` after the reaction
trajectory has ended was not resolved by it, and the robot goes to zero-g.
The default 0.15 s is three observer time constants, so the estimate of a
contact released at the end of the reaction has decayed below eps_r by then.

The brake back (our addition, ``brake_back``; docs/clamping.md): a reaction detected while the
robot moves (any |xd_k| >= ``rest_speed``; every strategy but zero-g) first returns on the line of
its motion to the pose of the detection (``control.trajectory.return_on_line``): on that line
every point's velocity is the path speed times a fixed vector, so no contact point's approach
grows, where a trajectory planned from the moving state to a target off the line accelerates the
platform across its motion and, on a parallel robot, can swing a link into a clamped hand. At
rest there the strategy plans from the measured state, with the estimate then and the
detection's decision (the classifiers are not asked again; the squeeze path corrects a decision
only while the robot moves into the contact), while the contact still shows (an elbow loaded,
or |F^_x| or |F^_y| >= eps_r); otherwise, and where the plan would move along F^ (the retraction,
RM + SO's translation: right after the brake F^ is the braking's model error as much as the
contact, and at a few N its direction need not take a link off), the robot retraces the task's
path by the retraction distance (never beyond the task's start), or holds where no retrace fits
the limits.

Never a trapped hand (our addition): whenever the robot holds still - the task has ended or a
reaction has ended (``release_settle_s`` after its trajectory, two observer time constants, so
the estimate of a contact it released has decayed, and the robot is at rest: below
``rest_speed``, where the estimate is free of the dynamic model error) - and the quasi-static path
(``control.squeeze``) finds a chain's elbow loaded, or loaded above the floor at rest
(``QuasiStaticSettings.rest_squeeze_N``, far below the threshold: a squeeze that settled low at
the task's end is never detected; after a reaction only the chain it opened counts), the planner
releases it with an elbow opening of that chain (``elbow_opening_plan``, src/core/reactions.cpp),
whatever the strategy, up to ``max_releases`` times; a squeeze still loaded after them is a
contact that persists (zero-g, as above). Where no elbow opening fits the limits, the robot
yields to the squeeze instead (along F^, by the retraction distance) and goes to zero-g only when that does not fit
either. After a task, an elbow above the floor alone (nothing detected) is probed first: the
platform turns ``rest_probe_angle`` about that chain's coupling joint, which leaves the chain's
links still and makes the other drives slide off their static friction (which reads as the same
opening torque at rest); released at the turn's end if the elbow's mean reading over its second
half stays at ``rest_probe_share`` of the floor, else back to the task's goal, that chain's floor
off until the next task (docs/clamping.md, "The probe at rest"). Zero-g at rest (below
``rest_speed``) with a loaded elbow is holding too (the drives'
friction holds the squeeze: the paper's Fig. 8b zero-g never released its clamping), and is
released the same way. An elbow opening opens the clamping angle back to where the squeeze began
(the squeeze path's ``closed_since_onset``) and ``elbow_opening_angle`` beyond, at most
``elbow_opening_max``. A squeeze the quasi-static path detects names its chain: every strategy that needs a
chain uses it (the classifiers are still asked and their answer is logged; when the transient
path fires, the classifiers decide collision or clamping, as in Algorithm 1). Strategy ``none``
(detection only, for measurements) never moves.

A reaction never presses harder (our addition): every reaction the planner
starts (the first, a release, a correction; not the brake back, which is itself the stop and the
reverse) is watched every cycle. What the controller sees of the
force on the person (|f^|, or the squeeze a loaded elbow means at the squeeze path's lever) may rise
to ``press_factor`` x its value at the reaction's start + ``press_allowance_N``, plus the growth of
eps_r since then (the model error the detector itself allows for while the reaction accelerates).
A reaction that starts while the robot moves is watched once it has braked that approach
(``eps_g_grace_s`` after its start, as for zero-g): the force braking reaches is what braking
explains. Beyond the allowance, while the robot moves into the contact
(xd . F^ below -``rest_speed`` x ``press_allowance_N``: the robot does work on the person), the
planner stops the reaction: it brakes from the measured state to the pose measured then ("hold")
and, once below ``rest_speed``, yields in zero-g. Stopping is the one answer that takes the robot's
momentum out of the contact at once (zero-g at speed lets it coast on into the person, see
``eps_g_grace_s``; reversing retraces the path back into the squeeze the reaction was meant to
end); yielding afterwards leaves the person nothing pressed by the robot's stiffness, and the rules
for zero-g at rest (above) release what friction still holds. ``press_factor = 0`` turns the watch
off (the paper).

The closed loop corrects the classifiers (our addition): during a reaction
Algorithm 1 decided as a collision (or a clamping of another chain), a chain the squeeze path finds
loaded while the reaction moves the robot into the contact is a clamping of that chain: the
planner switches, in that cycle, to its elbow opening from the measured state (once;
``PlannerEvents.corrected_s``). A link-2 collision can load an elbow too, but its retraction moves
away from the contact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..contact.classify import Classification
from .settings import ReactionSettings, Strategy

# ReactionSettings: declared in control.settings; the planner runs in the core (planner.hpp)
__all__ = ["PlannerEvents", "ReactionSettings"]


@dataclass
class PlannerEvents:
    """What happened, for logs and metrics."""

    detection_s: float | None = None
    detection_path: str | None = None  # "transient" | "quasi_static": which path detected first
    reaction_start_s: float | None = None
    reactions: tuple[Strategy, ...] = ()  # what was executed, in order (a release or zero-g after a reaction)
    classification: Classification | None = None
    classifier: str | None = None
    zero_g_s: float | None = None
    features: np.ndarray | None = None
    target: np.ndarray | None = None
    squeeze_chain: int | None = None  # the chain the quasi-static path found loaded at the reaction
    # what Algorithm 1 acted on (strategies that need a chain): "collision" | "clamping" and its
    # chain, from the classifiers at a transient detection or the squeeze path's chain at a
    # quasi-static one (the classifiers' own answer is in ``classification``)
    decided_as: str | None = None
    decided_chain: int | None = None
    releases: int = 0  # elbow openings after the reaction (never a trapped hand)
    release_s: float | None = None  # the first of them
    # a reaction never presses harder: when the planner stopped a reaction that did (the first time),
    # how often, and what it saw then against what it allowed (N)
    pressed_harder_s: float | None = None
    press_stops: int = 0
    pressed_seen_N: float | None = None
    pressed_allowed_N: float | None = None
    # the closed loop turned a "collision" (or another chain's clamping) into the clamping of decided_chain
    corrected_s: float | None = None
    # the probe at rest (control.planner): its turns, and how many found the drives' static friction
    rest_probes: int = 0
    rest_probes_free: int = 0
    notes: list[str] = field(default_factory=list)

    @property
    def reaction(self) -> str | None:
        """What was executed as metrics.json writes it: "retraction->zero_g->elbow_opening" (None: nothing)."""
        return "->".join(self.reactions) or None
