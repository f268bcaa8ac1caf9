"""The plane's small helpers: rotation, the angle wrap, the point-segment distance. The formulas
are the compiled core's (``parasafe._core``); conventions in docs/design.md."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from .. import _core


def wrap(angle: ArrayLike) -> np.ndarray | float:
    """Angle(s) in rad wrapped to (-pi, pi] (a float for a scalar, else an array)."""
    a = np.asarray(angle, dtype=float)
    if not a.ndim:
        return _core.wrap_angle(float(a))
    return np.array([_core.wrap_angle(float(v)) for v in a.reshape(-1)]).reshape(a.shape)


def rot(phi: float) -> np.ndarray:
    """(2, 2) rotation by phi (rad)."""
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def point_segment_distance(p: ArrayLike, a: ArrayLike, b: ArrayLike) -> float:
    """m, distance from the point p (2,) to the segment from a (2,) to b (2,), a != b."""
    p, a, b = (np.asarray(v, dtype=float) for v in (p, a, b))
    return float(_core.point_segment_distance(p, a, b))
