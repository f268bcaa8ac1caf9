"""The digital twin: MuJoCo physics of the test bench, its sensors and its obstacles."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from ..control.io import Measurement
from ..errors import InputError, ParasafeError
from ..model.geometry import wrap
from ..model.params import N_CHAINS, RobotParams
from ..model.robot import Robot
from ..model.validation import as_number, as_vector
from .builder import IMU_ACCELEROMETER, IMU_GYRO, TIMESTEP, build_model
from .imu import Imu, ImuSettings
from .obstacles import Obstacle
from .sensors import Sensors, SensorSettings

CONTROL_DT = 1e-3  # s, the bench's 1 kHz cycle
# the robot's bodies that can touch an obstacle, in the order of ContactReading.body_force's columns
BODIES = ("platform",) + tuple(f"chain{i + 1}_link{k}" for i in range(N_CHAINS) for k in (1, 2))


@dataclass
class ContactReading:
    """Ground truth of the robot's contacts at one instant (the bench's force-torque sensor, and more).

    Forces are those the robot exerts on the obstacles (N, world frame).
    """

    force: np.ndarray  # (n_obstacles,) f_C, the sensor's reading: |total force| (collision),
    # the larger of the two link forces on the object (clamping)
    squeeze: np.ndarray  # (n_obstacles,) clamping: the smaller of the two link forces (0 unless both touch)
    total: np.ndarray  # (n_obstacles, 2) total force on each obstacle
    points: np.ndarray  # (k, 2) contact points
    forces: np.ndarray  # (k, 2) force of each contact point
    bodies: list  # (k,) robot body of each contact: "platform" or "chain{i}_link{k}"
    obstacle: np.ndarray  # (k,) obstacle index of each contact
    wrench_x: np.ndarray  # (3,) true external wrench the environment exerts on the platform coordinates
    # (Twin.platform_wrench: from MuJoCo's contact and loop-closure Jacobians, not the controller's model)
    body_force: np.ndarray  # (n_obstacles, len(BODIES)) |force| each robot body exerts on each obstacle

    @property
    def max_force(self) -> float:
        return float(self.force.max()) if self.force.size else 0.0


class Twin:
    """MuJoCo twin of the bench driven at 1 kHz by motor torques.

    ``params`` are the twin's *true* parameters (see sim.settings.ParameterPerturbation); the
    controller may use different ones. ``imu``: the platform IMU (sim.imu; noise scaled and seeded
    with ``sensors``), or None for a robot without one (``Measurement.imu`` stays None).
    """

    def __init__(
        self,
        params: RobotParams,
        obstacles: tuple[Obstacle, ...] | list = (),
        sensors: SensorSettings = SensorSettings(),
        x0=None,
        control_dt: float = CONTROL_DT,
        torque_scale: float = 1.0,
        imu: ImuSettings | None = ImuSettings(),
    ):
        if not isinstance(params, RobotParams):
            raise InputError(f"params must be RobotParams (parasafe.load_robot(...).params), got {params!r}")
        if not isinstance(sensors, SensorSettings):
            raise InputError(f"sensors must be SensorSettings, got {sensors!r}")
        for ob in obstacles:
            if not isinstance(ob, Obstacle):
                raise InputError(f"obstacles must be Obstacle instances, got {ob!r}")
        if imu is not None and not isinstance(imu, ImuSettings):
            raise InputError(f"imu must be ImuSettings or None, got {imu!r}")
        n_sub = as_number(control_dt, "control_dt", low=0, low_open=True) / TIMESTEP
        if abs(n_sub - round(n_sub)) > 1e-9 or round(n_sub) < 1:
            raise InputError(f"control_dt = {control_dt!r}: must be a multiple of the physics timestep {TIMESTEP} s")
        self.params = params
        self.robot = Robot(params)
        self.obstacles = tuple(obstacles)
        self.imu_settings = imu
        self.model = build_model(
            params, tuple(ob.body(i) for i, ob in enumerate(self.obstacles)), None if imu is None else imu.mount
        )
        self.data = mujoco.MjData(self.model)
        self.n_sub = int(round(n_sub))
        self._timestep = float(self.model.opt.timestep)  # read once: a binding's attribute costs a cycle's microsecond
        self.control_dt = control_dt
        self.sensor_settings = sensors
        # actual / commanded torque (torque-constant error)
        self.torque_scale = as_number(torque_scale, "torque_scale", low=0, low_open=True)
        m = self.model
        jid = lambda name: m.joint(name).id  # noqa: E731
        self._qa_adr = np.array([m.jnt_qposadr[jid(f"qa{i + 1}")] for i in range(N_CHAINS)])
        self._qp_adr = np.array([m.jnt_qposadr[jid(f"qp{i + 1}")] for i in range(N_CHAINS)])
        self._q_adr = np.concatenate((self._qa_adr, self._qp_adr))  # the encoders' read, in one index
        self._x_adr = np.array([m.jnt_qposadr[jid(n)] for n in ("px", "py", "pphi")])
        self._qa_dof = np.array([m.jnt_dofadr[jid(f"qa{i + 1}")] for i in range(N_CHAINS)])
        self._qp_dof = np.array([m.jnt_dofadr[jid(f"qp{i + 1}")] for i in range(N_CHAINS)])
        self._x_dof = np.array([m.jnt_dofadr[jid(n)] for n in ("px", "py", "pphi")])
        self._robot_dofs = np.concatenate([np.stack([self._qa_dof, self._qp_dof], 1).reshape(-1), self._x_dof])
        self._site_leg = [m.site(f"leg_end{i + 1}").id for i in range(N_CHAINS)]
        self._site_cpl = [m.site(f"coupling{i + 1}").id for i in range(N_CHAINS)]
        # geom id -> robot body label, and obstacle geom ids
        self._robot_geom: dict[int, str] = {}
        self._label_body: dict[str, int] = {"platform": m.body("platform").id}
        for i in range(N_CHAINS):
            for k in (1, 2):
                label = f"chain{i + 1}_link{k}"
                self._robot_geom[m.geom(f"geom_link{k}_{i + 1}").id] = label
                self._label_body[label] = m.body(f"link{k}_{i + 1}").id
        self._robot_geom[m.geom("geom_platform").id] = "platform"
        self._obstacle_geom = {}
        for j, ob in enumerate(self.obstacles):
            for k in range(ob.n_pads):
                self._obstacle_geom[m.geom(f"geom_obstacle{j}_pad{k}").id] = j
        # per obstacle: qpos addresses (x, y) of the joints between the anchor and its first pad
        # (the held core's spring, if any, and the pad's): their sum is the contact surface's displacement
        names = {m.joint(i).name for i in range(m.njnt)}
        self._obstacle_adr = [
            [
                [
                    m.jnt_qposadr[jid(f"{stage}_{axis}")]
                    for stage in (f"obstacle{j}", f"obstacle{j}_pad0")
                    if f"{stage}_{axis}" in names
                ]
                for axis in ("x", "y")
            ]
            for j in range(len(self.obstacles))
        ]
        if imu is not None:
            acc, gyro = m.sensor(IMU_ACCELEROMETER), m.sensor(IMU_GYRO)
            if int(gyro.adr[0]) != int(acc.adr[0]) + 3:  # sim.builder declares the gyro right after the accelerometer
                raise ParasafeError(
                    f"the twin's IMU sensors are not adjacent (accelerometer at {acc.adr[0]}, gyro at {gyro.adr[0]})"
                )
            self._imu_span = slice(int(acc.adr[0]), int(acc.adr[0]) + 6)  # acc then gyro, read at once
        self._f6 = np.zeros(6)
        self._jacp = np.zeros((3, m.nv))
        self.reset(np.zeros(3) if x0 is None else x0)

    # ---------------------------------------------------------------- state
    def reset(self, x0) -> Measurement:
        """Put the robot at rest at pose x0 (inverse kinematics with the twin's geometry)."""
        q = self.robot.inverse_kinematics(x0)
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[self._qa_adr] = q[0::3]
        d.qpos[self._qp_adr] = q[1::3]
        d.qpos[self._x_adr] = np.asarray(x0, float)
        mujoco.mj_forward(self.model, d)
        self.sensors = Sensors(self.sensor_settings)
        s = self.sensor_settings
        self.imu = (
            None
            if self.imu_settings is None
            else Imu(self.imu_settings, self.control_dt, seed=s.seed, noise_scale=s.noise_scale)
        )
        self.tau_applied = np.zeros(3)
        self.last_measurement = self._measure()
        return self.last_measurement

    @property
    def time(self) -> float:
        return float(self.data.time)

    def true_q(self) -> np.ndarray:
        """(9,) true joint angles [qa, qp, qc] per chain (qc from the platform angle)."""
        qa, qp = self.data.qpos[self._qa_adr], self.data.qpos[self._qp_adr]
        phi = self.data.qpos[self._x_adr[2]]
        qc = wrap(phi - (self.params.base_frame_angle + qa + qp))
        return np.stack([qa, qp, qc], 1).reshape(-1)

    def true_x(self) -> np.ndarray:
        return self.data.qpos[self._x_adr].copy()

    def true_xd(self) -> np.ndarray:
        return self.data.qvel[self._x_dof].copy()

    def true_qd_a(self) -> np.ndarray:
        return self.data.qvel[self._qa_dof].copy()

    def loop_closure_error(self) -> float:
        """m, largest distance between a leg's end and its coupling joint on the platform."""
        xs = self.data.site_xpos.tolist()  # plain floats: on three 3-vectors NumPy's per-call cost is the cost
        return max(math.dist(xs[a], xs[b]) for a, b in zip(self._site_leg, self._site_cpl))

    def joint_mass_matrix(self) -> np.ndarray:
        """Joint-space mass matrix of the robot dofs [qa1, qp1, ..., qa3, qp3, x, y, phi] (9, 9)."""
        M = np.zeros((self.model.nv, self.model.nv))
        mujoco.mj_fullM(self.model, self.data, M)
        idx = self._robot_dofs
        return M[np.ix_(idx, idx)]

    def obstacle_displacement(self, j: int) -> np.ndarray:
        """(2,) displacement of obstacle j's (first) contact pad from its rest position, m: the
        pad's spring plus, for a held obstacle, the core's on the arm."""
        ax, ay = self._obstacle_adr[j]
        return np.array([self.data.qpos[ax].sum(), self.data.qpos[ay].sum()])

    def move_obstacle(self, j: int, position) -> None:
        """Move obstacle j's anchor to ``position`` (2,) m and put it there at rest (its spring
        relaxed), without rebuilding the model; the robot's state is untouched. Park an
        obstacle far from the robot (e.g. 2 m away) for a contact-free stretch. Moving an
        obstacle that is in contact makes the contact vanish (or appear) in one step: move it
        only while the robot stays clear of its old and new places."""
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 0 <= j < len(self.obstacles):
            raise InputError(f"obstacle index must be an integer in [0, {len(self.obstacles)}), got {j!r}")
        pos = as_vector(position, 2, "obstacle position (m)")
        m, d = self.model, self.data
        body = m.body(f"obstacle{j}")
        m.body_pos[body.id, :2] = pos
        # the obstacle's slide joints (and its clamping pads' ones) are relative to the anchor
        for jnt in range(m.njnt):
            b = int(m.jnt_bodyid[jnt])
            if b == body.id or int(m.body_parentid[b]) == body.id:
                d.qpos[m.jnt_qposadr[jnt]] = 0.0
                d.qvel[m.jnt_dofadr[jnt]] = 0.0
        obs = list(self.obstacles)
        obs[j] = dataclasses.replace(obs[j], position=(float(pos[0]), float(pos[1])))
        self.obstacles = tuple(obs)
        mujoco.mj_forward(m, d)

    # ----------------------------------------------------------------- step
    def step(self, tau_cmd) -> Measurement:
        """Apply motor torques for one control cycle and return the sensors' reading at its end.

        Torques are saturated at the motor limit (MuJoCo ctrlrange), like a drive does.
        """
        self.apply_torque(tau_cmd)
        mujoco.mj_step(self.model, self.data, nstep=self.n_sub)
        self.last_measurement = self._measure()
        return self.last_measurement

    def apply_torque(self, tau_cmd) -> None:
        """Set the drives' torque for the physics steps to come: the command times the torque
        constant's error, saturated at the motor limit (``tau_applied``)."""
        tau_cmd = as_vector(tau_cmd, 3, "tau_cmd (Nm)")
        lim = self.params.torque_limit
        # np.clip's result by two ufuncs, cheaper than np.clip's own call on a 3-vector
        self.tau_applied = np.minimum(np.maximum(tau_cmd * self.torque_scale, -lim), lim)
        self.data.ctrl[:] = self.tau_applied

    def imu_reading(self) -> tuple[float, np.ndarray, np.ndarray]:
        """The ideal IMU reading (t_sample s, specific force (3,) m/s^2, angular velocity (3,)
        rad/s, in the sensor frame). MuJoCo computes sensors before it integrates a step: after a
        step the reading belongs to the start of its last substep (after ``reset``: now)."""
        t, raw = self._imu_raw()
        return t, raw[:3], raw[3:]

    def _imu_raw(self) -> tuple[float, np.ndarray]:
        """``imu_reading``'s time stamp and both readings in one (6,) copy, acc then gyro."""
        d = self.data
        t = float(d.time) - (self._timestep if d.time > 0 else 0.0)
        return t, d.sensordata[self._imu_span].copy()

    def _measure(self) -> Measurement:
        d = self.data
        m = self.sensors.read_joints(float(d.time), d.qpos[self._q_adr], self.tau_applied)
        if self.imu is not None:
            m.imu = self.imu.read_joined(*self._imu_raw())
        return m

    # -------------------------------------------------------------- contact
    def contact(self) -> ContactReading:
        """Ground-truth contact forces and the true external wrench on the platform coordinates."""
        m, d = self.model, self.data
        n_ob = len(self.obstacles)
        pts, frc, bodies, obs = [], [], [], []
        for c in range(d.ncon):
            con = d.contact[c]
            g1, g2 = int(con.geom[0]), int(con.geom[1])
            if g1 in self._obstacle_geom and g2 in self._robot_geom:
                j, label, sign = self._obstacle_geom[g1], self._robot_geom[g2], -1.0
            elif g2 in self._obstacle_geom and g1 in self._robot_geom:
                j, label, sign = self._obstacle_geom[g2], self._robot_geom[g1], 1.0
            else:
                continue
            mujoco.mj_contactForce(m, d, c, self._f6)
            # contact frame rows: normal (from geom1 to geom2), then tangents; the
            # force acts on geom2 along +normal. sign=+1: geom2 is the obstacle.
            f = sign * (con.frame.reshape(3, 3).T @ self._f6[:3])
            pts.append(con.pos[:2].copy())
            frc.append(f[:2])
            bodies.append(label)
            obs.append(j)
        points = np.array(pts).reshape(-1, 2)
        forces = np.array(frc).reshape(-1, 2)
        obstacle = np.array(obs, dtype=int)
        total = np.zeros((n_ob, 2))
        f_c = np.zeros(n_ob)
        squeeze = np.zeros(n_ob)
        body_force = np.zeros((n_ob, len(BODIES)))
        for j, ob in enumerate(self.obstacles):
            sel = obstacle == j
            total[j] = forces[sel].sum(axis=0)
            per_body = self._per_body(bodies, sel, forces)
            body_force[j] = [per_body.get(b, 0.0) for b in BODIES]
            if ob.kind == "clamping":
                f_c[j] = max(per_body.values(), default=0.0)
                squeeze[j] = min(
                    per_body.get(f"chain{ob.chain}_link1", 0.0), per_body.get(f"chain{ob.chain}_link2", 0.0)
                )
            else:
                f_c[j] = np.linalg.norm(total[j])
        # the forces on the robot are minus those it exerts on the obstacles
        wrench = self.platform_wrench(points, -forces, bodies) if len(bodies) else np.zeros(3)
        return ContactReading(f_c, squeeze, total, points, forces, bodies, obstacle, wrench, body_force)

    @staticmethod
    def _per_body(bodies: list, sel: np.ndarray, forces: np.ndarray) -> dict:
        """|force| each robot body exerts on one object. A squeeze needs link 1 and link 2 of the
        clamping chain both pressing; one-sided contact is a collision with the object."""
        out: dict[str, np.ndarray] = {}
        for b, s, f in zip(bodies, sel, forces):
            if s:
                out[b] = out.get(b, 0.0) + f
        return {b: float(np.linalg.norm(f)) for b, f in out.items()}

    def loop_velocity_map(self) -> np.ndarray:
        """G (9, 3): velocities of the robot dofs [qa1, qp1, ..., qa3, qp3, x, y, phi] that keep the
        loops closed, from the platform velocity (d_dot = G x_dot), from MuJoCo alone.

        The loop-closing ``connect`` equalities hold leg end = coupling site; their planar rows
        J_eq = [A_legs | A_x] (6, 9) are the difference of the two sites' Jacobians (mj_jacSite).
        J_eq d_dot = 0 gives q_legs_dot = -A_legs^-1 A_x x_dot, so G = [-A_legs^-1 A_x; I]
        (A_legs is block diagonal, one 2x2 block per leg, regular away from type-I singularities)."""
        m, d = self.model, self.data
        J_eq = np.zeros((2 * N_CHAINS, 9))
        for i, (leg, cpl) in enumerate(zip(self._site_leg, self._site_cpl)):
            mujoco.mj_jacSite(m, d, self._jacp, None, leg)
            J_eq[2 * i : 2 * i + 2] = self._jacp[:2, self._robot_dofs]
            mujoco.mj_jacSite(m, d, self._jacp, None, cpl)
            J_eq[2 * i : 2 * i + 2] -= self._jacp[:2, self._robot_dofs]
        A_legs, A_x = J_eq[:, :6], J_eq[:, 6:]
        return np.vstack([-np.linalg.solve(A_legs, A_x), np.eye(3)])

    def platform_wrench(self, points, forces, bodies) -> np.ndarray:
        """(3,) (N, N, Nm) wrench on the platform coordinates of the forces ``forces`` (k, 2) (N)
        acting on the robot at ``points`` (k, 2) (m) of ``bodies`` ("platform" or
        "chain{i}_link{k}"), from MuJoCo alone (independent of the controller's model):

        the generalised forces on the robot dofs are tau = sum_k J_k^T f_k, J_k the Jacobian of
        the point on its body (mj_jac); by virtual work through the loop closure (G of
        ``loop_velocity_map``) they act on the platform coordinates as F_x = G^T tau."""
        m, d = self.model, self.data
        tau = np.zeros(9)
        for p, f, label in zip(np.reshape(points, (-1, 2)), np.reshape(forces, (-1, 2)), bodies):
            if label not in self._label_body:
                raise InputError(f"body must be one of {sorted(self._label_body)}, got {label!r}")
            mujoco.mj_jac(m, d, self._jacp, None, np.array([p[0], p[1], 0.0]), self._label_body[label])
            tau += self._jacp[:2, self._robot_dofs].T @ np.asarray(f, float)
        return self.loop_velocity_map().T @ tau
