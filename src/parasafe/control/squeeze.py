"""The quasi-static (squeeze) detection path: a chain's elbow loaded by a squeeze that the transient
thresholds on F^ do not see.

A squeeze acts on both links of chain i and reaches the platform only as a force through the
coupling joint C_i: on the bench's poses 25-45 % of it shows in F^, so eps_r = 10 N waits for a
25-40 N squeeze, and a slow squeeze settles below it (a held hand at the end of a task: 18-24 N,
|F^| < 8 N; docs/design.md, "Contact physics"). The structure tells more: under the hypothesis "F^ comes from chain i"
(``contact.chain``) F^ is explained by two joint torques, and the elbow's is what a squeeze
produces. Every cycle, per chain:

1. (tau_a,i, tau_p,i, residual_i) = ``contact.chain.chain_hypotheses(J_qx, F^)``; the opening
   torque -sgn(sin qp_i) tau_p,i is positive when the wrench pushes the elbow open (a squeeze);
2. both are low-passed (first order, ``time_constant_s``): the quasi-static part, next to the
   transient path's instantaneous test;
3. chain i is *consistent* when its filtered residual (the moment of F^ about C_i) is at most
   ``residual_floor_Nm`` or ``max_distance_m`` x |f^| (the line of action passes within that
   distance of C_i); a platform contact whose line of action misses the coupling joints is
   consistent with no chain;
4. chain i is *loaded* when it is consistent and its filtered opening torque has been at least
   ``elbow_torque_Nm`` = ``squeeze_N`` x ``lever_m`` (the squeeze, in N, that the torque means at
   the stated lever from the elbow) for ``dwell_s``; the threshold is raised while the commanded
   motion accelerates (where the model's error lives; ``accel_gain_Nm``). The dwell leaves fast
   contacts to the transient path: a link-2 collision at 0.4 m/s that pushes the elbow open
   loads it too, and is a collision (measured: every shipped collision is detected by the
   transient path with a 10 ms dwell; without it, the quasi-static path took the link-2 ones
   3-10 ms earlier and the classifiers, asked on a small F^, called them clampings). It stays
   loaded until the torque falls below ``release_fraction`` of the threshold (hysteresis), or the
   chain becomes inconsistent.

The loaded chain with the largest opening torque is reported, with how far each elbow has closed
since its squeeze began (the last cycle its torque was below ``onset_fraction`` of the
threshold): an elbow opening that undoes that much releases the object (control.planner).

5. per chain, ``above_floor``: the filtered opening torque has been at least the floor for a robot
   at rest, ``rest_squeeze_N`` x 0.15 m, with the filtered residual at most ``rest_distance_m`` x
   |f^| (no residual floor: a squeeze's line of action passes through C_i), for ``rest_dwell_s``.
   The planner reads it only at rest, where it releases an elbow that settled below the threshold.

One torque, several squeezes: the torque a squeeze gives depends on where along link 2 the object
touches, which the motor torques do not tell (a force on link 2 reaches the platform through C_i
wherever it acts). The elbow opening's stretch (``contact.elbow_opening.LEVERS``, 5-15 cm) bounds
it: the threshold 1.05 Nm is a squeeze of 7.0 N at 15 cm, 10.5 N at 10 cm and 21 N at 5 cm, the
floor 0.45 Nm one of 3.0, 4.5 and 9.0 N (docs/clamping.md). ``squeeze_N`` reads the loaded torque
at ``lever_m``.

Defaults (measured on the twin, see docs/clamping.md): the filtered opening torque of a free
motion reaches 0.5-0.6 Nm at rest and about 2 Nm while the task accelerates at 12 m/s^2, never
more than 0.71 of the raised threshold (every shipped free motion, seeds 0-2, and ten random
ones); a held hand squeezed at 13-24 N gives 1.3-2.8 Nm. The threshold 1.05 Nm (15 N at 0.07 m,
where a 40 mm hand touches link 2 in a 60 deg elbow; the twin's held hand touched it at
7.9-9.8 cm) sits between. A platform contact whose line of action passes within 3 cm of a
coupling joint is consistent with that chain: it is the physics' own ambiguity (d_i = 0), and
the dwell leaves such contacts, which are fast, to the transient path.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .. import _core
from ..model.robot import ModelState
from .settings import QuasiStaticSettings

__all__ = ["QuasiStaticPath", "QuasiStaticSettings", "SqueezeReading"]  # settings: control.settings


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
    # per chain: above the floor for a robot at rest (rest_torque_Nm, the line of action within rest_distance_m)
    above_floor: np.ndarray = field(default_factory=lambda: np.zeros(3, bool))


class QuasiStaticPath:
    """Per-chain elbow torque of F^, filtered, thresholded where chain-consistent (module docstring)."""

    def __init__(self, settings: QuasiStaticSettings, dt: float = 1e-3):
        self.settings = settings
        self.dt = dt
        s = settings
        self._alpha = 1.0 if s.time_constant_s <= 0 else 1.0 - math.exp(-dt / s.time_constant_s)
        self._hold = 0.0 if s.accel_hold_s <= 0 else math.exp(-dt / s.accel_hold_s)
        self.reset()

    def reset(self) -> None:
        self._torque = np.zeros(3)  # Nm per chain, filtered opening torque
        self._residual = np.zeros(3)  # Nm per chain, filtered residual
        self._force = np.zeros(2)  # N, filtered force of F^
        self._loaded = np.zeros(3, bool)
        self._q_cl_onset: np.ndarray | None = None
        self._accel = 0.0
        self._held_s = np.zeros(3)  # s each chain's condition has held
        self._rest_held_s = np.zeros(3)  # s each chain's floor condition has held

    def threshold(self) -> float:
        """Nm, this cycle's threshold on the opening torque (see QuasiStaticSettings)."""
        return self.settings.elbow_torque_Nm + self.settings.accel_gain_Nm * self._accel

    def update(self, F_hat: np.ndarray, st: ModelState, xdd_d: np.ndarray | None = None) -> SqueezeReading:
        """One cycle: F^ (3,) the estimate, st the model state, xdd_d (3,) the commanded acceleration.
        Scalar code per chain (a few tens of us; NumPy on 3-vectors cost 85 us a cycle)."""
        s = self.settings
        if not s.enabled:
            return SqueezeReading(False)
        if xdd_d is not None:
            acc = math.hypot(xdd_d[0], xdd_d[1]) + s.rotation_lever_m * abs(xdd_d[2])
            self._accel = max(acc, self._accel * self._hold)
        F = np.ascontiguousarray(F_hat, dtype=float)
        tau_p_all, res_all = _core.chain_hypotheses(st.J_qx, F)[1:]
        a = self._alpha
        fx = self._force[0] + a * (F[0] - self._force[0])
        fy = self._force[1] + a * (F[1] - self._force[1])
        self._force[0], self._force[1] = fx, fy
        f = math.hypot(fx, fy)
        allowed = max(s.residual_floor_Nm, s.max_distance_m * f)
        rest_allowed, rest_floor = s.rest_distance_m * f, s.rest_torque_Nm
        on = self.threshold()
        onset = s.onset_fraction * s.elbow_torque_Nm
        qp = st.q[1::3]
        if self._q_cl_onset is None:
            self._q_cl_onset = np.pi - qp
        torque, residual, loaded, held = self._torque, self._residual, self._loaded, self._held_s
        consistent, free, closed, above = np.zeros(3, bool), np.ones(3, bool), np.zeros(3), np.zeros(3, bool)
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
            over = abs(residual[i]) <= rest_allowed and torque[i] >= rest_floor
            self._rest_held_s[i] = self._rest_held_s[i] + self.dt if over else 0.0
            above[i] = over and self._rest_held_s[i] >= s.rest_dwell_s - 1e-12
            # the clamping angle when the squeeze began: how far the elbow has closed on the object since
            q_cl = math.pi - qp[i]
            free[i] = not torque[i] > onset
            if free[i]:
                self._q_cl_onset[i] = q_cl
            closed[i] = max(self._q_cl_onset[i] - q_cl, 0.0)
            level = s.release_fraction * on if loaded[i] else on
            condition = consistent[i] and torque[i] >= level
            held[i] = held[i] + self.dt if condition else 0.0
            loaded[i] = condition and (loaded[i] or held[i] >= s.dwell_s - 1e-12)
            if loaded[i] and torque[i] > best_torque:
                best, best_torque = i, torque[i]
        if best < 0:
            return SqueezeReading(False, None, torque.copy(), residual.copy(), consistent, 0.0, closed, free, above)
        return SqueezeReading(
            True, best + 1, torque.copy(), residual.copy(), consistent, best_torque / s.lever_m, closed, free, above
        )
