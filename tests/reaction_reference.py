"""The Python implementations of what the core computes at a detection, as they were in the package
before parasafe._core replaced them (contact.line_of_action, contact.clamping, contact.chain's
chain-frame features, contact.features, contact.fnn's folded stack, contact.elbow_opening): kept
here, not in the package, as the independent slow reference of tests/test_core_reaction.py. They
call the model (parasafe.Robot) and the per-chain hypotheses, which have their own equivalence
tests."""

from __future__ import annotations

import json
from itertools import combinations
from pathlib import Path

import numpy as np

from parasafe.contact.chain import chain_hypotheses
from parasafe.contact.elbow_opening import Margins
from parasafe.errors import InputError, ParasafeError

F_MIN = 1e-9

# ------------------------------------------------------------------------------ line of action


def minimal_lever(f, m):
    ff = f[0] * f[0] + f[1] * f[1]
    if ff < F_MIN**2:
        return np.zeros(2)
    return m * np.array([f[1], -f[0]]) / ff


def direction(f):
    n = np.hypot(f[0], f[1])
    return np.zeros(2) if n < F_MIN else np.asarray(f[:2]) / n


def line_of_action(F_ext):
    f = np.asarray(F_ext[:2], float)
    return minimal_lever(f, float(F_ext[2])), direction(f)


def coupling_distances(F_ext, x, r_cJ):
    r, n = line_of_action(F_ext)
    rel = r_cJ - x[:2] - r
    return np.abs(rel[:, 0] * n[1] - rel[:, 1] * n[0])


def retraction_target(x, F_ext, distance):
    return np.asarray(x[:2]) + distance * direction(np.asarray(F_ext[:2], float))


def opening_target(phi, dqp_dphi, gamma):
    return float(phi - np.sign(dqp_dphi) * abs(gamma))


# ------------------------------------------------------------------------------ features


def clamping_angle_gradient(J_qx, chain):
    return -J_qx[1::3][chain - 1]


def elbow_angle_rate(J_qx, chain):
    return float(J_qx[1::3][chain - 1, 2])


def chain_frame_features(robot, F, q, x, J_qx=None):
    q = np.asarray(q, float)
    J = robot.jacobian_q_x(q, x) if J_qx is None else J_qx
    h = chain_hypotheses(J, F)
    e = robot.coupling_joints(q) - robot.elbows(q)
    e /= np.linalg.norm(e, axis=1, keepdims=True)
    sign = np.sign(np.sin(q[1::3]))
    f = h.force
    axial = e @ f
    normal = -sign * (e[:, 0] * f[1] - e[:, 1] * f[0])
    return np.stack([axial, normal, h.tau_active, h.opening_torque(q[1::3]), h.residual], axis=1)


def contact_features(robot, F_ext, q, x, xd=None, J=None):
    """As the package's contact_features; ``J`` replaces robot.jacobian_q_x(q, x) (a test can give
    a chain a singular hypothesis)."""
    F = np.asarray(F_ext, float)
    C = robot.coupling_joints(q)
    d = coupling_distances(F, x, C)
    i = int(np.argmin(d))
    e = C[i] - robot.elbows(q)[i]
    e = e / np.hypot(e[0], e[1])
    n = direction(F[:2])
    J = robot.jacobian_q_x(q, x) if J is None else J
    chain = np.nan_to_num(chain_frame_features(robot, F, q, x, J), nan=0.0, posinf=0.0, neginf=0.0)
    head = [F[0], F[1], F[2], d[0], d[1], d[2], e[0] * n[0] + e[1] * n[1], e[0] * n[1] - e[1] * n[0]]
    closing = 0.0 if xd is None else -float(clamping_angle_gradient(J, i + 1) @ np.asarray(xd, float))
    return np.concatenate([head, chain.ravel(), chain[i], [closing]])


# ------------------------------------------------------------------------------ the folded FNN stack

MAX_ACTIVATION = 700.0


def _layers(arrays, name, n_layers, output, n_classes, columns, n_features):
    mean = np.asarray(arrays[f"{name}_mean"], float)
    scale = np.asarray(arrays[f"{name}_scale"], float)
    Ws = [np.asarray(arrays[f"{name}_W{i}"], float) for i in range(n_layers)]
    bs = [np.asarray(arrays[f"{name}_b{i}"], float) for i in range(n_layers)]
    if output == "logistic":
        Ws[-1], bs[-1] = np.hstack([np.zeros_like(Ws[-1]), Ws[-1]]), np.r_[0.0, bs[-1]]
    first = np.zeros((Ws[0].shape[1], n_features + 1))
    first[:, columns] = (Ws[0] / scale[:, None]).T
    first[:, -1] = bs[0] - (mean / scale) @ Ws[0]
    return [first] + [np.hstack([W.T, b[:, None]]) for W, b in zip(Ws[1:], bs[1:])]


class ReferenceStack:
    """Both networks of a model directory (weights.npz, model.json) as one stack of layers."""

    def __init__(self, model_dir: Path, feature_names: tuple[str, ...]):
        meta = json.loads((Path(model_dir) / "model.json").read_text())
        nets, self.classes = [], {}
        with np.load(Path(model_dir) / "weights.npz") as arrays:
            for key in ("clamping", "chain"):
                spec = meta["networks"][key]
                self.classes[key] = [int(c) for c in spec["classes"]]
                columns = np.array([feature_names.index(f) for f in spec["features"]])
                nets.append(
                    _layers(
                        arrays,
                        key,
                        int(spec["n_layers"]),
                        spec["output"],
                        len(self.classes[key]),
                        columns,
                        len(feature_names),
                    )
                )
        n_in = nets[0][0].shape[1] - 1
        depth = [len(layers) - 1 for layers in nets]
        prev = [slice(0, n_in)] * len(nets)
        self.layers, self.n_tanh = [], []
        for k in range(max(depth)):
            active = [j for j in range(len(nets)) if k < depth[j]]
            carried = [j for j in range(len(nets)) if k >= depth[j]]
            width = {j: nets[j][k].shape[0] if k < depth[j] else prev[j].stop - prev[j].start for j in active + carried}
            M = np.zeros((sum(width.values()), max(s.stop for s in prev) + 1))
            row, new = 0, list(prev)
            for j in active + carried:
                rows = slice(row, row + width[j])
                if j in active:
                    M[rows, prev[j]], M[rows, -1] = nets[j][k][:, :-1], nets[j][k][:, -1]
                else:
                    M[rows, prev[j]] = np.eye(width[j])
                new[j], row = rows, row + width[j]
            self.layers.append(M)
            self.n_tanh.append(sum(width[j] for j in active))
            prev = new
        outs = [layers[-1] for layers in nets]
        self.out = np.zeros((sum(o.shape[0] for o in outs), max(s.stop for s in prev) + 1))
        self.slices, row = [], 0
        for j, o in enumerate(outs):
            rows = slice(row, row + o.shape[0])
            self.out[rows, prev[j]], self.out[rows, -1] = o[:, :-1], o[:, -1]
            self.slices.append(rows)
            row = rows.stop
        self.bound = float(np.abs(self.out).sum(axis=1).max())
        self.group_sum = np.zeros((row, row))
        for rows in self.slices:
            self.group_sum[rows, rows] = 1.0

    def predict_proba(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(p_clamping (n,), p_chain (n, k)) for rows X (n, 29)."""
        h = np.vstack([np.asarray(X, float).T, np.ones(len(X))])
        for M, n in zip(self.layers, self.n_tanh):
            out = M @ h
            out[:n] = np.tanh(out[:n])
            h = np.vstack([out, np.ones(h.shape[1])])
        e = np.exp(self.out @ h)
        P = e / (self.group_sum @ e)
        s_clamp, s_chain = self.slices
        return P[s_clamp.start + self.classes["clamping"].index(1)], P[s_chain].T


# ------------------------------------------------------------------------------ elbow opening

PATH_SAMPLES = 4
MAX_HALVINGS = 6
INCREMENT = np.deg2rad(2.0)
LEVERS = (0.05, 0.15)


def with_room(m: Margins) -> Margins:
    return Margins(
        type1_min=1.25 * m.type1_min,
        type2_min=1.25 * m.type2_min,
        joint_limit_margin=m.joint_limit_margin + np.deg2rad(3.0),
        workspace_xy=0.9 * m.workspace_xy,
        workspace_phi=0.9 * m.workspace_phi,
        chain_distance_min=m.chain_distance_min + 0.01,
        step_length_max=m.step_length_max,
        step_rotation_max=m.step_rotation_max,
    )


def _min_norm(rows, rhs, w):
    Rw = rows / w
    return Rw.T @ np.linalg.solve(rows @ Rw.T, rhs)


def min_norm_with_inequalities(rows, rhs, w):
    best, best_norm = None, np.inf
    m = len(rows)
    for k in range(1, min(3, m) + 1):
        for S in combinations(range(m), k):
            R = rows[list(S)]
            if np.linalg.matrix_rank(R) < k:
                continue
            dx = _min_norm(R, rhs[list(S)], w)
            norm = float(dx @ (w * dx))
            if norm < best_norm and np.all(rows @ dx >= rhs - 1e-12 * (1.0 + np.abs(rhs))):
                best, best_norm = dx, norm
    return best


def constraints(robot, q, x, chain, angle, clearance):
    J = robot.jacobian_q_x(q, x)
    i = chain - 1
    A, B, C = robot.base_joints()[i], robot.elbows(q)[i], robot.coupling_joints(q)[i]
    l1, l2 = float(np.linalg.norm(A - B)), float(np.linalg.norm(C - B))
    e1, e2 = (A - B) / l1, (C - B) / l2
    cross = e1[0] * e2[1] - e1[1] * e2[0]
    n1 = np.sign(cross) * np.array([-e1[1], e1[0]])
    n2 = -np.sign(cross) * np.array([-e2[1], e2[0]])
    rows, rhs = [clamping_angle_gradient(J, chain)], [angle]
    for link, n, length in ((1, n1, l1), (2, n2, l2)):
        for lever in LEVERS:
            s = 1.0 - lever / length if link == 1 else lever / length
            rows.append(-(n @ robot.contact_jacobian(q, x, chain, link, s)))
            rhs.append(clearance)
    return np.array(rows), np.array(rhs)


def linear_step(robot, q, x, chain, angle, clearance, w):
    rows, rhs = constraints(robot, q, x, chain, angle, clearance)
    return min_norm_with_inequalities(rows, rhs, w)


def within(robot, x, m):
    if abs(x[0]) > m.workspace_xy or abs(x[1]) > m.workspace_xy or abs(x[2]) > m.workspace_phi:
        return "workspace"
    try:
        q = robot.inverse_kinematics(x)
    except ParasafeError:
        return "no inverse kinematics"
    if np.any(robot.active_limit_margin(q) < m.joint_limit_margin):
        return "joint limit"
    if np.abs(np.sin(q[1::3])).min() < m.type1_min:
        return "type-I singularity"
    if robot.type2_measure(q, x) < m.type2_min:
        return "type-II singularity"
    if robot.chain_distance(q) < m.chain_distance_min:
        return "self-collision"
    return None


def _followed_step(robot, x, chain, angle, clearance, w, increments: list | None = None):
    xi = np.array(x, float)
    q0 = robot.inverse_kinematics(xi)
    whole = linear_step(robot, q0, xi, chain, angle, clearance, w)
    if whole is None:
        raise ParasafeError("no step opens the elbow with both links moving off the object")
    opening = float(clamping_angle_gradient(robot.jacobian_q_x(q0, xi), chain) @ whole)
    n = max(1, int(np.ceil(max(angle, opening) / INCREMENT)))
    if increments is not None:
        increments.append(n)
    for _ in range(n):
        dx = linear_step(robot, robot.inverse_kinematics(xi), xi, chain, angle / n, clearance / n, w)
        if dx is None:
            raise ParasafeError("no step opens the elbow with both links moving off the object")
        xi = xi + dx
    return xi - x


def opening_step(robot, q, x, chain, angle, clearance, margins, increments: list | None = None):
    """(target or None, opening, link1_away, notes); ``increments`` collects each attempt's n."""
    q, x = np.asarray(q, float), np.asarray(x, float)
    margins = with_room(margins)
    i = chain - 1
    r_p = float(np.mean(robot.params.platform_radius))
    w = np.array([1.0, 1.0, r_p**2])
    sign = np.sign(np.sin(q[3 * i + 1]))
    notes: list[str] = []
    for _ in range(MAX_HALVINGS + 1):
        try:
            dx = _followed_step(robot, x, chain, angle, clearance, w, increments)
            length, turn, scale = np.hypot(dx[0], dx[1]), abs(dx[2]), 1.0
            if length > margins.step_length_max:
                scale = margins.step_length_max / length
            if turn * scale > margins.step_rotation_max:
                scale = margins.step_rotation_max / turn
            if scale < 1.0:
                dx = scale * dx
        except (ParasafeError, InputError) as exc:
            bad = str(exc) if "both links" in str(exc) else "no inverse kinematics"
        else:
            bad = next(
                (
                    why
                    for s in np.linspace(1.0, 1.0 / PATH_SAMPLES, PATH_SAMPLES)
                    if (why := within(robot, x + s * dx, margins))
                ),
                None,
            )
        if bad is None:
            target = x + dx
            q1 = robot.inverse_kinematics(target)
            opened = (np.pi - q1[3 * i + 1]) - (np.pi - q[3 * i + 1])
            return target, float(opened), float(-sign * (q1[3 * i] - q[3 * i])), notes
        notes.append(f"elbow opening by {np.rad2deg(angle):.2f} deg leaves the limits ({bad}): halved")
        angle, clearance = 0.5 * angle, 0.5 * clearance
    return None, 0.0, 0.0, notes + ["no elbow opening inside the limits"]
