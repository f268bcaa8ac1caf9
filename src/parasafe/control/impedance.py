"""Cartesian impedance control in operational space, eq. (6), with factorization damping, eq. (7)."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..model.robot import ModelState

# A stiffness change is blended linearly over this time: the commanded force
# K(t) e stays continuous although K jumps (e.g. the softer reaction stiffness),
# and 10 ms is short against the ~30 ms a contact force needs to peak.
STIFFNESS_BLEND_S = 0.010

# D_d of eq. (7) and the symmetric square root it is built from (the core's)
factorization_damping = _core.factorization_damping
sqrtm_spd = _core.sqrtm_spd


def impedance_force(
    st: ModelState, K: np.ndarray, D_xi: np.ndarray, x_d: np.ndarray, xd_d: np.ndarray, xdd_d: np.ndarray
) -> np.ndarray:
    """F_m of eq. (6): c_x + g_x + M_x xdd_d + F_fr,x + K_d e_x + D_d e_x_dot (model quantities),
    with the pose error e_x = x_d - x, its orientation wrapped to (-pi, pi], and the factorization
    damping D_d of eq. (7)."""
    return _core.impedance_force(st.core, K, D_xi, x_d, xd_d, xdd_d)


def zero_g_force(st: ModelState, settle_time: float = 0.0) -> np.ndarray:
    """Zero-g mode, Algorithm 1 line 2: F_m = g_x; with ``settle_time`` > 0 (s) also the
    damping M_x / settle_time, under which a free platform's velocity decays as
    exp(-t / settle_time): the robot comes to rest instead of coasting on."""
    return _core.zero_g_force(st.core, settle_time)
