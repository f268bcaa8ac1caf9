"""What physics allows at a run's first contact: the passive peak and the frontier braking can reach.

One place for the bound that `parasafe reproduce`, `parasafe estimators` and the clamping study
set next to every measured force (``contact_bounds``): ``contact.impact``'s 1-D model along the
contact normal at the touched point of a run's log (for a clamped object each link's touch of its
pad, at the first touch and at the squeeze's onset: a clamping's first peak can come at either).
The impact's mass is the robot's reflected mass m_R there in series with a held region's effective
mass m_H, mu = (1/m_R + 1/m_H)^-1 (ISO/TS 15066 Annex A.3.2; m_R on a fixed mount), on the
obstacle's spring k. Passive peak: v sqrt(k mu), a quarter period after the touch, if nothing
reacts. Braked peak: the motors brake with every newton-metre they have left from the measured
detection on; for a held region the brake acts on the robot only, so the relative coordinate
x = x_R - x_H sees mu x'' = -k x - F_b mu / m_R. The arm holding the region (1 N/mm against
40-75 N/mm) is left out, as in Annex A.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any

import numpy as np

from ..contact.impact import braked_peak_force, braking_force_limit, passive_peak_force, quarter_period, reflected_mass
from ..contact.iso_ts_15066 import reduced_mass
from ..model.robot import Robot
from ..sim.obstacles import Obstacle
from ..sim.runner import CONTACT_EPS_N, point_jacobian


@dataclass(frozen=True)
class ContactBounds:
    """What physics allows at a run's first contact (``contact_bounds``); every field None without
    a contact."""

    bound_body: str | None = None  # the robot body of the bounding touch
    approach_speed_m_s: float | None = None  # m/s, the touched point's speed along the contact normal
    reflected_mass_kg: float | None = None  # kg, m_R there
    impact_mass_kg: float | None = None  # kg, mu = (1/m_R + 1/m_H)^-1 (m_R on a fixed mount)
    quarter_period_ms: float | None = None  # ms, touch to the passive peak
    passive_peak_N: float | None = None  # N, v sqrt(k mu)
    brake_force_N: float | None = None  # N, the largest braking force of the motors at the point, along the normal
    braked_peak_N: float | None = None  # N, the peak with that brake from the detection on (None: not detected)

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


BOUND_KEYS = tuple(f.name for f in fields(ContactBounds))  # the columns a table of runs gives them


def _candidates(robot: Robot, obstacle: Obstacle, log: dict) -> list[tuple[int, str, np.ndarray, np.ndarray]]:
    """(sample, body, point's Jacobian J_c (2, 3), unit normal n of the force on the robot) of each
    touch that can set the first peak."""
    t_f = log["f_contact"].max(axis=1) if log["f_contact"].ndim == 2 else log["f_contact"]
    if not np.any(t_f > CONTACT_EPS_N):
        return []
    if obstacle.kind != "clamping":
        n_obstacle = np.asarray(log["contact_normal"], float)  # the force's direction on the obstacle
        if not np.all(np.isfinite(n_obstacle)):
            return []
        k0 = int(np.argmax(t_f > CONTACT_EPS_N))
        body = str(log["contact_body"])
        J_c = point_jacobian(robot, log["x"][k0], body, np.asarray(log["contact_point"], float))
        return [(k0, body, J_c, -n_obstacle)]
    # a clamped object: each link against its pad, at the first touch and at the squeeze's onset
    sq = log["squeeze"][:, 0]
    instants = sorted({int(np.argmax(a > CONTACT_EPS_N)) for a in (t_f, sq) if np.any(a > CONTACT_EPS_N)})
    centre = np.asarray(obstacle.position, float)
    out = []
    for k in instants:
        for link, d in zip((1, 2), obstacle.pad_directions or ()):
            d = np.asarray(d, float)  # from the object's centre towards the link: the force on the link
            body = f"chain{obstacle.chain}_link{link}"
            out.append((k, body, point_jacobian(robot, log["x"][k], body, centre + obstacle.radius * d), d))
    return out


def braked_relative_peak(v: float, k: float, m_R: float, m_H: float, t_brake: float, F_brake: float) -> float:
    """N, the peak spring force when the robot (mass m_R, kg) meets a spring k (N/m) on a free mass m_H
    (kg; ``math.inf``: a fixed mount) at speed v (m/s), and a constant force F_brake (N) brakes the robot
    alone from t_brake (s) after the touch on: the relative coordinate is a spring-mass of the reduced
    mass mu braked by F_brake mu / m_R (module docstring; ``contact.impact.braked_peak_force``)."""
    mu = reduced_mass(m_R, m_H)
    return braked_peak_force(v, k, mu, t_brake, F_brake * mu / m_R)


def contact_bounds(
    robot: Robot, obstacle: Obstacle | None, log: dict, detection_s: float | None = None
) -> ContactBounds:
    """The physics bounds of a run's first contact (module docstring).

    ``robot``: the twin's true robot (``Twin.robot``, or ``Robot(experiments.build.robot_models(sc)[0])``);
    ``obstacle``: the obstacle as built (its spring, mount and held mass); ``log``: the run's log
    (``sim.runner.ClosedLoop.run``); ``detection_s``: s, when the detector fired (None: never, no
    braked bound). For a clamped object the touch with the largest passive peak is taken. Every
    value None without a contact."""
    if obstacle is None or obstacle.stiffness is None:  # a built Obstacle always has its spring
        return ContactBounds()
    spring = obstacle.stiffness
    best: dict[str, Any] | None = None
    for k, body, J_c, n in _candidates(robot, obstacle, log):
        x, xd = log["x"][k], log["xd"][k]
        v = max(0.0, float(-(n @ (J_c @ xd))))  # approach: the point moves against the force on it
        q = robot.inverse_kinematics(x)
        m_R = reflected_mass(robot.mass_matrix(q, x), J_c, n)
        mu = reduced_mass(m_R, obstacle.contact_mass)
        peak = passive_peak_force(v, spring, mu) if v > 0 else 0.0
        if best is None or peak > best["passive_peak_N"]:
            F_b = braking_force_limit(robot.jacobian_x_qa(q, x), J_c, n, robot.params.torque_limit, log["tau"][k])
            braked = None
            if detection_s is not None and v > 0:
                t_b = max(0.0, detection_s - float(log["t"][k]))
                braked = braked_relative_peak(v, spring, m_R, obstacle.contact_mass, t_b, F_b)
            best = {
                "bound_body": body,
                "approach_speed_m_s": v,
                "reflected_mass_kg": m_R,
                "impact_mass_kg": mu,
                "quarter_period_ms": 1e3 * quarter_period(spring, mu),
                "passive_peak_N": peak,
                "brake_force_N": F_b,
                "braked_peak_N": braked,
            }
    if best is None:
        return ContactBounds()
    digits = {"approach_speed_m_s": 4, "reflected_mass_kg": 3, "impact_mass_kg": 3}
    rounded: dict[str, Any] = {
        k: (round(v, digits.get(k, 1)) if isinstance(v, float) and math.isfinite(v) else v) for k, v in best.items()
    }
    return ContactBounds(**rounded)
