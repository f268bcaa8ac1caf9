"""The quasi-static path as Python ran it before the core (src/core/squeeze.cpp) replaced it
(control/squeeze.py states the path): the reference tests/test_core_detection.py compares it with."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from parasafe import _core
from parasafe.control.settings import QuasiStaticSettings
from parasafe.model.robot import ModelState


@dataclass
class SqueezeReading:
    """The quasi-static path's verdict in one cycle."""

    loaded: bool  # a chain's elbow is loaded beyond the threshold
    chain: int | None = None  # 1..3, the loaded chain
    opening_torque: np.ndarray = field(default_factory=lambda: np.zeros(3))  # Nm per chain, filtered
    residual: np.ndarray = field(default_factory=lambda: np.zeros(3))  # Nm per chain, filtered
    consistent: np.ndarray = field(default_factory=lambda: np.zeros(3, bool))  # per chain
    squeeze_N: float = 0.0  # the loaded chain's opening torque / lever_m (0 when none is loaded)
    closed_since_onset: np.ndarray = field(default_factory=lambda: np.zeros(3))  # rad per chain, >= 0
    free: np.ndarray = field(default_factory=lambda: np.ones(3, bool))  # per chain: torque below the onset level
    # per chain: the line of action within rest_distance_m of C_i (the test at rest)
    rest_near: np.ndarray = field(default_factory=lambda: np.zeros(3, bool))
    # per chain: above the floor for a robot at rest (rest_torque_Nm, the line of action within rest_distance_m)
    above_floor: np.ndarray = field(default_factory=lambda: np.zeros(3, bool))


class QuasiStaticPath:
    """Per-chain elbow torque of F^, filtered, thresholded where chain-consistent (module docstring)."""

    def __init__(self, settings: QuasiStaticSettings, dt: float = 1e-3):
        self.settings = settings
        self.dt = dt  # s, the nominal time between samples (update's default h)
        self.reset()

    def reset(self) -> None:
        self._torque = np.zeros(3)  # Nm per chain, filtered opening torque
        self._residual = np.zeros(3)  # Nm per chain, filtered residual
        self._force = np.zeros(2)  # N, filtered force of F^
        self._loaded = np.zeros(3, bool)
        self._q_cl_onset: np.ndarray | None = None
        self._accel = 0.0
        self._inertia_allow = np.zeros(3)  # Nm per chain: the opening torque of inertia_error M_x xdd_d, decaying
        self._held_s = np.zeros(3)  # s each chain's condition has held
        self._rest_held_s = np.zeros(3)  # s each chain's floor condition has held

    def threshold(self, chain: int | None = None) -> float:
        """Nm, this cycle's threshold on the opening torque (see QuasiStaticSettings); with ``chain``
        (0-based) that chain's, with its inertia term."""
        accel = self.settings.accel_gain_Nm * self._accel
        extra = accel if chain is None else max(float(self._inertia_allow[chain]), accel)
        return self.settings.elbow_torque_Nm + extra

    def update(
        self, F_hat: np.ndarray, st: ModelState, xdd_d: np.ndarray | None = None, h: float | None = None
    ) -> SqueezeReading:
        """One sample, h s after the last (default: dt): F^ (3,) the estimate, st the model state,
        xdd_d (3,) the commanded acceleration. Scalar code per chain (a few tens of us; NumPy on
        3-vectors cost 85 us a cycle)."""
        s = self.settings
        if not s.enabled:
            return SqueezeReading(False)
        h = self.dt if h is None else h
        a = 1.0 if s.time_constant_s <= 0 else 1.0 - math.exp(-h / s.time_constant_s)
        if xdd_d is not None:
            acc = math.hypot(xdd_d[0], xdd_d[1]) + s.rotation_lever_m * abs(xdd_d[2])
            hold = 0.0 if s.accel_hold_s <= 0 else math.exp(-h / s.accel_hold_s)
            self._accel = max(acc, self._accel * hold)
            F_err = np.ascontiguousarray(s.inertia_error * (st.M @ np.asarray(xdd_d, float)))
            tau_err = _core.chain_hypotheses(st.J_qx, F_err)[1]
            for i in range(3):
                allow = abs(float(tau_err[i])) if math.isfinite(tau_err[i]) else 0.0
                self._inertia_allow[i] = max(allow, self._inertia_allow[i] * (1.0 - a))
        F = np.ascontiguousarray(F_hat, dtype=float)
        tau_p_all, res_all = _core.chain_hypotheses(st.J_qx, F)[1:]
        fx = self._force[0] + a * (F[0] - self._force[0])
        fy = self._force[1] + a * (F[1] - self._force[1])
        self._force[0], self._force[1] = fx, fy
        f = math.hypot(fx, fy)
        allowed = max(s.residual_floor_Nm, s.max_distance_m * f)
        rest_allowed, rest_floor = s.rest_distance_m * f, s.rest_torque_Nm
        onset = s.onset_fraction * s.elbow_torque_Nm
        qp = st.q[1::3]
        if self._q_cl_onset is None:
            self._q_cl_onset = np.pi - qp
        torque, residual, loaded, held = self._torque, self._residual, self._loaded, self._held_s
        consistent, free, closed, above = np.zeros(3, bool), np.ones(3, bool), np.zeros(3), np.zeros(3, bool)
        near = np.zeros(3, bool)
        best, best_torque = -1, -math.inf
        for i in range(3):
            tp, res = float(tau_p_all[i]), float(res_all[i])
            if not (math.isfinite(tp) and math.isfinite(res)):  # type-I singularity: says nothing
                torque[i], residual[i], loaded[i], held[i] = 0.0, math.inf, False, 0.0
                self._rest_held_s[i] = 0.0
                continue
            opening = -math.copysign(1.0, math.sin(qp[i])) * tp
            torque[i] += a * (opening - torque[i])
            residual[i] += a * (res - residual[i])
            consistent[i] = abs(residual[i]) <= allowed
            near[i] = abs(residual[i]) <= rest_allowed
            over = near[i] and torque[i] >= rest_floor
            self._rest_held_s[i] = self._rest_held_s[i] + h if over else 0.0
            above[i] = over and self._rest_held_s[i] >= s.rest_dwell_s - 1e-12
            # the clamping angle when the squeeze began: how far the elbow has closed on the object since
            q_cl = math.pi - qp[i]
            free[i] = not torque[i] > onset
            if free[i]:
                self._q_cl_onset[i] = q_cl
            closed[i] = max(self._q_cl_onset[i] - q_cl, 0.0)
            on = self.threshold(i)
            level = s.release_fraction * on if loaded[i] else on
            condition = consistent[i] and torque[i] >= level
            held[i] = held[i] + h if condition else 0.0
            loaded[i] = condition and (loaded[i] or held[i] >= s.dwell_s - 1e-12)
            if loaded[i] and torque[i] > best_torque:
                best, best_torque = i, torque[i]
        if best < 0:
            return SqueezeReading(
                False, None, torque.copy(), residual.copy(), consistent, 0.0, closed, free, near, above
            )
        squeeze_N = best_torque / s.lever_m
        return SqueezeReading(
            True, best + 1, torque.copy(), residual.copy(), consistent, squeeze_N, closed, free, near, above
        )
