"""Kinematics of the planar 3-RRR parallel robot, paper Sec. II-A, eq. (1)-(3).

Conventions (DESIGN.md): chain i starts at the base joint A_i, its link 1 has
the absolute angle theta1 = psi_i + qa_i, link 2 has theta2 = theta1 + qp_i,
and the platform orientation is phi = theta2 + qc_i. The coupling joint is
C_i = P + R(phi) b_i, b_i the coupling joint in the platform frame.

All functions are vectorised over the three chains (arrays of shape (3,) or
(3, 2)) because at 1 kHz the cost of NumPy calls, not of arithmetic, dominates.
"""

from __future__ import annotations

import numpy as np

from ..errors import ConvergenceError, InputError, SingularityError, WorkspaceError
from .params import N_CHAINS, RobotParams

# A configuration is treated as numerically singular below these measures; the
# supervisor uses larger, physically chosen margins (see control.supervisor).
TYPE1_SINGULAR = 1e-6   # |sin qp_i|: leg stretched or folded
TYPE2_SINGULAR = 1e-6   # inverse condition number of the normalised reduced constraint Jacobian

FK_TOL = 1e-12          # m and rad, Newton step at convergence
FK_MAX_ITER = 10


def wrap(angle):
    """Angle(s) wrapped to (-pi, pi]."""
    return np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2.0 * np.pi)


def as_vector(value, n: int, name: str) -> np.ndarray:
    """``value`` as a finite float array of shape (n,), else ``InputError``."""
    try:
        a = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"{name} must be a numeric array of shape ({n},), got {value!r}") from None
    if a.shape != (n,):
        raise InputError(f"{name} must have shape ({n},), got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} must be finite, got {a.tolist()}")
    return a


def rot(phi: float) -> np.ndarray:
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def perp(v: np.ndarray) -> np.ndarray:
    """Rotate 2-vectors (..., 2) by +90 deg: d/dphi of R(phi) r equals perp(R(phi) r)."""
    return np.stack([-v[..., 1], v[..., 0]], axis=-1)


class ChainGeometry:
    """Per-chain constants of a robot, precomputed once (read-only arrays)."""

    def __init__(self, p: RobotParams):
        self.p = p
        self.A = p.base_joints                 # (3, 2)
        self.b = p.platform_joints_local       # (3, 2)
        self.psi = np.asarray(p.base_frame_angle)
        self.l1 = np.asarray(p.l1)
        self.l2 = np.asarray(p.l2)
        self.elbow = np.asarray(p.elbow)
        # Assembly mode: sign of det(d delta_red / d x) at the home pose x = 0. It changes only
        # across a type-II singularity; 0 = unknown (home pose unreachable, no check).
        try:
            x0 = np.zeros(3)
            _, d_dx, _ = reduced_constraints(self, inverse_kinematics(self, x0)[0::3], x0)
            self.assembly = float(np.sign(np.linalg.det(d_dx)))
        except (WorkspaceError, SingularityError):
            self.assembly = 0.0


class ChainState:
    """Angles, unit vectors and points of the three chains for one configuration."""

    __slots__ = ("qa", "qp", "qc", "th1", "th2", "u1", "u2", "n1", "n2", "B", "C", "Rb", "phi")

    def __init__(self, g: ChainGeometry, q: np.ndarray, phi: float):
        q3 = q.reshape(N_CHAINS, 3)
        self.qa, self.qp, self.qc = q3[:, 0], q3[:, 1], q3[:, 2]
        self.th1 = g.psi + self.qa
        self.th2 = self.th1 + self.qp
        c1, s1, c2, s2 = np.cos(self.th1), np.sin(self.th1), np.cos(self.th2), np.sin(self.th2)
        self.u1 = np.stack([c1, s1], axis=1)     # link 1 direction
        self.u2 = np.stack([c2, s2], axis=1)     # link 2 direction
        self.n1 = np.stack([-s1, c1], axis=1)    # d u1 / d theta1
        self.n2 = np.stack([-s2, c2], axis=1)
        self.B = g.A + g.l1[:, None] * self.u1   # elbows
        self.C = self.B + g.l2[:, None] * self.u2  # coupling joints by serial kinematics
        self.phi = phi
        c, s = np.cos(phi), np.sin(phi)
        self.Rb = np.stack([c * g.b[:, 0] - s * g.b[:, 1], s * g.b[:, 0] + c * g.b[:, 1]], axis=1)


def inverse_kinematics(g: ChainGeometry, x) -> np.ndarray:
    """Closed-form inverse kinematics for the working mode ``elbow``: x -> q (9,)."""
    x = as_vector(x, 3, "x")
    phi = x[2]
    c, s = np.cos(phi), np.sin(phi)
    Rb = np.stack([c * g.b[:, 0] - s * g.b[:, 1], s * g.b[:, 0] + c * g.b[:, 1]], axis=1)
    C = x[:2] + Rb
    d = C - g.A
    dist2 = np.einsum("ij,ij->i", d, d)
    cos_qp = (dist2 - g.l1**2 - g.l2**2) / (2.0 * g.l1 * g.l2)
    if np.any(np.abs(cos_qp) > 1.0):
        i = int(np.argmax(np.abs(cos_qp)))
        raise WorkspaceError(
            f"pose x={x.tolist()} is outside the workspace: chain {i + 1} cannot reach its coupling joint "
            f"(distance {np.sqrt(dist2[i]):.4f} m, reachable {abs(g.l1[i] - g.l2[i]):.4f}..{g.l1[i] + g.l2[i]:.4f} m)")
    qp = g.elbow * np.arccos(cos_qp)
    if np.any(np.abs(np.sin(qp)) < TYPE1_SINGULAR):
        i = int(np.argmin(np.abs(np.sin(qp))))
        raise SingularityError(f"pose x={x.tolist()} is a type-I singularity of chain {i + 1} (leg stretched or folded)")
    th1 = np.arctan2(d[:, 1], d[:, 0]) - np.arctan2(g.l2 * np.sin(qp), g.l1 + g.l2 * np.cos(qp))
    qa = wrap(th1 - g.psi)
    qc = wrap(phi - th1 - qp)
    return np.stack([qa, qp, qc], axis=1).reshape(-1)


def passive_from_pose(g: ChainGeometry, qa: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Full q (9,) from the active joints and the platform pose (both consistent)."""
    th1 = g.psi + qa
    B = g.A + g.l1[:, None] * np.stack([np.cos(th1), np.sin(th1)], axis=1)
    c, s = np.cos(x[2]), np.sin(x[2])
    C = x[:2] + np.stack([c * g.b[:, 0] - s * g.b[:, 1], s * g.b[:, 0] + c * g.b[:, 1]], axis=1)
    w = C - B
    th2 = np.arctan2(w[:, 1], w[:, 0])
    qp = wrap(th2 - th1)
    qc = wrap(x[2] - th2)
    return np.stack([qa, qp, qc], axis=1).reshape(-1)


def pose_from_points(g: ChainGeometry, C: np.ndarray) -> np.ndarray:
    """Platform pose that best maps the local coupling joints onto the points C (3, 2).

    Least-squares rigid fit in the plane (2-D Kabsch). Used to seed the forward
    kinematics from measured passive joints.
    """
    cb, cc = g.b.mean(axis=0), C.mean(axis=0)
    b0, c0 = g.b - cb, C - cc
    phi = np.arctan2(np.sum(b0[:, 0] * c0[:, 1] - b0[:, 1] * c0[:, 0]), np.sum(b0 * c0))
    return np.array([*(cc - rot(phi) @ cb), phi])


def reduced_constraints(g: ChainGeometry, qa: np.ndarray, x: np.ndarray):
    """delta_red(qa, x) = |C_i(x) - B_i(qa)|^2 - l2_i^2 and its derivatives w.r.t. x and qa.

    The passive joints are eliminated, which leaves one scalar constraint per chain.
    """
    th1 = g.psi + qa
    u1 = np.stack([np.cos(th1), np.sin(th1)], axis=1)
    B = g.A + g.l1[:, None] * u1
    c, s = np.cos(x[2]), np.sin(x[2])
    Rb = np.stack([c * g.b[:, 0] - s * g.b[:, 1], s * g.b[:, 0] + c * g.b[:, 1]], axis=1)
    w = x[:2] + Rb - B
    delta = np.einsum("ij,ij->i", w, w) - g.l2**2
    d_dx = 2.0 * np.column_stack([w, w[:, 1] * Rb[:, 0] - w[:, 0] * Rb[:, 1]])   # w . perp(Rb)
    d_dqa = -2.0 * g.l1 * (w[:, 1] * u1[:, 0] - w[:, 0] * u1[:, 1])               # -w . l1 n1
    return delta, d_dx, d_dqa


def forward_kinematics(g: ChainGeometry, qa, q_guess=None, x_guess=None) -> tuple[np.ndarray, np.ndarray, int]:
    """Newton-Raphson on the reduced constraints: qa -> (x, q, iterations).

    The seed is the rigid fit of the platform to the coupling joints computed
    serially from ``qa`` and the passive joints in ``q_guess`` (on the bench: the
    measured passive joints), else ``x_guess``, else the home pose x = 0.
    Raises ``ConvergenceError`` instead of returning a pose that does not close
    the loops or that lies in another assembly mode.
    """
    qa = as_vector(qa, 3, "qa")
    if q_guess is not None:
        qg = as_vector(q_guess, 9, "q_guess").reshape(N_CHAINS, 3)
        th1 = g.psi + qa
        th2 = th1 + qg[:, 1]
        C = (g.A + g.l1[:, None] * np.stack([np.cos(th1), np.sin(th1)], axis=1)
             + g.l2[:, None] * np.stack([np.cos(th2), np.sin(th2)], axis=1))
        x = pose_from_points(g, C)
    elif x_guess is not None:
        x = as_vector(x_guess, 3, "x_guess").copy()
    else:
        x = np.zeros(3)
    for it in range(1, FK_MAX_ITER + 1):
        delta, d_dx, _ = reduced_constraints(g, qa, x)
        try:
            step = np.linalg.solve(d_dx, delta)
        except np.linalg.LinAlgError:
            raise SingularityError(f"forward kinematics: type-II singular at x={x.tolist()}, qa={qa.tolist()}") from None
        x = x - step
        if np.max(np.abs(step)) < FK_TOL:
            break
    else:
        raise ConvergenceError(
            f"forward kinematics did not converge in {FK_MAX_ITER} iterations for qa={qa.tolist()} "
            f"(last step {np.max(np.abs(step)):.3e}); the guess is too far from the pose or the pose is unreachable")
    delta, d_dx, _ = reduced_constraints(g, qa, x)
    q = passive_from_pose(g, qa, x)
    if np.max(np.abs(delta)) > 1e-10 or np.any(np.sign(q[1::3]) != g.elbow):
        raise ConvergenceError(
            f"forward kinematics converged to a pose that is not in the working mode (qp={q[1::3].tolist()}, "
            f"residual {np.max(np.abs(delta)):.2e}) for qa={qa.tolist()}")
    if g.assembly and np.sign(np.linalg.det(d_dx)) != g.assembly:
        raise ConvergenceError(
            f"forward kinematics converged to another assembly mode (x={x.tolist()}, across a type-II "
            f"singularity from the home pose) for qa={qa.tolist()}")
    x[2] = float(wrap(x[2]))
    return x, q, it


def type1_measure(qp: np.ndarray) -> np.ndarray:
    """|sin qp_i| per chain: zero when leg i is stretched or folded (type-I, serial singularity)."""
    return np.abs(np.sin(qp))


def type2_measure(g: ChainGeometry, d_dx: np.ndarray) -> float:
    """Inverse condition number of the reduced constraint Jacobian with unit rows and the
    rotation column scaled by the platform radius: 0 at a type-II (parallel) singularity."""
    rows = d_dx / np.linalg.norm(d_dx[:, :2], axis=1, keepdims=True)
    rows = rows * np.array([1.0, 1.0, 1.0 / np.mean(g.b[:, 0] ** 2 + g.b[:, 1] ** 2) ** 0.5])
    sv = np.linalg.svd(rows, compute_uv=False)
    return float(sv[-1] / sv[0])


def jacobian_q_x(g: ChainGeometry, cs: ChainState) -> np.ndarray:
    """J_qx (9, 3) of eq. (1): q_dot = J_qx x_dot, in closed form per chain.

    Per chain: [a p] [qa_dot, qp_dot]^T = [I, perp(R b)] x_dot, with a = dC/dqa and
    p = dC/dqp; det [a p] = l1 l2 sin(qp) (type-I measure); qc_dot = phi_dot - qa_dot - qp_dot.
    """
    l1, l2 = g.l1[:, None], g.l2[:, None]
    p = l2 * cs.n2
    a = l1 * cs.n1 + p
    det = a[:, 0] * p[:, 1] - a[:, 1] * p[:, 0]
    if np.any(np.abs(det) < TYPE1_SINGULAR * (g.l1 * g.l2)):
        i = int(np.argmin(np.abs(det)))
        raise SingularityError(f"type-I singularity of chain {i + 1} (qp = {np.rad2deg(cs.qp[i]):.3f} deg)")
    J = np.empty((N_CHAINS, 3, 3))
    pRb = np.einsum("ij,ij->i", p, cs.Rb)
    aRb = np.einsum("ij,ij->i", a, cs.Rb)
    J[:, 0, 0], J[:, 0, 1], J[:, 0, 2] = p[:, 1] / det, -p[:, 0] / det, -pRb / det
    J[:, 1, 0], J[:, 1, 1], J[:, 1, 2] = -a[:, 1] / det, a[:, 0] / det, aRb / det
    J[:, 2, :] = -J[:, 0, :] - J[:, 1, :]
    J[:, 2, 2] += 1.0
    return J.reshape(9, 3)


def jacobian_q_x_dot(g: ChainGeometry, cs: ChainState, J: np.ndarray, xd: np.ndarray) -> np.ndarray:
    """Time derivative of J_qx along x_dot (9, 3): J_dot = G^-1 (H_dot - G_dot J_ap) per chain."""
    l1, l2 = g.l1[:, None], g.l2[:, None]
    J3 = J.reshape(N_CHAINS, 3, 3)
    qd = J3 @ xd                              # (3, 3): qa_dot, qp_dot, qc_dot per chain
    th1d, th2d = qd[:, 0], qd[:, 0] + qd[:, 1]
    p = l2 * cs.n2
    a = l1 * cs.n1 + p
    pd = -l2 * cs.u2 * th2d[:, None]
    ad = -l1 * cs.u1 * th1d[:, None] + pd
    det = a[:, 0] * p[:, 1] - a[:, 1] * p[:, 0]
    # rhs = H_dot - G_dot J_ap, H_dot = [0, 0, -R b phi_dot] (2x3 per chain)
    Jap = J3[:, :2, :]
    rhs = -(ad[:, :, None] * Jap[:, 0:1, :] + pd[:, :, None] * Jap[:, 1:2, :])
    rhs[:, :, 2] -= cs.Rb * xd[2]
    Jd = np.empty((N_CHAINS, 3, 3))
    Jd[:, 0, :] = (p[:, 1:2] * rhs[:, 0, :] - p[:, 0:1] * rhs[:, 1, :]) / det[:, None]
    Jd[:, 1, :] = (-a[:, 1:2] * rhs[:, 0, :] + a[:, 0:1] * rhs[:, 1, :]) / det[:, None]
    Jd[:, 2, :] = -Jd[:, 0, :] - Jd[:, 1, :]
    return Jd.reshape(9, 3)


def jacobian_x_qa(g: ChainGeometry, qa: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, float]:
    """J_xqa (3, 3) of eq. (2) from the reduced constraints, and the type-II measure."""
    _, d_dx, d_dqa = reduced_constraints(g, qa, x)
    measure = type2_measure(g, d_dx)
    if measure < TYPE2_SINGULAR:
        raise SingularityError(f"type-II singularity at x={x.tolist()} (measure {measure:.2e})")
    return -np.linalg.solve(d_dx, np.diag(d_dqa)), measure


def link_point(g: ChainGeometry, cs: ChainState, chain: int, link: int, s: float) -> np.ndarray:
    """Point at fraction s of link ``link`` (1 or 2) of ``chain`` (1..3), s = 0 at its proximal joint."""
    k = chain - 1
    if link == 1:
        return g.A[k] + s * g.l1[k] * cs.u1[k]
    return cs.B[k] + s * g.l2[k] * cs.u2[k]


def link_point_jacobian_q(g: ChainGeometry, cs: ChainState, chain: int, link: int, s: float) -> np.ndarray:
    """d(point)/d(qa_i, qp_i) (2, 2) of a point on a link of chain i (the point ignores qc_i)."""
    k = chain - 1
    if link == 1:
        return np.column_stack([s * g.l1[k] * cs.n1[k], np.zeros(2)])
    d_qp = s * g.l2[k] * cs.n2[k]
    return np.column_stack([g.l1[k] * cs.n1[k] + d_qp, d_qp])


def check_chain_link(chain, link, s) -> tuple[int, int, float]:
    if chain not in (1, 2, 3):
        raise InputError(f"chain must be 1, 2 or 3, got {chain!r}")
    if link not in (1, 2):
        raise InputError(f"link must be 1 or 2, got {link!r}")
    try:
        s = float(s)
    except (TypeError, ValueError):
        raise InputError(f"s must be a number in [0, 1], got {s!r}") from None
    if not 0.0 <= s <= 1.0:
        raise InputError(f"s must be in [0, 1], got {s!r}")
    return int(chain), int(link), s
