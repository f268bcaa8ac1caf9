"""The robot object of the public API: kinematics and dynamics of one planar 3-RRR robot."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from .. import _core
from ..errors import ConfigError, InputError, ParasafeError, SingularityError, WorkspaceError
from . import kinematics as kin
from .geometry import rot, wrap
from .params import N_CHAINS, RobotParams, read_params
from .validation import as_number, as_vector, check_chain_link

# Coulomb friction in the model is smoothed as tanh(qd / COULOMB_SMOOTHING) (rad/s)
COULOMB_SMOOTHING: float = _core.COULOMB_SMOOTHING

LOOP_CLOSURE_TOL = 1e-6  # m: q and x passed together must close the loops to this


@dataclass
class ModelState:
    """Everything the controller needs from the model in one cycle (one update, no recomputation).

    SI units: x = [x, y, phi] (m, m, rad), velocities per second, forces N and Nm.
    """

    qa: np.ndarray  # (3,) rad, active joints
    q: np.ndarray  # (9,) rad, [qa, qp, qc] per chain
    x: np.ndarray  # (3,) pose (m, m, rad)
    xd: np.ndarray  # (3,) platform velocity (m/s, m/s, rad/s)
    J_qx: np.ndarray  # (9, 3) eq. (1)
    J_xqa: np.ndarray  # (3, 3) eq. (2)
    M: np.ndarray  # (3, 3) M_x (kg, kg m, kg m^2)
    C: np.ndarray  # (3, 3) C_x, c_x = C_x xd
    g: np.ndarray  # (3,) g_x (N, N, Nm)
    F_fr: np.ndarray  # (3,) F_fr,x (N, N, Nm)
    type1: np.ndarray  # (3,) |sin qp_i|
    type2: float  # type-II measure of the reduced constraint Jacobian, in [0, 1]
    fk_iterations: int
    chains: _core.ChainPoints  # link directions u1, u2, n1, n2, elbows B, coupling joints C (each (3, 2))
    core: _core.ModelState  # the compiled state these arrays come from (what the core's functions take)

    @classmethod
    def of(cls, r: _core.ModelState) -> ModelState:
        """The arrays of the compiled state ``r``."""
        return cls(
            qa=r.qa,
            q=r.q,
            x=r.x,
            xd=r.xd,
            J_qx=r.J_qx,
            J_xqa=r.J_xqa,
            M=r.M,
            C=r.C,
            g=r.g,
            F_fr=r.F_fr,
            type1=r.type1,
            type2=r.type2,
            fk_iterations=r.fk_iterations,
            chains=r.chains,
            core=r,
        )


def core_params(params: RobotParams) -> dict[str, Any]:
    """The compiled model's parameters (model.hpp ``RobotParams``, by its field names, in the order
    of ``_core.Robot``'s arguments) from a robot file's."""
    return {
        "base_joints": params.base_joints,
        "platform_joints": params.platform_joints_local,
        "psi": params.base_frame_angle,
        "l1": params.l1,
        "l2": params.l2,
        "elbow": np.asarray(params.elbow, float),
        "m1": params.m1,
        "m2": params.m2,
        "c1": params.c1,
        "c2": params.c2,
        "i1": params.i1,
        "i2": params.i2,
        "m_platform": params.m_platform,
        "i_platform": params.i_platform,
        "gravity": params.gravity,
        "active_viscous": params.active_viscous,
        "active_coulomb": params.active_coulomb,
        "passive_viscous": params.passive_viscous,
        "passive_coulomb": params.passive_coulomb,
        "qa_min": float(params.active_limits[0]),
        "qa_max": float(params.active_limits[1]),
        "torque_limit": params.torque_limit,
    }


class Robot:
    """A planar 3-RRR parallel robot. Immutable; create it with ``parasafe.load_robot``.

    Coordinates (SI): x = [x, y, phi] (m, m, rad), the platform pose in the base frame;
    q = [qa1, qp1, qc1, ..., qa3, qp3, qc3] (rad), active, passive (elbow) and coupling
    joint of each chain. Chains are numbered 1..3, links 1 (from the base joint) and 2.
    Every method validates its arguments and raises a ``ParasafeError`` subclass for bad
    input (``InputError``), unreachable poses (``WorkspaceError``), singular ones
    (``SingularityError``) or a failed forward kinematics (``ConvergenceError``). Methods
    taking both q and x require them to close the kinematic loops (to 1e-6 m): pass q
    from ``inverse_kinematics(x)`` or ``forward_kinematics_full``.
    """

    params: RobotParams
    home_x: np.ndarray
    home_q: np.ndarray

    def __init__(self, params: RobotParams):
        """A robot from its parameters (``load_robot`` reads them from a file). Raises ``ConfigError``
        when the home pose x = 0 is unreachable with them."""
        if not isinstance(params, RobotParams):
            raise InputError(f"params must be RobotParams (see parasafe.load_robot), got {params!r}")
        self.params = params
        self.core = _core.Robot(*core_params(params).values())
        self.home_x = np.zeros(3)
        self.home_x.setflags(write=False)
        try:
            self.home_q = self.inverse_kinematics(self.home_x)
        except (WorkspaceError, SingularityError) as exc:
            # Name the failing chain's lengths: they are what a user edits to fix the file.
            raise ConfigError(
                params.source,
                "geometry.link1_length / link2_length",
                [float(params.l1[exc.chain]), float(params.l2[exc.chain])],
                f"the home pose x = 0 has no inverse kinematics ({exc})",
            ) from None
        self.home_q.setflags(write=False)
        self._frozen = True

    def __setattr__(self, name: str, value: object) -> None:
        if getattr(self, "_frozen", False):
            raise AttributeError(f"Robot is immutable: cannot set '{name}'")
        super().__setattr__(name, value)

    def __repr__(self) -> str:
        return f"Robot({self.params.name!r}, source={self.params.source!r})"

    @property
    def name(self) -> str:
        """The robot file's ``name``."""
        return self.params.name

    # ----------------------------------------------------------------- input
    def _state(self, q: ArrayLike, x: ArrayLike) -> tuple[np.ndarray, np.ndarray, _core.ChainPoints]:
        """(q, x, chain points), validated: q and x must close the kinematic loops."""
        q = as_vector(q, 9, "q")
        x = as_vector(x, 3, "x")
        cs = self.core.chain_points(q)
        gap = np.max(np.linalg.norm(cs.C - (x[:2] + self.core.platform_joints @ rot(x[2]).T), axis=1))
        ang = np.max(np.abs(wrap(self.core.psi + q[0::3] + q[1::3] + q[2::3] - x[2])))
        if gap > LOOP_CLOSURE_TOL or ang > LOOP_CLOSURE_TOL:
            raise InputError(
                f"q and x do not close the kinematic loops (gap {gap:.2e} m, {ang:.2e} rad); "
                "pass q from inverse_kinematics(x) or forward_kinematics"
            )
        return q, x, cs

    def _fk_seed(self, qa: np.ndarray, q_guess: ArrayLike | None, x_guess: ArrayLike | None) -> np.ndarray:
        """Start pose (3,) of the forward kinematics: the rigid fit of the platform to the coupling
        joints computed serially from ``qa`` and the passive joints in ``q_guess`` (on the bench: the
        measured passive joints), else ``x_guess`` (e.g. the previous cycle's pose), else home."""
        if q_guess is not None:
            qg = as_vector(q_guess, 9, "q_guess").copy()
            qg[0::3] = qa
            return self.core.fk_seed(qg)
        if x_guess is not None:
            return as_vector(x_guess, 3, "x_guess")
        return np.zeros(3)

    # ------------------------------------------------------------ kinematics
    def inverse_kinematics(self, x: ArrayLike) -> np.ndarray:
        """Pose x (3,) (m, m, rad) -> joint angles q (9,) (rad) in the working mode of the robot
        file (closed form). ``WorkspaceError`` if a chain cannot reach, ``SingularityError`` at a
        type-I singularity (both name the chain in ``.chain``, 0-based)."""
        return kin.inverse_kinematics(self.core, as_vector(x, 3, "x"))

    def forward_kinematics(
        self, qa: ArrayLike, q_guess: ArrayLike | None = None, x_guess: ArrayLike | None = None
    ) -> np.ndarray:
        """Active joints qa (3,) (rad) -> pose x (3,) (m, m, rad) by Newton-Raphson.

        The seed is the rigid fit of the platform to the coupling joints computed from qa and
        the passive joints in ``q_guess`` (9,) (on the bench: the measured passive joints),
        else ``x_guess`` (3,), else the home pose. ``ConvergenceError`` rather than a pose in
        another working or assembly mode."""
        return self.forward_kinematics_full(qa, q_guess, x_guess)[0]

    def forward_kinematics_full(
        self, qa: ArrayLike, q_guess: ArrayLike | None = None, x_guess: ArrayLike | None = None
    ) -> tuple[np.ndarray, np.ndarray, int]:
        """Like ``forward_kinematics`` but returns (x (3,), q (9,), Newton iterations)."""
        qa = as_vector(qa, 3, "qa")
        return kin.forward_kinematics(self.core, qa, self._fk_seed(qa, q_guess, x_guess))

    def jacobian_q_x(self, q: ArrayLike, x: ArrayLike) -> np.ndarray:
        """J_qx (9, 3), eq. (1): joint velocities (rad/s) from the platform velocity (m/s, m/s, rad/s)."""
        q, x, _ = self._state(q, x)
        return kin.jacobian_q_x(self.core, q, x[2])

    def jacobian_q_x_dot(self, q: ArrayLike, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """Time derivative of J_qx (9, 3) along the platform velocity xd (3,) (m/s, m/s, rad/s)."""
        q, x, _ = self._state(q, x)
        return self.core.jacobian_q_x_dot(q, x[2], kin.jacobian_q_x(self.core, q, x[2]), as_vector(xd, 3, "xd"))

    def jacobian_x_qa(self, q: ArrayLike, x: ArrayLike) -> np.ndarray:
        """J_xqa (3, 3), eq. (2): platform velocity from the active joint velocities, from the
        reduced kinematic constraints. ``SingularityError`` at a type-II singularity."""
        q, x, _ = self._state(q, x)
        return kin.jacobian_x_qa(self.core, q[0::3].copy(), x)[0]

    def contact_point(self, q: ArrayLike, x: ArrayLike, chain: int, link: int, s: float) -> np.ndarray:
        """(2,) m, the point at fraction s in [0, 1] of link ``link`` (1 or 2) of chain ``chain``
        (1..3), s = 0 at the link's proximal joint."""
        chain, link, s = check_chain_link(chain, link, s)
        q, _, _ = self._state(q, x)
        return self.core.link_point(q, chain, link, s)

    def contact_jacobian(self, q: ArrayLike, x: ArrayLike, chain: int, link: int, s: float) -> np.ndarray:
        """J_xC,x (2, 3), eq. (3b): velocity of the contact point (m/s) from the platform velocity.
        A force f (2,) (N) on the point acts on the platform coordinates as J_xC,x^T f."""
        chain, link, s = check_chain_link(chain, link, s)
        q, x, _ = self._state(q, x)
        return self.core.contact_jacobian(q, kin.jacobian_q_x(self.core, q, x[2]), chain, link, s)

    def contact_jacobian_qa(self, q: ArrayLike, x: ArrayLike, chain: int, link: int, s: float) -> np.ndarray:
        """J_xC,qa (2, 3), eq. (3c): velocity of the contact point from the active joint velocities."""
        return self.contact_jacobian(q, x, chain, link, s) @ self.jacobian_x_qa(q, x)

    def platform_point(self, x: ArrayLike, r_local: ArrayLike) -> np.ndarray:
        """(2,) m, world position of the platform-frame point r_local (2,) (m)."""
        x = as_vector(x, 3, "x")
        return x[:2] + rot(x[2]) @ as_vector(r_local, 2, "r_local")

    def platform_point_jacobian(self, x: ArrayLike, r_local: ArrayLike) -> np.ndarray:
        """(2, 3) velocity of a platform point from the platform velocity: [I, perp(R r)]."""
        x = as_vector(x, 3, "x")
        Rr = rot(x[2]) @ as_vector(r_local, 2, "r_local")
        return np.array([[1.0, 0.0, -Rr[1]], [0.0, 1.0, Rr[0]]])

    def coupling_joints(self, q: ArrayLike) -> np.ndarray:
        """(3, 2) m, coupling joint positions r_cJi by serial forward kinematics of each chain."""
        return self.core.chain_points(as_vector(q, 9, "q")).C

    def elbows(self, q: ArrayLike) -> np.ndarray:
        """(3, 2) m, elbow (passive joint) positions."""
        return self.core.chain_points(as_vector(q, 9, "q")).B

    def base_joints(self) -> np.ndarray:
        """(3, 2) m, base (active) joint positions A_i."""
        return self.core.base_joints

    def chain_distance(self, q: ArrayLike | ModelState) -> float:
        """m, smallest distance between the link axes of two different chains (self-collision
        measure), for joint angles q (9,) or the ``ModelState`` of ``update`` (no recomputation)."""
        q = q.q if isinstance(q, ModelState) else as_vector(q, 9, "q")
        return float(self.core.min_chain_distance(q))

    def clamping_angles(self, q: ArrayLike) -> np.ndarray:
        """(3,) rad, clamping angle pi - qp_i of each chain (docs/design.md)."""
        return np.pi - as_vector(q, 9, "q")[1::3]

    def elbow_angle_gradient(self, q: ArrayLike, x: ArrayLike) -> np.ndarray:
        """(3,) d qp_i / d phi (rad/rad) with the platform position held: the third column of
        the qp rows of J_qx, eq. (20)."""
        return kin.elbow_rows(self.jacobian_q_x(q, x))[:, 2]

    def type1_measure(self, q: ArrayLike) -> np.ndarray:
        """(3,) |sin qp_i|: zero at a type-I (serial) singularity of chain i."""
        return kin.type1_measure(as_vector(q, 9, "q")[1::3])

    def type2_measure(self, q: ArrayLike, x: ArrayLike) -> float:
        """Type-II measure in [0, 1] of the normalised reduced constraint Jacobian: zero at a
        type-II (parallel) singularity."""
        q, x, _ = self._state(q, x)
        return float(self.core.type2_measure(q[0::3].copy(), x))

    def active_limit_margin(self, q: ArrayLike) -> np.ndarray:
        """(3,) rad, distance of each active joint to its nearest limit; negative = beyond."""
        qa = as_vector(q, 9, "q")[0::3]
        lo, hi = self.params.active_limits
        return np.minimum(qa - lo, hi - qa)

    def check_joint_limits(self, q: ArrayLike) -> None:
        """Raise ``WorkspaceError`` when an active joint is beyond its limit."""
        margin = self.active_limit_margin(q)
        if np.any(margin < 0):
            i = int(np.argmin(margin))
            raise WorkspaceError(
                f"active joint {i + 1} at {np.rad2deg(np.asarray(q)[3 * i]):.2f} deg is beyond "
                f"its limits {np.rad2deg(self.params.active_limits).tolist()} deg"
            )

    # --------------------------------------------------------------- dynamics
    def _J(self, q: ArrayLike, x: ArrayLike) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        q, x, _ = self._state(q, x)
        return q, x, kin.jacobian_q_x(self.core, q, x[2])

    def mass_matrix(self, q: ArrayLike, x: ArrayLike) -> np.ndarray:
        """M_x (3, 3) (kg, kg m, kg m^2), symmetric positive definite."""
        q, _, J = self._J(q, x)
        return self.core.mass_matrix(q, J)

    def coriolis_matrix(self, q: ArrayLike, x: ArrayLike, xd: ArrayLike) -> np.ndarray:
        """C_x (3, 3) with dM_x/dt = C_x + C_x^T; c_x = C_x @ xd (N, N, Nm)."""
        q, x, J = self._J(q, x)
        xd = as_vector(xd, 3, "xd")
        Jd = self.core.jacobian_q_x_dot(q, x[2], J, xd)
        return _finite_result(self.core.coriolis_matrix(q, J, Jd, xd), "coriolis_matrix", f"xd = {xd.tolist()}")

    def gravity(self, q: ArrayLike, x: ArrayLike) -> np.ndarray:
        """g_x (3,) (N, N, Nm): zero on the horizontal bench."""
        q, _, J = self._J(q, x)
        return self.core.gravity(q, J)

    def friction(self, q: ArrayLike, x: ArrayLike, xd: ArrayLike, smoothing: float = COULOMB_SMOOTHING) -> np.ndarray:
        """F_fr,x (3,) (N, N, Nm): viscous and Coulomb friction of active and passive joints, the
        Coulomb term smoothed as tanh(qd / smoothing) (rad/s)."""
        _, _, J = self._J(q, x)
        xd = as_vector(xd, 3, "xd")
        smoothing = as_number(smoothing, "smoothing (rad/s)", low=0, low_open=True)
        return _finite_result(self.core.friction(J, xd, smoothing), "friction", f"xd = {xd.tolist()}")

    def friction_at(self, J_qx: np.ndarray, xd: np.ndarray) -> np.ndarray:
        """F_fr,x (3,) at the platform velocity xd (3,) with this cycle's J_qx (9, 3), unchecked (for
        an estimator that evaluates the friction at its own velocity estimate)."""
        return self.core.friction(J_qx, xd)

    def motor_torques(self, q: ArrayLike, x: ArrayLike, F_m: ArrayLike) -> np.ndarray:
        """tau_a = J_xqa^T F_m (3,) (Nm) for the platform wrench F_m (N, N, Nm)."""
        return self.jacobian_x_qa(q, x).T @ as_vector(F_m, 3, "F_m")

    def platform_force(self, q: ArrayLike, x: ArrayLike, tau_a: ArrayLike) -> np.ndarray:
        """F_m = J_xqa^-T tau_a (3,) (N, N, Nm): the platform wrench the motor torques (Nm) produce."""
        return np.linalg.solve(self.jacobian_x_qa(q, x).T, as_vector(tau_a, 3, "tau_a"))

    def forward_dynamics(
        self,
        q: ArrayLike,
        x: ArrayLike,
        xd: ArrayLike,
        F_m: ArrayLike,
        F_ext: ArrayLike | None = None,
        smoothing: float = COULOMB_SMOOTHING,
    ) -> np.ndarray:
        """x_dd (3,) (m/s^2, m/s^2, rad/s^2) from eq. (4): M_x x_dd = F_m + F_ext - C_x xd - g_x - F_fr,x."""
        xd = as_vector(xd, 3, "xd")
        rhs = (
            as_vector(F_m, 3, "F_m")
            - self.coriolis_matrix(q, x, xd) @ xd
            - self.gravity(q, x)
            - self.friction(q, x, xd, smoothing)
        )
        if F_ext is not None:
            rhs = rhs + as_vector(F_ext, 3, "F_ext")
        return np.linalg.solve(self.mass_matrix(q, x), rhs)

    # ---------------------------------------------------- one controller cycle
    def update(
        self, qa: ArrayLike, qd_a: ArrayLike, x_guess: ArrayLike | None = None, q_guess: ArrayLike | None = None
    ) -> ModelState:
        """FK, Jacobians, M_x, C_x, g_x, F_fr,x for one control cycle from the measured active joints.

        ``qa`` (3,) rad and ``qd_a`` (3,) rad/s are the measured active joint angles and
        velocities; x_dot = J_xqa qd_a. The FK is seeded as in ``forward_kinematics``: from the
        measured passive joints in ``q_guess`` (9,) or from ``x_guess`` (3,) (the previous
        cycle's pose). Raises like the individual calls.
        """
        qa = as_vector(qa, 3, "qa")
        qd_a = as_vector(qd_a, 3, "qd_a")
        st = self.update_unchecked(qa, qd_a, self._fk_seed(qa, q_guess, x_guess))
        for a in (st.xd, st.C, st.F_fr):
            _finite_result(a, "update", f"qd_a = {qd_a.tolist()}")
        return st

    def update_unchecked(self, qa: np.ndarray, qd_a: np.ndarray, x0: np.ndarray) -> ModelState:
        """``update`` without input validation, for a caller that validated the measurement
        (the controller's supervisor): float arrays of shape (3,), finite; x0 the FK's seed."""
        r = self.core.model_update(qa, qd_a, x0)
        if r.status != kin.Status.OK:
            raise update_error(r.status, qa, r.x, r.q, r.fk_step, r.type1_min, r.type2)
        return ModelState.of(r)


def update_error(
    status: _core.Status, qa: np.ndarray, x: np.ndarray, q: np.ndarray, fk_step: float, type1_min: float, type2: float
) -> ParasafeError:
    """The error of a model update that ended with ``status`` (not OK): a ``SingularityError`` at a
    type-I or type-II singularity, else the forward kinematics' error. Also the text of the
    supervisor's trip on a failed model (control.supervisor.core_trip_message)."""
    if status == kin.Status.SINGULAR2:
        return SingularityError(f"type-II singularity at x={x.tolist()} (measure {type2:.2e}) for qa={qa.tolist()}")
    if status == kin.Status.SINGULAR1:
        return SingularityError(
            f"type-I singularity (|sin qp| = {type1_min:.2e}) at x={x.tolist()} for qa={qa.tolist()}"
        )
    try:
        kin.raise_fk_status(status, qa, x, q, fk_step)
    except ParasafeError as exc:
        return exc
    raise AssertionError("raise_fk_status returned")  # it always raises


def _finite_result(a: np.ndarray, what: str, inputs: str) -> np.ndarray:
    """``a``, or InputError when finite but absurdly large inputs overflowed it to inf/NaN."""
    if not np.all(np.isfinite(a)):
        raise InputError(
            f"{what}: the result overflows (not finite) for {inputs}; velocities this large are beyond any robot"
        )
    return a


def load_robot(path: str | Path | None = None) -> Robot:
    """The robot described by the robot file (TOML, docs/robot_file.md) at ``path``; without an
    argument, the shipped test bench. Raises ``ConfigError`` naming file, key and value."""
    return Robot(read_params(path))


__all__ = ["Robot", "ModelState", "load_robot", "update_error", "N_CHAINS"]
