"""ISO/TS 15066 power and force limiting for a planned task: every robot point at or below the
permitted transient speed of the body region the task expects to meet.

Annex A.3.2 (``contact.iso_ts_15066.permitted_transient_speed``) permits a relative speed
v_max = F_transient / sqrt(mu k) for a contact of the robot's reflected mass m_R with a region of
spring k and effective mass m_H (mu their reduced mass). Each robot point has its own m_R
(``contact.impact.reflected_mass``), taken here along the point's own velocity (the direction in
which it would meet the person head-on). The task is a straight line in (x, y, phi) traversed with
a path rate sigma' (``control.trajectory.plan_point_to_point``), so a point's speed is
|J_c delta| sigma' and its share of the permitted speed is g(sigma) sigma' with
g = |J_c delta| / v_max, a property of the path alone. The cap lowers every speed limit of the
task by one factor until max over the path and the points of g sigma' is at most CAP_SHARE.

The points: the platform's rim (RIM_POINTS around a circle of the caller's radius, the platform's
outline) and every link at LINK_FRACTIONS of its length.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..contact.impact import reflected_mass
from ..contact.iso_ts_15066 import BodyRegion, permitted_transient_speed
from ..errors import InputError
from ..model.params import N_CHAINS
from ..model.robot import Robot
from .trajectory import PlannedTrajectory

RIM_POINTS = 36  # points on the platform's rim (every 10 deg)
LINK_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)  # points along each link, 0 = its proximal joint
PATH_SAMPLES = 101  # poses along the path at which g is evaluated (linear in between)
SAMPLE_DT = 1e-3  # s, the planned trajectory's sampling (the control cycle)
# the cap aims this share of the permitted speed: the rest covers the sampling of the path (g is
# linear between its samples) and of the rim (10 deg apart: a rim point's speed is off by at most
# 1 - cos(5 deg) = 0.4 %)
CAP_SHARE = 0.995
MAX_ITERATIONS = 30


@dataclass(frozen=True)
class SpeedCap:
    """What the cap found on a task (speeds in m/s, mass in kg), at the requested speed."""

    region: str
    requested_speed_m_s: float
    speed_m_s: float  # the task's translational speed limit after the cap (= requested if not capped)
    factor: float  # every speed limit of the task times this (1: not capped)
    share: float  # the largest point speed / permitted speed at the requested speed
    body: str  # the point where it is largest: its body ("platform" or "chain{i}_link{k}")
    point_speed_m_s: float  # that point's speed there, at the requested speed
    permitted_speed_m_s: float  # its permitted speed (Annex A.3.2)
    reflected_mass_kg: float  # its reflected mass along its velocity
    share_after: float  # the largest share on the capped task

    @property
    def capped(self) -> bool:
        return self.factor < 1.0

    def message(self) -> str:
        """The one-line warning of a capped task."""
        return (
            f"motion.body_region = '{self.region}': task speed capped from {self.requested_speed_m_s:g} to "
            f"{self.speed_m_s:.3f} m/s (ISO/TS 15066 A.3.2: {self.body} would move at {self.point_speed_m_s:.2f} m/s, "
            f"permitted {self.permitted_speed_m_s:.2f} m/s for its reflected mass of {self.reflected_mass_kg:.2f} kg)"
        )

    def as_dict(self) -> dict:
        return {
            "region": self.region,
            "capped": self.capped,
            "requested_speed_m_s": self.requested_speed_m_s,
            "speed_m_s": round(self.speed_m_s, 4),
            "factor": round(self.factor, 4),
            "share_at_requested_speed": round(self.share, 4),
            "share_after_cap": round(self.share_after, 4),
            "body": self.body,
            "point_speed_m_s": round(self.point_speed_m_s, 4),
            "permitted_speed_m_s": round(self.permitted_speed_m_s, 4),
            "reflected_mass_kg": round(self.reflected_mass_kg, 4),
        }


def robot_points(robot: Robot, q: np.ndarray, x: np.ndarray, rim_radius: float) -> list[tuple[str, np.ndarray]]:
    """(body, Jacobian (2, 3) of the point's velocity from the platform velocity) of every point the
    cap watches at the configuration (q, x)."""
    out = []
    for a in np.linspace(0.0, 2 * np.pi, RIM_POINTS, endpoint=False):
        r_world = rim_radius * np.array([np.cos(a), np.sin(a)])
        c, s = np.cos(x[2]), np.sin(x[2])
        r_local = np.array([c * r_world[0] + s * r_world[1], -s * r_world[0] + c * r_world[1]])
        out.append(("platform", robot.platform_point_jacobian(x, r_local)))
    for chain in range(1, N_CHAINS + 1):
        for link in (1, 2):
            for f in LINK_FRACTIONS:
                out.append((f"chain{chain}_link{link}", robot.contact_jacobian(q, x, chain, link, f)))
    return out


def point_share(M_x: np.ndarray, J: np.ndarray, v: np.ndarray, region: BodyRegion) -> tuple[float, float, float]:
    """(speed m/s, permitted speed m/s, reflected mass kg) of a point with Jacobian J moving at the
    platform velocity v (not zero): its speed |J v| against Annex A.3.2's permitted speed for its
    reflected mass along its velocity."""
    u = J @ v
    speed = float(np.linalg.norm(u))
    m_R = reflected_mass(M_x, J, u / speed)
    v_max = permitted_transient_speed(region, m_R)
    assert v_max is not None, "the caller checks that the region permits transient contact"
    return speed, v_max, m_R


Worst = tuple[str, float, float, float]  # (body, |J_c delta|, v_max m/s, m_R kg) of a path sample's worst point


def path_shares(
    robot: Robot, start: np.ndarray, goal: np.ndarray, region: BodyRegion, rim_radius: float
) -> tuple[np.ndarray, np.ndarray, list[Worst]]:
    """(sigma (PATH_SAMPLES,), g (PATH_SAMPLES,), each sample's worst point): g = max over the points
    of |J_c delta| / v_max along the straight path start -> goal (delta = goal - start)."""
    delta = goal - start
    sigma = np.linspace(0.0, 1.0, PATH_SAMPLES)
    g = np.zeros(PATH_SAMPLES)
    worst: list[Worst] = []
    for i, s in enumerate(sigma):
        x = start + s * delta
        q = robot.inverse_kinematics(x)
        M_x = robot.mass_matrix(q, x)
        best, where = 0.0, ("", 0.0, np.inf, 0.0)
        for body, J in robot_points(robot, q, x, rim_radius):
            if not np.linalg.norm(J @ delta) > 1e-12:
                continue  # a point the motion does not move (a base joint)
            speed, v_max, m_R = point_share(M_x, J, delta, region)
            if speed / v_max > best:
                best, where = speed / v_max, (body, speed, v_max, m_R)
        g[i] = best
        worst.append(where)
    return sigma, g, worst


def _share(
    task: PlannedTrajectory, start: np.ndarray, delta: np.ndarray, sigma: np.ndarray, g: np.ndarray
) -> tuple[float, float]:
    """(largest g(sigma) sigma' over the trajectory sampled every SAMPLE_DT, its sample's sigma)."""
    times = np.append(np.arange(task.start_time, task.end_time, SAMPLE_DT), task.end_time)
    d2 = float(delta @ delta)
    best, at = 0.0, 0.0
    for t in times:
        p, v, _ = task.at(t)
        s = float(np.clip((p - start) @ delta / d2, 0.0, 1.0))
        share = float(np.interp(s, sigma, g)) * abs(float(v @ delta) / d2)
        if share > best:
            best, at = share, s
    return best, at


def cap_task_speed(
    robot: Robot,
    start: np.ndarray,
    goal: np.ndarray,
    speed: float,
    plan: Callable[[float], PlannedTrajectory],
    region: BodyRegion,
    rim_radius: float,
) -> tuple[PlannedTrajectory, SpeedCap]:
    """(the task, what the cap found): ``plan(factor)`` plans the straight task start -> goal with
    every speed limit times ``factor`` (``speed`` m/s its translational one at factor 1); the task
    is planned at factor 1 and, where a point would move faster than CAP_SHARE of its permitted
    speed, again at the factor that brings the largest share to CAP_SHARE (module docstring)."""
    if region.transient_N <= 0:
        raise InputError(f"ISO/TS 15066 permits no transient contact with {region.name}: no speed makes one acceptable")
    start, goal = np.asarray(start, float), np.asarray(goal, float)
    delta = goal - start
    sigma, g, worst = path_shares(robot, start, goal, region, rim_radius)
    task = plan(1.0)
    share0, at = _share(task, start, delta, sigma, g)
    # the worst point at the requested speed, at the path sample nearest to where it is reached
    body, unit_speed, v_max, m_R = worst[int(np.argmin(np.abs(sigma - at)))]
    rate = share0 / max(float(np.interp(at, sigma, g)), 1e-12)  # sigma' there
    factor, share = 1.0, share0
    for _ in range(MAX_ITERATIONS):
        if share <= CAP_SHARE:
            break
        factor *= CAP_SHARE / share
        task = plan(factor)
        share, _ = _share(task, start, delta, sigma, g)
    else:
        raise InputError(f"the speed cap for {region.name} did not converge (share {share:.4f} at factor {factor:.4f})")
    cap = SpeedCap(
        region=region.name,
        requested_speed_m_s=float(speed),
        speed_m_s=float(speed) * factor,
        factor=factor,
        share=share0,
        body=body,
        point_speed_m_s=unit_speed * rate,
        permitted_speed_m_s=v_max,
        reflected_mass_kg=m_R,
        share_after=share,
    )
    return task, cap
