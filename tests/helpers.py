"""Test helpers shared by the test modules: pose sampling and finite differences."""

from __future__ import annotations

import fcntl
import subprocess
import sys
from pathlib import Path

import numpy as np

import parasafe
from parasafe.model.geometry import wrap


def random_poses(
    robot,
    n: int,
    seed: int = 0,
    xy: float = 0.15,
    phi_deg: float = 20.0,
    min_sin_qp: float = 0.2,
    max_tries: int | None = None,
):
    """``n`` pairs (x, q) with x uniform in [-xy, xy]^2 x [-phi_deg, phi_deg] (deg) whose inverse
    kinematics succeeds, whose elbows satisfy |sin qp_i| > min_sin_qp and whose active joints are
    inside the limits. Deterministic for a given seed."""
    rng = np.random.default_rng(seed)
    out = []
    tries = 0
    max_tries = max_tries if max_tries is not None else 50 * n
    while len(out) < n:
        tries += 1
        if tries > max_tries:
            raise RuntimeError(f"only {len(out)} of {n} poses accepted after {max_tries} draws")
        x = np.array([rng.uniform(-xy, xy), rng.uniform(-xy, xy), np.deg2rad(rng.uniform(-phi_deg, phi_deg))])
        try:
            q = robot.inverse_kinematics(x)
        except parasafe.ParasafeError:
            continue
        if np.min(np.abs(np.sin(q[1::3]))) <= min_sin_qp or np.any(robot.active_limit_margin(q) < 0):
            continue
        out.append((x, q))
    return out


def central_difference(f, x0, h: float = 1e-6, angles=None):
    """Jacobian of f at x0 by central differences; ``angles`` = boolean mask of the outputs
    that are angles (their differences are wrapped)."""
    x0 = np.asarray(x0, dtype=float)
    cols = []
    for j in range(x0.size):
        e = np.zeros_like(x0)
        e[j] = h
        d = np.asarray(f(x0 + e), dtype=float) - np.asarray(f(x0 - e), dtype=float)
        if angles is not None:
            d = np.where(angles, wrap(d), d)
        cols.append(d / (2.0 * h))
    return np.stack(cols, axis=-1)


def rel_err(a, b) -> float:
    """||a - b|| / ||b|| (Frobenius)."""
    return float(np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b))


# Contact geometry worked out from the robot file's numbers, independent of parasafe.contact


def coupling_joints_from_platform(robot, x):
    """(3, 2) C_i = p + R(phi) b_i: the coupling joints as points of the platform (the serial
    chains are not used)."""
    p = robot.params
    c, s = np.cos(x[2]), np.sin(x[2])
    b = np.stack([p.platform_radius * np.cos(p.platform_angle), p.platform_radius * np.sin(p.platform_angle)], axis=1)
    return x[:2] + b @ np.array([[c, -s], [s, c]]).T


def link2_directions(robot, q):
    """(3, 2) unit vectors elbow -> coupling joint: link 2 is at the absolute angle
    psi_i + qa_i + qp_i."""
    a = robot.params.base_frame_angle + q[0::3] + q[1::3]
    return np.stack([np.cos(a), np.sin(a)], axis=1)


def distance_to_line_of_action(F, x, points):
    """Distance of ``points`` (n, 2) from the line of the wrench F = [f, m_z] given at the platform
    origin x: the line is the set of p with (p - x) x f = m_z, so d = |(p - x) x f - m_z| / |f|."""
    rel = points - x[:2]
    return np.abs(rel[:, 0] * F[1] - rel[:, 1] * F[0] - F[2]) / np.hypot(F[0], F[1])


def wrench_through(point, x, f):
    """[f_x, f_y, m_z] at the platform origin of a force f whose line passes through ``point``."""
    r = point - x[:2]
    return np.array([f[0], f[1], r[0] * f[1] - r[1] * f[0]])


def frictionless(params):
    """Robot parameters without any joint friction."""
    zero = [0.0] * 3
    return params.with_changes(active_viscous=zero, active_coulomb=zero, passive_viscous=zero, passive_coulomb=zero)


def true_friction_wrench(twin) -> np.ndarray:
    """(3,) the twin's joint friction (MuJoCo's dry friction constraints and joint damping) in platform
    coordinates, as the model's F_fr,x: G^T tau_fr with tau_fr the torque that resists the motion and G
    the twin's loop-closing velocity map (MuJoCo alone). Read after a step: its last substep's."""
    import mujoco

    d = twin.data
    tau = np.array(d.qfrc_damper)
    for i in range(d.nefc):
        if d.efc_type[i] == mujoco.mjtConstraint.mjCNSTR_FRICTION_DOF:
            tau[d.efc_id[i]] += d.efc_force[i]
    G = twin.loop_velocity_map()  # rows qa1, qp1, ..., qa3, qp3, x, y, phi
    return G[:6].T @ (-tau[twin._robot_dofs[:6]])


def wrench_run(estimator, wrench_of_t, duration, params=None, sensors=None, imu=True, x0=None):
    """Hold x0 under impedance control (no reaction) while the twin's platform feels wrench(t) (N, N,
    Nm at the platform origin, applied over each cycle from the sample time on). Twin and
    controller share ``params`` (no model error). Returns t, F_hat, F_ext, true friction wrench,
    the model's friction wrench (n, 3 each) and the controller."""
    from parasafe.control.controller import Controller, ControllerSettings
    from parasafe.control.planner import ReactionSettings
    from parasafe.control.trajectory import hold
    from parasafe.sim.imu import ImuSettings
    from parasafe.sim.sensors import SensorSettings
    from parasafe.sim.twin import Twin

    robot = parasafe.Robot(params) if params is not None else parasafe.load_robot()
    x0 = np.zeros(3) if x0 is None else np.asarray(x0, float)
    sensors = sensors if sensors is not None else SensorSettings(torque_noise=0.0, noise_scale=0.0)
    twin = Twin(robot.params, sensors=sensors, x0=x0, imu=ImuSettings() if imu else None)
    ctl = Controller(
        robot, hold(x0), ControllerSettings(estimator=estimator, reaction=ReactionSettings(strategy="none"))
    )
    body = twin.model.body("platform").id
    meas = twin.last_measurement
    rows = []
    for _ in range(int(round(duration / 1e-3))):
        w = np.asarray(wrench_of_t(meas.t), float)
        twin.data.xfrc_applied[body] = [w[0], w[1], 0.0, 0.0, 0.0, w[2]]
        cmd = ctl.step(meas)
        t = meas.t
        model_friction = ctl.cycle.model.F_fr.copy()
        meas = twin.step(cmd.tau)
        rows.append((t, cmd.F_hat.copy(), w, true_friction_wrench(twin), model_friction))
    t, F_hat, F_ext, fr_true, fr_model = (np.array(c) for c in zip(*rows))
    return t, F_hat, F_ext, fr_true, fr_model, ctl


def sklearn_pipeline(arrays, spec: dict, name: str):
    """Pipeline(StandardScaler, MLPClassifier) rebuilt from the stored arrays of network ``name``
    (the weights file's documented keys), so scikit-learn's own predict_proba can be asked."""
    from sklearn.neural_network import MLPClassifier
    from sklearn.pipeline import Pipeline
    from sklearn.preprocessing import LabelBinarizer, StandardScaler

    n = int(spec["n_layers"])
    scaler = StandardScaler()
    scaler.mean_, scaler.scale_ = arrays[f"{name}_mean"], arrays[f"{name}_scale"]
    scaler.var_, scaler.n_features_in_, scaler.n_samples_seen_ = scaler.scale_**2, scaler.mean_.size, 1
    mlp = MLPClassifier(hidden_layer_sizes=tuple(spec["hidden_layer_sizes"]), activation=spec["activation"])
    mlp.coefs_ = [arrays[f"{name}_W{i}"] for i in range(n)]
    mlp.intercepts_ = [arrays[f"{name}_b{i}"] for i in range(n)]
    mlp.n_layers_, mlp.n_outputs_, mlp.out_activation_ = n + 1, mlp.coefs_[-1].shape[1], spec["output"]
    mlp.classes_, mlp.n_features_in_ = np.array(spec["classes"]), scaler.mean_.size
    mlp._label_binarizer = LabelBinarizer().fit(mlp.classes_)
    return Pipeline([("scale", scaler), ("mlp", mlp)])


CPP_BUILD = Path(__file__).resolve().parents[1] / "build" / "cpp-tests"


def run_cpp_test(target: str, *args: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """Build src/core/tests/``target``.cpp against the core's sources (one CMake build directory for
    every C++ test, so the core compiles once; a file lock serialises the builds of parallel test
    workers) and run it with ``args``: its exit status and output."""
    CPP_BUILD.mkdir(parents=True, exist_ok=True)
    with open(CPP_BUILD / ".build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        subprocess.run(
            ["cmake", "-G", "Ninja", "-S", str(CPP_BUILD.parents[1]), "-B", str(CPP_BUILD), "-DPARASAFE_CPP_TESTS=ON",
             "-DPARASAFE_PYTHON_MODULE=OFF", f"-DPython_EXECUTABLE={sys.executable}", "-DCMAKE_BUILD_TYPE=Release"],
            check=True, capture_output=True,
        )  # fmt: skip
        subprocess.run(["cmake", "--build", str(CPP_BUILD), "--target", target], check=True, capture_output=True)
    return subprocess.run([str(CPP_BUILD / target), *args], capture_output=True, text=True, timeout=timeout)


def core_planner(robot, task, reaction=None, classifier=None, K=None):
    """The compiled planner (``_core.Planner``) on ``task`` with the default controller settings but
    ``reaction`` (ReactionSettings; control.core_config fills its config), ``classifier`` (a
    compiled one, ``.core`` of a Python classifier, or None) and the task stiffness ``K``."""
    from parasafe import _core
    from parasafe.control.controller import ControllerSettings
    from parasafe.control.core_config import reaction_config
    from parasafe.control.impedance import STIFFNESS_BLEND_S

    s = ControllerSettings()
    qs = s.detection.quasi_static
    return _core.Planner(
        robot.core, task.core, np.asarray(s.stiffness if K is None else K, float),
        reaction_config(s.reaction if reaction is None else reaction), classifier, s.supervisor.margins().core(),
        qs.lever_m, qs.max_distance_m, qs.rest_torque_Nm, STIFFNESS_BLEND_S,
    )  # fmt: skip
