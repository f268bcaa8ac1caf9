"""Operational-space dynamics, eq. (4), by the subsystem method.

Each leg is a serial two-link chain in (qa_i, qp_i) whose coupling joint is
massless; the platform is a rigid body in x = [x, y, phi]. With the leg joint
velocities q_i_dot = J_i x_dot (J_i: the qa_i, qp_i rows of J_qx), the
kinetic energy gives

    M_x = M_P + sum_i J_i^T M_i J_i
    C_x = sum_i J_i^T (M_i J_i_dot + C_i J_i)      (so that dM_x/dt = C_x + C_x^T)
    g_x = g_P + sum_i J_i^T g_i
    F_fr,x = J_qx^T tau_fr                          (active and passive joints)

where C_i is the Christoffel-form Coriolis matrix of the leg (dM_i/dt = C_i + C_i^T).
"""

from __future__ import annotations

import numpy as np

from .kinematics import ChainGeometry, ChainState
from .params import N_CHAINS, RobotParams

# Coulomb friction in the model uses tanh(qd / v) instead of sign(qd): the
# measured velocity is noisy around zero and a discontinuous compensation would
# chatter. 0.02 rad/s is below the joint speeds of any task motion here.
COULOMB_SMOOTHING = 0.02  # rad/s


class LegInertia:
    """Constant inertia terms of the three two-link legs (vectorised)."""

    def __init__(self, p: RobotParams):
        self.m1, self.m2 = np.asarray(p.m1), np.asarray(p.m2)
        self.c1, self.c2 = np.asarray(p.c1), np.asarray(p.c2)
        l1 = np.asarray(p.l1)
        # M_i = [[a + 2 b cos qp, d + b cos qp], [d + b cos qp, d]]
        self.a = p.i1 + self.m1 * self.c1**2 + p.i2 + self.m2 * (l1**2 + self.c2**2)
        self.b = self.m2 * l1 * self.c2
        self.d = p.i2 + self.m2 * self.c2**2
        self.l1 = l1
        self.m_platform = p.m_platform
        self.M_platform = np.diag([p.m_platform, p.m_platform, p.i_platform])
        self.g_plane = np.asarray(p.gravity)[:2]
        self.fv = np.stack([p.active_viscous, p.passive_viscous], axis=1)   # (3, 2)
        self.fc = np.stack([p.active_coulomb, p.passive_coulomb], axis=1)


def leg_mass(L: LegInertia, qp: np.ndarray) -> np.ndarray:
    """(3, 2, 2) joint-space inertia of each leg."""
    bc = L.b * np.cos(qp)
    M = np.empty((N_CHAINS, 2, 2))
    M[:, 0, 0] = L.a + 2.0 * bc
    M[:, 0, 1] = M[:, 1, 0] = L.d + bc
    M[:, 1, 1] = L.d
    return M


def leg_coriolis(L: LegInertia, qp: np.ndarray, qad: np.ndarray, qpd: np.ndarray) -> np.ndarray:
    """(3, 2, 2) Christoffel-form Coriolis matrix of each leg."""
    h = -L.b * np.sin(qp)
    C = np.empty((N_CHAINS, 2, 2))
    C[:, 0, 0] = h * qpd
    C[:, 0, 1] = h * (qad + qpd)
    C[:, 1, 0] = -h * qad
    C[:, 1, 1] = 0.0
    return C


def leg_rows(J: np.ndarray) -> np.ndarray:
    """(3, 2, 3): the qa_i, qp_i rows of J_qx for each chain."""
    return J.reshape(N_CHAINS, 3, 3)[:, :2, :]


def mass_matrix(L: LegInertia, cs: ChainState, J: np.ndarray) -> np.ndarray:
    Ji = leg_rows(J)
    Mi = leg_mass(L, cs.qp)
    return L.M_platform + np.einsum("kia,kij,kjb->ab", Ji, Mi, Ji)


def coriolis_matrix(L: LegInertia, cs: ChainState, J: np.ndarray, Jd: np.ndarray, xd: np.ndarray) -> np.ndarray:
    Ji, Jdi = leg_rows(J), leg_rows(Jd)
    qd = Ji @ xd                                   # (3, 2)
    Mi = leg_mass(L, cs.qp)
    Ci = leg_coriolis(L, cs.qp, qd[:, 0], qd[:, 1])
    return np.einsum("kia,kib->ab", Ji, Mi @ Jdi + Ci @ Ji)


def gravity(L: LegInertia, g: ChainGeometry, cs: ChainState, J: np.ndarray) -> np.ndarray:
    """g_x (3,): derivative of the potential energy w.r.t. x (zero on the horizontal bench)."""
    gv = L.g_plane
    # dU/dqa = -(m1 c1 n1 + m2 (l1 n1 + c2 n2)) . g ; dU/dqp = -m2 c2 n2 . g
    n1g, n2g = cs.n1 @ gv, cs.n2 @ gv
    g_leg = np.stack([-(L.m1 * L.c1 + L.m2 * L.l1) * n1g - L.m2 * L.c2 * n2g, -L.m2 * L.c2 * n2g], axis=1)
    g_platform = np.array([-L.m_platform * gv[0], -L.m_platform * gv[1], 0.0])
    return g_platform + np.einsum("kia,ki->a", leg_rows(J), g_leg)


def joint_friction(L: LegInertia, qd_leg: np.ndarray, smoothing: float = COULOMB_SMOOTHING) -> np.ndarray:
    """(3, 2) friction torques at (qa_i, qp_i): viscous + smoothed Coulomb."""
    return L.fv * qd_leg + L.fc * np.tanh(qd_leg / smoothing)


def friction(L: LegInertia, J: np.ndarray, xd: np.ndarray, smoothing: float = COULOMB_SMOOTHING) -> np.ndarray:
    """F_fr,x = J_qx^T tau_fr (3,), with the joint velocities of x_dot."""
    Ji = leg_rows(J)
    return np.einsum("kia,ki->a", Ji, joint_friction(L, Ji @ xd, smoothing))
