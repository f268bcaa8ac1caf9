"""The checked wrappers of the compiled model (``parasafe._core.Robot``): they turn its status
codes into errors that say what and where. Conventions: docs/design.md."""

from __future__ import annotations

import numpy as np

from .. import _core
from ..errors import ConvergenceError, SingularityError, WorkspaceError
from .geometry import rot

Status = _core.Status


def inverse_kinematics(core: _core.Robot, x: np.ndarray) -> np.ndarray:
    """Closed-form inverse kinematics for the robot file's working mode: x -> q (9,)."""
    status, q, i = core.inverse_kinematics(x)
    if status == Status.OK:
        return q
    exc: WorkspaceError | SingularityError
    if status == Status.UNREACHABLE:
        dist = float(np.linalg.norm(x[:2] + rot(x[2]) @ core.platform_joints[i] - core.base_joints[i]))
        l1, l2 = float(core.l1[i]), float(core.l2[i])
        exc = WorkspaceError(
            f"pose x={x.tolist()} is outside the workspace: chain {i + 1} cannot reach its coupling joint "
            f"(distance {dist:.4f} m, reachable {abs(l1 - l2):.4f}..{l1 + l2:.4f} m)"
        )
    else:  # SINGULAR1
        exc = SingularityError(
            f"pose x={x.tolist()} is a type-I singularity of chain {i + 1} (leg stretched or folded)"
        )
    exc.chain = int(i)
    raise exc


def forward_kinematics(core: _core.Robot, qa: np.ndarray, x0: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """Newton-Raphson on the reduced constraints from the seed x0: qa -> (x, q, iterations).
    ``ConvergenceError`` instead of a pose that does not close the loops or lies in another
    working or assembly mode."""
    status, x, q, it, step = core.forward_kinematics(qa, x0)
    if status != Status.OK:
        raise_fk_status(status, qa, x, q, step)
    return x, q, it


def raise_fk_status(status: _core.Status, qa: np.ndarray, x: np.ndarray, q: np.ndarray, step: float) -> None:
    """Raise the error of a failed forward kinematics."""
    if status == Status.SINGULAR2:
        raise SingularityError(f"forward kinematics: type-II singular at x={x.tolist()}, qa={qa.tolist()}")
    if status == Status.NO_CONVERGENCE:
        raise ConvergenceError(
            f"forward kinematics did not converge in {_core.FK_MAX_ITER} iterations for qa={qa.tolist()} "
            f"(last step {step:.3e}); the guess is too far from the pose or the pose is unreachable"
        )
    if status == Status.WRONG_MODE:
        raise ConvergenceError(
            f"forward kinematics converged to a pose that is not in the working mode (qp={q[1::3].tolist()}) "
            f"for qa={qa.tolist()}"
        )
    raise ConvergenceError(
        f"forward kinematics converged to another assembly mode (x={x.tolist()}, across a type-II "
        f"singularity from the home pose) for qa={qa.tolist()}"
    )


def jacobian_q_x(core: _core.Robot, q: np.ndarray, phi: float) -> np.ndarray:
    """J_qx (9, 3), eq. (1); ``SingularityError`` at a type-I singularity."""
    J, worst = core.jacobian_q_x(q, phi)
    if worst < _core.TYPE1_SINGULAR:
        qp = q[1::3]
        i = int(np.argmin(np.abs(np.sin(qp))))
        raise SingularityError(f"type-I singularity of chain {i + 1} (qp = {np.rad2deg(qp[i]):.3f} deg)")
    return J


def jacobian_x_qa(core: _core.Robot, qa: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, float]:
    """J_xqa (3, 3) of eq. (2) from the reduced constraints, and the type-II measure."""
    status, J, measure = core.jacobian_x_qa(qa, x)
    if status != Status.OK:
        raise SingularityError(f"type-II singularity at x={np.asarray(x).tolist()} (measure {measure:.2e})")
    return J, float(measure)


def elbow_rows(J_qx: np.ndarray) -> np.ndarray:
    """(3, 3) d qp_i / d x: the passive-joint rows of J_qx (eq. 1), chain i in row i - 1. The
    clamping angle pi - qp_i of chain i changes with -row i - 1; its phi entry is eq. (20)'s."""
    return J_qx[1::3]


def type1_measure(qp: np.ndarray) -> np.ndarray:
    """|sin qp_i| per chain: zero when leg i is stretched or folded (type-I, serial singularity)."""
    return np.abs(np.sin(qp))
