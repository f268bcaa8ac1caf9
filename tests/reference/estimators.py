"""The estimators' per-cycle update as Python ran it before the core (src/core/momentum.cpp,
kalman.cpp, fusion.cpp) replaced it: the slow, independent reference of the compiled estimators.

Each class adds ``reset()`` and

    update(st, F_m, h, imu, t) -> F_hat

(called once per control cycle with the model state ``st`` of this cycle, the motor wrench
``F_m = J_xqa^-T tau`` from the measured motor torques, the time ``h`` since the previous cycle,
the platform IMU sample ``imu`` or None and the measurement's time stamp ``t``) on top of the
package's design class (``control.estimators``: the gains, the responses). ``reference_of`` makes
one from a design object, so that the reference runs on the very gains the core is filled with
(``core_config.estimator_gains``).
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from parasafe.control.estimators import Estimator, ImuFusion, MomentumKalman, MomentumObserver, make_estimator
from parasafe.control.estimators.steady_state import integrator_chain
from parasafe.control.io import ImuSample
from parasafe.control.settings import EstimatorSettings
from parasafe.model.robot import ModelState, Robot


class ReferenceEstimator(Estimator, Protocol):
    """An estimator's design with the per-cycle update: ``F_hat`` the last estimate (3,), the
    wrench the environment exerts on the robot at the platform origin (N, N, Nm)."""

    F_hat: np.ndarray

    def reset(self) -> None: ...

    def update(
        self, st: ModelState, F_m: np.ndarray, h: float, imu: ImuSample | None = None, t: float | None = None
    ) -> np.ndarray: ...


class ReferenceMomentumObserver(MomentumObserver):
    """The momentum observer, eq. (9)-(10); ``update`` once per cycle with the model state and F_m."""

    def _init_cycle(self) -> None:
        self._p0: np.ndarray | None = None  # N s, the momentum at the start
        self.reset()

    def reset(self) -> None:
        self.F_hat = np.zeros(3)
        self._integral: np.ndarray | None = None  # N s, int (F_m - beta + F^) dt since the start

    def update(
        self,
        st: ModelState,
        F_m: np.ndarray,
        dt: float | None = None,
        imu: ImuSample | None = None,
        t: float | None = None,
    ) -> np.ndarray:
        """One step: st holds M_x, C_x, g_x, F_fr,x and xd of this cycle; F_m the motor wrench
        (from the measured motor torques, F_m = J_xqa^-T tau). ``dt``: time since the previous
        update when it is not the nominal cycle (lost frames); ``imu`` and ``t`` are not used.
        Returns the new estimate."""
        p = st.M @ st.xd
        if self._integral is None or self._p0 is None:  # start: no external wrench assumed
            self._p0 = p
            self._integral = np.zeros(3)
            return self.F_hat
        beta = st.g + st.F_fr - st.C.T @ st.xd
        self._integral += (F_m - beta + self.F_hat) * (self.dt if dt is None else dt)
        self.F_hat = self.K_o * (p - self._p0 - self._integral)
        return self.F_hat


class ReferenceMomentumKalman(MomentumKalman):
    """The steady-state Kalman filter on (p, F_ext) per axis; ``update`` once per control cycle."""

    def _init_cycle(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.F_hat = np.zeros(3)
        self._p: np.ndarray | None = None  # N s, the momentum estimate
        self._x_last: np.ndarray | None = None  # the last cycle's FK pose

    def update(
        self,
        st: ModelState,
        F_m: np.ndarray,
        dt: float | None = None,
        imu: ImuSample | None = None,
        t: float | None = None,
    ) -> np.ndarray:
        """One cycle with this cycle's model state and motor wrench; returns the estimate (N, N, Nm).
        ``dt``: time since the previous update (more than one cycle after lost frames)."""
        h = self.dt if dt is None else float(dt)
        x = st.x
        if self._x_last is not None and self._p is not None:
            v = (x - self._x_last) / h  # phi: the FK's angle is continuous within one cycle
            F_fr = st.F_fr if self.friction is None else self.friction(st.J_qx, v)
            # the torques read back now are those that acted over the cycle just ended: they, not
            # last cycle's, moved the momentum from the last estimate to this measurement
            u = F_m - (st.g + F_fr - st.C.T @ st.xd)
            p_pred = self._p + h * (u + self.F_hat)
            innov = st.M @ v - p_pred
            self._p = p_pred + self.gain[:, 0] * innov
            self.F_hat = self.F_hat + self.gain[:, 1] * innov
        else:  # start: at rest, no external wrench assumed (as the paper's observer)
            self._p = st.M @ st.xd
        self._x_last = x.copy()
        return self.F_hat


@dataclass
class _Record:
    """One encoder cycle waiting for its IMU sample: what F^ needs at that instant."""

    t: float
    x: np.ndarray  # FK pose
    J_qx: np.ndarray
    M: np.ndarray
    n: np.ndarray  # C_x xd + g_x + F_fr,x
    F_m: np.ndarray
    age: int = 0  # cycles since it was recorded


class ReferenceImuFusion(ImuFusion):
    """The kinematic Kalman filter on the FK pose and a platform IMU; ``update`` once per control
    cycle (the filter and its pairing of IMU samples with encoder cycles: ``control.estimators.fusion``)."""

    def _init_cycle(self) -> None:
        self.r = np.asarray(self.settings.mount.position, float)
        self.yaw = self.settings.mount.yaw
        self.reset()

    def reset(self) -> None:
        self.F_hat = np.zeros(3)
        self.state: np.ndarray | None = None  # (3, 4): rows x, y, phi; columns (p, v, a, offset)
        self._records: deque[_Record] = deque()
        self._imu: deque[ImuSample] = deque()  # samples not yet paired with an encoder cycle
        self._last_seq: int | None = None
        # time stamp (s) and platform angle (rad) of the last filtered cycle, once ``state`` is set
        self._t_last = 0.0
        self._phi_last = 0.0
        self.lag_s = 0.0  # s, how far behind the newest encoder sample the estimate is

    # ---------------------------------------------------------------- pieces
    def _imu_to_origin(self, sample: ImuSample, phi: float, omega: float, alpha: float) -> np.ndarray:
        """Accelerometer sample -> acceleration of the platform origin in the base frame (2,)."""
        c, s_ = np.cos(phi + self.yaw), np.sin(phi + self.yaw)
        acc = np.asarray(sample.acc, float)
        a_site = np.array([c * acc[0] - s_ * acc[1], s_ * acc[0] + c * acc[1]]) + self.g_plane
        cp, sp = np.cos(phi), np.sin(phi)
        rw = np.array([cp * self.r[0] - sp * self.r[1], sp * self.r[0] + cp * self.r[1]])
        # a_site = a_o + alpha x r + omega x (omega x r) = a_o + alpha perp(r) - omega^2 r
        return a_site - alpha * np.array([-rw[1], rw[0]]) + omega**2 * rw

    def _start(self, rec: _Record, sample: ImuSample | None) -> np.ndarray:
        """The first state (3, 4): at the FK pose, at rest."""
        S = np.zeros((3, 4))
        S[:, 0] = rec.x
        if sample is not None:  # at rest: the first samples are the offsets
            S[2, 3] = float(sample.gyro[2])
            S[:2, 3] = self._imu_to_origin(sample, rec.x[2], 0.0, 0.0)
        return S

    def _transition(self, h: float) -> np.ndarray:
        """The state transition (p, v, a, offset) over ``h`` s (the offset is held)."""
        A = np.eye(4)
        A[:3, :3] = integrator_chain(h, 3)
        return A

    def _filter(self, rec: _Record, sample: ImuSample | None) -> None:
        """One encoder cycle (with its IMU sample, or None) through the three axis filters."""
        if self.state is None:
            S = self._start(rec, sample)
        else:
            # predict every axis over the time since the last filtered cycle: one cycle, or more
            # after lost frames (predicting one cycle across a gap made the pose update jump: with
            # 10 % lost frames a free motion was detected as a contact)
            h = rec.t - self._t_last
            A = self.A if abs(h - self.dt) < 1e-9 else self._transition(h)
            S = self.state @ A.T
            dphi = rec.x[2] - self._phi_last  # the offset estimate turns with the platform
            c, s_ = np.cos(dphi), np.sin(dphi)
            bx, by = S[0, 3], S[1, 3]
            S[0, 3], S[1, 3] = c * bx - s_ * by, s_ * bx + c * by
            if sample is None:
                for j, K in ((0, self.K_x_pose), (1, self.K_y_pose), (2, self.K_phi_pose)):
                    S[j] += K[:, 0] * (rec.x[j] - S[j, 0])
            else:
                y_phi = np.array([rec.x[2], float(sample.gyro[2])])
                S[2] += self.K_phi @ (y_phi - self.C_phi @ S[2])
                a_o = self._imu_to_origin(sample, rec.x[2], S[2, 1], S[2, 2])
                for j, K in ((0, self.K_x), (1, self.K_y)):
                    y = np.array([rec.x[j], a_o[j]])
                    S[j] += K @ (y - self.C_xy @ S[j])
        n = rec.n
        if self.friction is not None:
            n = n + self.friction(rec.J_qx, S[:, 1])
        if sample is not None or self.state is None:
            self.F_hat = rec.M @ S[:, 2] + n - rec.F_m
        else:  # no acceleration measured: F^ holds, the acceleration follows the motors (eq. 4 for a)
            S[:, 2] = np.linalg.solve(rec.M, rec.F_m + self.F_hat - n)
        self.state = S
        self._phi_last = rec.x[2]
        self._t_last = rec.t

    # ---------------------------------------------------------------- cycle
    def update(
        self,
        st: ModelState,
        F_m: np.ndarray,
        dt: float | None = None,
        imu: ImuSample | None = None,
        t: float | None = None,
    ) -> np.ndarray:
        """One cycle: this cycle's model state, motor wrench, IMU sample (or None) and time stamp
        ``t`` (s, the encoders' sample time; the IMU sample carries its own). Returns the estimate
        of the newest encoder cycle whose IMU sample has arrived (N, N, Nm)."""
        h = self.dt if dt is None else float(dt)
        t_now = (self._records[-1].t + h if self._records else 0.0) if t is None else float(t)
        for r in self._records:
            r.age += 1
        n = st.C @ st.xd + st.g + (st.F_fr if self.friction is None else 0.0)
        self._records.append(_Record(t_now, st.x.copy(), st.J_qx, st.M, n, np.array(F_m, float)))
        if imu is not None and imu.seq != self._last_seq:
            self._last_seq = imu.seq
            self._imu.append(imu)
        newest = self._imu[-1].t if self._imu else -np.inf
        tol = 1e-9
        while self._records:
            rec = self._records[0]
            # a sample belongs to the first encoder cycle at or after its instant: (t - dt, t]
            if newest <= rec.t - self.dt + tol and rec.age < self.settings.max_wait_cycles:
                break  # its IMU sample may still come
            while self._imu and self._imu[0].t <= rec.t - self.dt + tol:
                self._imu.popleft()  # older than this cycle: its cycle was filtered without it
            sample = self._imu.popleft() if self._imu and self._imu[0].t <= rec.t + tol else None
            self._records.popleft()
            self._filter(rec, sample)
            self.lag_s = t_now - rec.t
        return self.F_hat


_REFERENCE = {
    MomentumObserver: ReferenceMomentumObserver,
    MomentumKalman: ReferenceMomentumKalman,
    ImuFusion: ReferenceImuFusion,
}


def reference_of(design: Estimator) -> ReferenceEstimator:
    """The reference update on ``design``'s own gains (its attributes, not a second design), at
    the start."""
    cls = _REFERENCE[type(design)]
    ref = cls.__new__(cls)
    ref.__dict__.update(design.__dict__)
    ref._init_cycle()
    return ref


def make_reference_estimator(
    settings: EstimatorSettings, dt: float, robot: Robot | None = None, has_imu: bool = False
) -> ReferenceEstimator:
    """``control.estimators.make_estimator``'s estimator with the reference per-cycle update."""
    return reference_of(make_estimator(settings, dt, robot, has_imu))
