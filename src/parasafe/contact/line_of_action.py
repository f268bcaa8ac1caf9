"""Line of action of the estimated wrench and the quantities derived from it, eq. (12)-(16), (20):
the compiled core's (src/core/include/parasafe/line_of_action.hpp), for arrays.

Sign convention (stated once, here): the estimated F_ext = [f_x, f_y, m_z] is
the wrench the ENVIRONMENT exerts ON THE ROBOT, expressed at the platform
origin. A robot pressing into an obstacle is pushed back, so f points away
from the obstacle and a retraction along +n_f moves away from it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _core

F_MIN: float = _core.F_MIN  # N: below this the direction of f is undefined


def _first(v: ArrayLike, n: int) -> np.ndarray:
    """The first n entries of v as a contiguous float array."""
    return np.ascontiguousarray(np.asarray(v, float).reshape(-1)[:n])


def skew(v: np.ndarray) -> np.ndarray:
    """S(v) with S(v) w = v x w (3-vectors)."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def minimal_lever(f: np.ndarray, m: float) -> np.ndarray:
    """r_mP,LoA (2,) of eq. (13): the shortest lever from the platform origin to the line of action.

    Eq. (13) is r = (S^T(f))^+ m with m = S^T(f) r. For f != 0 the Moore-Penrose
    solution of r x f = m is r = (f x m) / |f|^2 (the component of r along f is
    free and the pseudo-inverse sets it to zero); in the plane, with m = m_z e_z,
    that is m_z [f_y, -f_x] / |f|^2 (zero when |f| < F_MIN). tests/test_line_of_action.py
    checks it against numpy's pinv.
    """
    return _core.minimal_lever(_first(f, 2), float(m))


def direction(f: np.ndarray) -> np.ndarray:
    """n_f = f / |f| (2,), eq. (14); zero when f vanishes."""
    return _core.direction(_first(f, 2))


def line_of_action(F_ext: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(r_mP,LoA, n_f) of the planar wrench F_ext = [f_x, f_y, m_z]: the LoA is r + lambda n_f."""
    F = _first(F_ext, 3)
    return minimal_lever(F[:2], float(F[2])), direction(F[:2])


def coupling_distances(F_ext: np.ndarray, x: np.ndarray, r_cJ: np.ndarray) -> np.ndarray:
    """d (3,) of eq. (16): distance of each coupling joint r_cJi (world, (3, 2)) from the line of action.

    The lever of eq. (13) starts at the platform origin, so the coupling joints are
    taken relative to it: d_i = |(r_cJi - x_t - r_mP,LoA) x n_f|.
    """
    pose = np.zeros(3)
    pose[:2] = _first(x, 2)
    return _core.coupling_distances(_first(F_ext, 3), pose, np.ascontiguousarray(r_cJ, float))


def retraction_target(x: np.ndarray, F_ext: np.ndarray, distance: float) -> np.ndarray:
    """Eq. (15): the new platform position x_t + d_react n_f (2,)."""
    pose = np.zeros(3)
    pose[:2] = _first(x, 2)
    return _core.retraction_target(pose, _first(F_ext, 3), float(distance))


def opening_target(phi: float, dqp_dphi: float, gamma: float) -> float:
    """Eq. (20): phi - sgn(d qp_i / d phi) |gamma|, which opens the clamping angle pi - qp_i."""
    return float(_core.opening_target(float(phi), float(dqp_dphi), float(gamma)))
