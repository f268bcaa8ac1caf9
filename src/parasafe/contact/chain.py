"""Per-chain hypotheses: which chain's links could a contact wrench come from, and what does it load.

A contact anywhere on chain i's links (link 1 or link 2, one force or a squeeze of both) acts on
the chain's own joints only: generalized forces tau_a,i on the active joint qa_i and tau_p,i on
the passive elbow qp_i (the coupling joint qc_i is passive and carries no moment). By virtual work
through q = J_qx x (eq. 1) it reaches the platform as

    F = tau_a,i J_qx[qa_i, :] + tau_p,i J_qx[qp_i, :],                       (*)

a two-dimensional set of wrenches: exactly the forces whose line of action passes through the
coupling joint C_i (this is why d_i = 0 in eq. (16)). Given the estimate F^ = [f_x, f_y, m_z],
the hypothesis "F^ comes from chain i" is solved by least squares with the two force rows of (*)
fitted exactly (they determine (tau_a,i, tau_p,i) uniquely away from chain i's type-I
singularity) and the moment row left as the residual:

    residual_i = m^_z - (tau_a,i a_i + tau_p,i p_i)_phi  =  m^_z - (C_i - x_t) x f^,

the moment of F^ about C_i (Nm): zero for a wrench through C_i, |f^| d_i otherwise. A small
residual on chain i and a large one on the others names the chain; a platform contact whose line
of action misses every coupling joint leaves a residual on every chain.

tau_p,i is the elbow (clamping) torque. An object squeezed in the elbow pushes link 2 to open the
elbow: tau_p,i has the sign of -sgn(sin qp_i) (qp_i grows as the elbow closes for elbow = +1), and
a squeeze of F newton at a lever l from the elbow along link 2 gives |tau_p,i| = F l. The
quasi-static detection path (control.squeeze) and the chain-frame classifier features below use
these quantities; they are computed here once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import _core
from ..model.robot import Robot
from ..model.validation import as_vector


@dataclass(frozen=True)
class ChainHypotheses:
    """Per chain i (index i - 1), the explanation of one wrench by chain i's joints (SI units)."""

    tau_active: np.ndarray  # (3,) Nm, tau_a,i
    tau_elbow: np.ndarray  # (3,) Nm, tau_p,i: the elbow (clamping) torque
    residual: np.ndarray  # (3,) Nm, moment of F about C_i: what chain i cannot explain
    force: np.ndarray  # (2,) N, the force part f of F (the force through C_i under every hypothesis)

    def distance(self) -> np.ndarray:
        """(3,) m, |residual_i| / |f|: the distance of the line of action from C_i (eq. 16's d_i)."""
        f = float(np.hypot(self.force[0], self.force[1]))
        return np.abs(self.residual) / f if f > 0 else np.full(3, np.inf)

    def opening_torque(self, qp: np.ndarray) -> np.ndarray:
        """(3,) Nm, -sgn(sin qp_i) tau_p,i: positive when the wrench pushes chain i's elbow open, as
        an object squeezed in it does (qp (3,) the elbow angles)."""
        return -np.sign(np.sin(np.asarray(qp, float))) * self.tau_elbow


def chain_hypotheses(J_qx: np.ndarray, F: np.ndarray) -> ChainHypotheses:
    """Solve F = tau_a,i J_qx[qa_i] + tau_p,i J_qx[qp_i] for every chain (see the module docstring):
    the force rows exactly, the moment row as the residual. J_qx (9, 3) of eq. (1), F (3,)
    [N, N, Nm]. A chain at its type-I singularity gets NaN torques and an infinite residual."""
    F = np.asarray(F, dtype=float)
    tau_a, tau_p, res = _core.chain_hypotheses(np.asarray(J_qx, dtype=float), F)
    return ChainHypotheses(tau_a, tau_p, res, F[:2].copy())


# Features in each chain's own frame, for the classifiers (contact.features adds them): the core's
# names of chain 1's, without the chain number
CHAIN_FEATURE_NAMES: tuple[str, ...] = tuple(
    str(name).removesuffix("_1")
    for name in _core.FEATURE_NAMES[_core.CHAIN_FRAMES_AT : _core.CHAIN_FRAMES_AT + _core.CHAIN_FEATURES]
)


def chain_frame_features(
    robot: Robot, F: np.ndarray, q: np.ndarray, x: np.ndarray, J_qx: np.ndarray | None = None
) -> np.ndarray:
    """(3, 5) per chain i, named by CHAIN_FEATURE_NAMES: the force f of F expressed in chain i's
    link-2 frame (along link 2 from the elbow to C_i, and normal to it, signed so that
    f_normal > 0 turns link 2 about the elbow to open it), tau_a,i, the
    opening torque -sgn(sin qp_i) tau_p,i, and the residual moment about C_i (N, N, Nm, Nm, Nm).
    A chain at its type-I singularity has NaN torques and an infinite residual.

    Why these: under the hypothesis of chain i a contact on its links reaches the platform as a
    force through C_i; in the world frame its direction changes with the configuration, in link 2's
    frame it does not (a force on link 1 travels along link 2, a squeeze adds a normal part), and
    the torques and the residual are the physical quantities the quasi-static path thresholds.
    ``J_qx`` (9, 3) at (q, x), if the caller has it. Computed by the compiled core
    (src/core/include/parasafe/features.hpp)."""
    q = as_vector(q, 9, "q")
    J = robot.jacobian_q_x(q, x) if J_qx is None else np.ascontiguousarray(J_qx, float)
    return _core.chain_frame_features(robot.core, q, J, np.ascontiguousarray(F, float))
