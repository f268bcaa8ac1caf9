"""What physics allows in an impact: reflected mass, the passive spring-mass peak, and the peak when
the motors brake after a detection delay (the frontier any detector and reaction can reach).

1-D model along the contact normal: the robot's reflected mass m at the contact point meets a
spring k (the obstacle, or the body region) at speed v. Without a reaction the force peaks at
v sqrt(k m) a quarter period (pi/2) sqrt(m/k) after the touch (docs/design.md, "Contact physics").
If after a delay t_b the motors add a constant braking force F_b along the normal, the peak
follows in closed form (``braked_peak_force``). The impedance controller's own spring is small
against the obstacle's (2 vs 10-75 N/mm) and left out: the bound is what braking alone can do.
"""

from __future__ import annotations

import math

import numpy as np

from ..errors import InputError


def reflected_mass(M_x: np.ndarray, J_c: np.ndarray, n: np.ndarray) -> float:
    """kg, the robot's mass seen at a contact point along the unit normal ``n`` (2,):
    1 / (n^T J_c M_x^-1 J_c^T n), with J_c (2, 3) the contact point's Jacobian of eq. (3b)
    (for a platform point: ``Robot.platform_point_jacobian``)."""
    n = np.asarray(n, float)
    if n.shape != (2,) or not np.isclose(np.linalg.norm(n), 1.0):
        raise InputError(f"n must be a unit vector (2,), got {n.tolist()}")
    g = J_c.T @ n
    return float(1.0 / (g @ np.linalg.solve(M_x, g)))


def passive_peak_force(v: float, k: float, m: float) -> float:
    """N, the first peak of an undamped spring-mass impact without any reaction: v sqrt(k m)."""
    return float(v * math.sqrt(k * m))


def quarter_period(k: float, m: float) -> float:
    """s, from the touch to the passive peak: (pi/2) sqrt(m / k)."""
    return float(0.5 * math.pi * math.sqrt(m / k))


def braking_force_limit(
    J_xqa: np.ndarray, J_c: np.ndarray, n: np.ndarray, torque_limit: float, tau_now: np.ndarray | None = None
) -> float:
    """N, the largest braking force f >= 0 the motors can apply at the contact point along ``n``
    (n: unit (2,), from the obstacle towards the robot, the direction of the contact force on the
    robot) on top of the torques ``tau_now``: the wrench J_c^T n f needs tau = J_xqa^T J_c^T n f
    (eq. 5b, virtual work), and every |tau_i| <= torque_limit."""
    per_newton = J_xqa.T @ (J_c.T @ np.asarray(n, float))
    tau0 = np.zeros(3) if tau_now is None else np.asarray(tau_now, float)
    # for f >= 0: |tau0_i + per_newton_i f| <= limit  ->  f <= (limit - sign(p_i) tau0_i) / |p_i|
    room = [(torque_limit - np.sign(p) * t0) / abs(p) for p, t0 in zip(per_newton, tau0) if abs(p) > 1e-12]
    return float(max(0.0, min(room))) if room else math.inf


def braked_peak_force(v: float, k: float, m: float, t_brake: float, F_brake: float) -> float:
    """N, the peak spring force of the 1-D impact when a constant braking force ``F_brake`` acts
    from ``t_brake`` s after the touch on. Before: x = (v/w) sin(w t), w = sqrt(k/m). After: the
    motion about the shifted rest point -F_b/k has amplitude sqrt((x_b + F_b/k)^2 + (v_b/w)^2),
    so x_max = that amplitude - F_b/k. A brake that comes after the passive peak changes nothing."""
    if min(v, k, m) <= 0 or t_brake < 0 or F_brake < 0:
        raise InputError(f"need v, k, m > 0 and t_brake, F_brake >= 0, got {v}, {k}, {m}, {t_brake}, {F_brake}")
    w = math.sqrt(k / m)
    if w * t_brake >= 0.5 * math.pi:
        return passive_peak_force(v, k, m)
    x_b, v_b = v / w * math.sin(w * t_brake), v * math.cos(w * t_brake)
    shift = F_brake / k
    return float(k * (math.hypot(x_b + shift, v_b / w) - shift))
