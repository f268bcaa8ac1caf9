"""The clamping angle of a chain and how the platform pose moves it (paper Sec. III-D).

The clamping angle of chain i is q_cl,i = pi - qp_i (paper Sec. III-D, Fig. 4b). Its gradient with
respect to the platform coordinates is minus the qp_i row of J_qx (eq. 1); eq. (20) uses only its phi
entry. Computed by the compiled core (src/core/include/parasafe/features.hpp).
"""

from __future__ import annotations

import numpy as np

from .. import _core
from ..model.validation import check_chain


def clamping_angle_gradient(J_qx: np.ndarray, chain: int) -> np.ndarray:
    """(3,) d q_cl,i / d x for chain ``chain`` (1..3): [per m, per m, per rad]."""
    return _core.clamping_angle_gradient(np.ascontiguousarray(J_qx, float), check_chain(chain))


def elbow_angle_rate(J_qx: np.ndarray, chain: int) -> float:
    """d qp_i / d phi with the platform position held: the quantity of eq. (20)."""
    return float(_core.elbow_angle_rate(np.ascontiguousarray(J_qx, float), check_chain(chain)))
