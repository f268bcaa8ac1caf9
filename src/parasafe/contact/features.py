"""The classifiers' inputs (Algorithm 1, lines 9-13), computed in one place for the planner and the
data set generator alike."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..model.robot import Robot
from ..model.validation import as_vector

# The classifiers' inputs, computed once (by the compiled core, src/core/include/parasafe/features.hpp)
# for the planner (Algorithm 1, lines 9-13), the data set generator and training alike, in the
# order of FEATURE_NAMES. The first six are the paper's (F_ext and d of eq. (16)); the others are
# physically motivated (see contact_features). A feature set names the inputs of each network
# (FEATURE_SETS); a model reads the columns it was trained on.
FEATURE_NAMES: tuple[str, ...] = tuple(str(n) for n in _core.FEATURE_NAMES)
_FRAMES, _NEAREST, _CLOSING = int(_core.CHAIN_FRAMES_AT), int(_core.NEAREST_AT), int(_core.CLOSING_AT)
PAPER_FEATURES = FEATURE_NAMES[:6]
EXTRA_FEATURES = FEATURE_NAMES[6:_FRAMES]  # cos_link2, sin_link2
# contact.chain.chain_frame_features, chain by chain: f_axial_1, f_normal_1, ..., residual_3
CHAIN_FEATURES = FEATURE_NAMES[_FRAMES:_NEAREST]
# the same five of the chain whose coupling joint is nearest the line of action (argmin d, the
# chain of the link-2 angle): the hypothesis the contact most likely is, in that chain's frame
NEAREST_FEATURES = FEATURE_NAMES[_NEAREST:_CLOSING]
# how fast that chain's elbow closes (rad/s, > 0 closing): a hand is clamped only by an elbow that closes on it
MOTION_FEATURES = FEATURE_NAMES[_CLOSING:]
FEATURE_SETS: dict[str, dict[str, tuple[str, ...]]] = {
    "paper": {"clamping": PAPER_FEATURES, "chain": PAPER_FEATURES},
    "extended": {"clamping": PAPER_FEATURES + EXTRA_FEATURES, "chain": PAPER_FEATURES},
    # every chain's frame, to both networks
    "chain_frames": {"clamping": PAPER_FEATURES + CHAIN_FEATURES, "chain": PAPER_FEATURES + CHAIN_FEATURES},
    # the nearest chain's frame to the collision/clamping network (the chain network: d names the chain)
    "nearest_chain": {"clamping": PAPER_FEATURES + EXTRA_FEATURES + NEAREST_FEATURES, "chain": PAPER_FEATURES},
    # and how fast its elbow closes; the chain network with every chain's frame (each chain's
    # residual moment says how well a force through its coupling joint explains the estimate)
    "closing": {
        "clamping": PAPER_FEATURES + EXTRA_FEATURES + NEAREST_FEATURES + MOTION_FEATURES,
        "chain": PAPER_FEATURES + CHAIN_FEATURES,
    },
}


def contact_features(
    robot: Robot, F_ext: np.ndarray, q: np.ndarray, x: np.ndarray, xd: np.ndarray | None = None
) -> np.ndarray:
    """The classifiers' input vector, named by FEATURE_NAMES:

    - [0:3] F_ext = [f_x, f_y, m_z], the estimated wrench;
    - [3:6] d, the distances of the coupling joints from its line of action, eq. (16); the
            coupling joints come from the serial forward kinematics of each chain (line 11);
    - [6:8] cos and sin of the angle from link 2 (elbow -> coupling joint) of the chain whose
            coupling joint is nearest the line of action (argmin d) to the force direction n_f;
    - [8:23] per chain i = 1, 2, 3, ``contact.chain.chain_frame_features``: the force through C_i
            in link 2's frame (axial, normal), tau_a,i, the elbow-opening torque and the residual
            moment about C_i (N, N, Nm, Nm, Nm);
    - [23:28] the same five of the chain nearest the line of action (argmin d);
    - [28] how fast that chain's clamping angle closes, -d q_cl,i/dt = -(d q_cl,i/d x) xd (rad/s)
            with the platform velocity ``xd`` (m/s, m/s, rad/s; None: at rest). A hand in the
            elbow is clamped only while the elbow closes on it; a link can hit an obstacle in any
            motion.

    Why the angle and the chain frame: a contact anywhere on chain i reaches the platform through
    its passive coupling joint, so its line of action passes through that joint (d_i = 0) and only
    its direction and the torques it puts on the chain's joints are left to tell the contacts
    apart. A force on link 1 is held by the motor and reaches the platform along link 2; a squeeze
    of the elbow adds a moment on the passive joint, which link 2 passes on perpendicular to
    itself. In the world frame that direction changes with the configuration; relative to link 2
    it does not.

    A chain at its type-I singularity has no hypothesis (NaN torques, infinite residual): its
    entries are zeros, "no information", so that a network never sees a non-finite input (the
    supervisor keeps the robot away from there anyway).

    The planner passes the whole vector to ``Classifier.classify``; a model picks the entries it
    was trained on (FEATURE_SETS).
    """
    # robot.jacobian_q_x checks that q and x close the loops (and raises at a type-I singularity)
    q, x = as_vector(q, 9, "q"), as_vector(x, 3, "x")
    J = robot.jacobian_q_x(q, x)
    v = np.zeros(3) if xd is None else np.ascontiguousarray(xd, float)
    z = _core.contact_features(robot.core, q, x, J, np.ascontiguousarray(F_ext, float), v)
    if xd is None:
        z[-1] = 0.0
    return z
