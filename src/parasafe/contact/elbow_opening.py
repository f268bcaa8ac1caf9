"""Elbow opening: the platform step that opens a clamped chain's elbow with the whole pose, both links
moving away from the object.

The paper's structure opening (eq. 17-20) turns the platform only; on the bench |d qp_i / d phi|
<= 0.2 rad/rad, so 5 deg of rotation open the elbow by less than 1 deg, while link 1 turns by
about as much and may press harder on the object. The clamping angle q_cl,i = pi - qp_i depends
on all three platform coordinates (``contact.clamping.clamping_angle_gradient``: g = d q_cl,i /
d x, the negated qp_i row of J_qx). The step here is the shortest platform step dx that

    opens the elbow:                       g . dx >= dq                      (the stated angle)
    moves each link's face off the object: -n_k . J_P(k, l) dx >= c            for link k = 1, 2
                                            and l in ``LEVERS`` (m from the elbow)

with n_k the normal of link k pointing into the elbow (towards the other link) and J_P(k, l)
the Jacobian (eq. 3b) of the point of link k at l from the elbow. Opening the angle alone is not
enough: turning link 1 away moves the elbow, and with it link 2's face *towards* an object in the
elbow (by l1 dqa_i cos q_cl,i: 13 mm for 2.5 deg of link 1 at a 58 deg elbow, measured as 54 N
on a fixed hand). A rigid link's normal speed is linear along it, so the two levers bound the
whole stretch between them: the object may sit anywhere there.

The metric |dx|_W, W = diag(1, 1, r_p^2), measures a rotation by how far it moves the coupling
joints (platform radius r_p), so metres and radians combine. The quadratic programme is solved
exactly by enumerating active sets (at most three of the five constraints bind in 3-D: every
feasible candidate is a minimum-norm solution of some of them, the optimum is the shortest
feasible one). The step is built from such solutions in increments of ``INCREMENT`` (2 deg) of opening,
each at the pose reached, and the straight path to the target is checked against the
supervisor's limits (``Margins``); a step that would leave them is halved until it does not.

The compiled core computes it (src/core/include/parasafe/elbow_opening.hpp: no heap, bounded work);
the functions here take and return arrays and write its notes as text.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from .. import _core
from ..errors import InputError
from ..model.robot import Robot
from ..model.validation import as_number, as_vector, check_chain

PATH_SAMPLES: int = _core.PATH_SAMPLES  # points checked along the straight path to the target (the target included)
MAX_HALVINGS: int = _core.MAX_HALVINGS  # a step halved this often (1/64 of dq) and still outside the limits: no step
INCREMENT: float = _core.INCREMENT  # rad of opening per linearised increment of the step
# m from the elbow: the stretch of both links where the object may sit (elbow_opening.hpp says why)
LEVERS: tuple[float, ...] = tuple(float(v) for v in _core.LEVERS)

# what a step or a pose violates, as the notes write it
VIOLATIONS: dict[_core.Violation, str] = {
    _core.Violation.WORKSPACE: "workspace",
    _core.Violation.NO_INVERSE_KINEMATICS: "no inverse kinematics",
    _core.Violation.JOINT_LIMIT: "joint limit",
    _core.Violation.SINGULARITY_TYPE1: "type-I singularity",
    _core.Violation.SINGULARITY_TYPE2: "type-II singularity",
    _core.Violation.SELF_COLLISION: "self-collision",
    _core.Violation.NO_STEP: "no step opens the elbow with both links moving off the object",
    _core.Violation.STEP_TOO_LARGE: (
        f"the step asks for more than {_core.MAX_INCREMENTS} increments of {np.rad2deg(_core.INCREMENT):g} deg"
    ),
}


@dataclass(frozen=True)
class Margins:
    """The limits a reaction must stay inside: the supervisor's trip values
    (``control.settings.SupervisorSettings.margins()`` makes them)."""

    type1_min: float  # |sin qp_i| of every chain
    type2_min: float  # normalised type-II measure
    joint_limit_margin: float  # rad inside the active joint limits
    workspace_xy: float  # m, |x|, |y|
    workspace_phi: float  # rad, |phi|
    chain_distance_min: float  # m between links of different chains
    # the elbow-opening step's own bounds (control.settings.ReactionSettings' elbow_opening_step_max and
    # elbow_opening_rotation_max; unbounded here): a step beyond them is cut to them on its straight path
    step_length_max: float = math.inf  # m, |(dx, dy)| of the step
    step_rotation_max: float = math.inf  # rad, |dphi| of the step

    def core(self) -> _core.Margins:
        """These limits as the core's struct (field by field)."""
        m = _core.Margins()
        for name, value in asdict(self).items():
            setattr(m, name, float(value))
        return m

    def with_room(self) -> Margins:
        """These limits tightened by room for the tracking error of a fast reaction (a target right at
        a limit trips the supervisor when the robot overshoots it): 90 % of the workspace, 3 deg
        more joint margin, 25 % more singularity distance, 1 cm more between chains; the step's
        bounds as they are."""
        room = _core.with_room(self.core())
        return Margins(**{name: getattr(room, name) for name in asdict(self)})


@dataclass
class OpeningStep:
    """The result: ``target`` None when no step within the limits opens the elbow."""

    target: np.ndarray | None  # (3,) platform pose
    opening: float  # rad, exact q_cl,i(target) - q_cl,i(now)
    link1_away: float  # rad, how far link 1 turns away from the object about its base joint (exact)
    notes: list[str] = field(default_factory=list)


def note_text(note: _core.Note) -> str:
    """What a note of the elbow opening or of a reaction plan says, for the log (without its time)."""
    if note.code == _core.NoteCode.OPENING_HALVED:
        why = VIOLATIONS[_core.Violation(note.i)]
        return f"elbow opening by {np.rad2deg(note.a):.2f} deg leaves the limits ({why}): halved"
    texts = {
        _core.NoteCode.NO_OPENING_INSIDE_LIMITS: "no elbow opening inside the limits",
        _core.NoteCode.NO_CHAIN_ORIENTATION_KEPT: "structure opening without a chain; orientation kept",
        _core.NoteCode.NO_CHAIN_RETRACTION: "elbow opening without a chain; retraction instead",
    }
    if note.code not in texts:
        raise InputError(f"note {note.code!r} is not one of the elbow opening's or a reaction plan's")
    return texts[note.code]


def min_norm_with_inequalities(rows: np.ndarray, rhs: np.ndarray, w: np.ndarray) -> np.ndarray | None:
    """argmin |dx|_W subject to rows dx >= rhs (rows (m, 3), m <= 8), by active-set enumeration; None
    if no subset of at most three constraints gives a feasible point."""
    rows, rhs = np.ascontiguousarray(rows, float), np.ascontiguousarray(rhs, float)
    if rows.ndim != 2 or rows.shape[1] != 3 or rhs.shape != (rows.shape[0],) or rows.shape[0] > _core.MAX_CONSTRAINTS:
        raise InputError(
            f"rows (m, 3) and rhs (m,) with m <= {_core.MAX_CONSTRAINTS}, got shapes {rows.shape} and {rhs.shape}"
        )
    return _core.min_norm_with_inequalities(rows, rhs, as_vector(w, 3, "w"))


def _state(robot: Robot, q: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q, x) checked: shapes, finite, closing the loops, away from a type-I singularity (the
    errors of robot.jacobian_q_x)."""
    q, x = as_vector(q, 9, "q"), as_vector(x, 3, "x")
    robot.jacobian_q_x(q, x)
    return q, x


def constraints(
    robot: Robot, q: np.ndarray, x: np.ndarray, chain: int, angle: float, clearance: float
) -> tuple[np.ndarray, np.ndarray]:
    """(rows (5, 3), rhs (5,)) of the linearised step at (q, x): the opening, then each link's face
    at each lever (module docstring)."""
    q, x = _state(robot, q, x)
    why, rows, rhs = _core.opening_constraints(robot.core, q, x, check_chain(chain), float(angle), float(clearance))
    if why != _core.Violation.NONE:
        raise InputError(f"no constraints of chain {chain} at x={x.tolist()}: {VIOLATIONS[why]}")
    return rows, rhs


def linear_step(
    robot: Robot, q: np.ndarray, x: np.ndarray, chain: int, angle: float, clearance: float, w: np.ndarray
) -> np.ndarray | None:
    """dx (3,) of the linearised problem at (q, x), or None if its constraints cannot all be met."""
    q, x = _state(robot, q, x)
    why, dx = _core.linear_step(
        robot.core, q, x, check_chain(chain), float(angle), float(clearance), as_vector(w, 3, "w")
    )
    if why == _core.Violation.NO_STEP:
        return None
    if why != _core.Violation.NONE:
        raise InputError(f"no linear step of chain {chain} at x={x.tolist()}: {VIOLATIONS[why]}")
    return dx


def within(robot: Robot, x: np.ndarray, m: Margins) -> str | None:
    """None when pose x is inside every limit of ``m``, else what it violates (the supervisor's
    measures, control.supervisor.check_state)."""
    why = _core.within(robot.core, as_vector(x, 3, "x"), m.core())
    return None if why == _core.Violation.NONE else VIOLATIONS[why]


def opening_step(
    robot: Robot,
    q: np.ndarray,
    x: np.ndarray,
    chain: int,
    angle: float,
    clearance: float,
    margins: Margins,
) -> OpeningStep:
    """The platform pose that opens chain ``chain``'s (1..3) clamping angle by at least ``angle``
    (rad > 0) from the configuration (q, x), each link's face between the levers moving off the
    object by at least ``clearance`` (m), on a straight path inside ``margins`` with
    room (``Margins.with_room``), cut to the margins' step bounds on that path (the first part of the
    same motion: it opens the elbow less)."""
    q, x = as_vector(q, 9, "q"), as_vector(x, 3, "x")
    angle = as_number(angle, "elbow opening angle (rad)", low=0, low_open=True)
    clearance = as_number(clearance, "elbow opening clearance (m)", low=0)
    step = _core.opening_step(robot.core, q, x, check_chain(chain), angle, clearance, margins.core())
    notes = [note_text(n) for n in step.notes]
    if not step.found:
        return OpeningStep(None, 0.0, 0.0, notes)
    return OpeningStep(step.target.copy(), float(step.opening), float(step.link1_away), notes)
