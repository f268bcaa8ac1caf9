"""The MuJoCo model of the planar 3-RRR test bench, built in code (MjSpec) from the robot file.

Structure: three legs are kinematic trees from the base (hinge qa_i at A_i,
hinge qp_i at the elbow); the platform is a separate body on planar joints
(slide x, slide y, hinge phi) closed to every leg by a `connect` equality at
the coupling joint C_i (a point constraint: it leaves the rotation free, which
is the passive coupling joint qc_i). 6 + 3 joints, 3 x 2 closing constraints
in the plane: 3 degrees of freedom, as the robot has.

Obstacles (sim.obstacles) are vertical capsules (pads) on two slide joints with a spring of the
body region's stiffness to a core, which is welded to ground or itself on a spring to its
anchor: the compliance is modelled physically, and the robot-obstacle contact itself is made
hard (see CONTACT_SOLIMP), so the contact force at rest equals stiffness x deflection.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from ..control.settings import ImuMount
from ..model.params import N_CHAINS, RobotParams

# Physics at 0.5 ms, two substeps per 1 kHz control cycle.
TIMESTEP = 5e-4
# Loop closure: a constraint time constant of 2 timesteps (MuJoCo's stability
# limit) and an impedance close to 1 make the connect constraints nearly rigid:
# the closure error is (1-d)/d of the load-induced acceleration over k.
EQUALITY_SOLREF = (2 * TIMESTEP, 1.0)
EQUALITY_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)
# Robot-obstacle contacts: hard (stiffness >> any obstacle spring), so the
# compliance a contact sees is the obstacle's physical spring.
CONTACT_SOLREF = (2 * TIMESTEP, 1.0)
CONTACT_SOLIMP = (0.99, 0.999, 0.001, 0.5, 2.0)

LINK_RADIUS = 0.02  # m, capsule radius of the links (bench: 40 mm profiles)
# The platform collides as a disc of this radius (a sphere, whose cross-section
# in the robot's plane is the disc: sphere-capsule contacts are analytic in
# MuJoCo). It covers the coupling joints (0.107 m) with a 43 mm rim, so a platform
# contact does not touch the ends of the links (capsule radius 20 mm).
PLATFORM_COLLISION_RADIUS = 0.15
OBSTACLE_HALF_HEIGHT = 0.08

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 1, 0  # robot geoms never collide with each other
OBSTACLE_CONTYPE, OBSTACLE_CONAFFINITY = 0, 1  # obstacles collide with the robot only


@dataclass(frozen=True)
class ObstacleBody:
    """Physical description of one obstacle for the builder, SI units (sim.obstacles gives the
    semantics): contact pads, each on a planar spring to a core; the core is ground
    (``core_mass`` None: a fixed mount) or a mass on a planar spring to the anchor (held)."""

    name: str
    position: tuple[float, float]  # anchor = rest position of the centre, m
    radius: float  # m, the object's outer radius (drawn)
    pads: tuple  # ((direction (2,) from the centre, pad radius m), ...): the contact geometry
    pad_stiffness: float  # N/m, each pad's spring to the core in x and y
    pad_mass: float = 0.02  # kg
    pad_damping_ratio: float = 0.3  # of a pad's own spring-mass mode
    core_mass: float | None = None  # kg; None: the core is welded to ground
    core_stiffness: float = 0.0  # N/m, the core's spring to the anchor (held)
    core_damping_ratio: float = 1.0
    friction: float = 0.0  # Coulomb coefficient of the robot-obstacle contact (0: frictionless)


TOP_CAMERA_FOVY = 45.0  # deg
TOP_CAMERA_HEIGHT = 0.8 / np.tan(np.deg2rad(TOP_CAMERA_FOVY / 2))  # m: +-0.8 m visible at z = 0


def _visual(spec: mujoco.MjSpec) -> None:
    """Rendering settings only (offscreen buffer, lighting, antialiasing): no effect on the physics."""
    v = spec.visual
    v.global_.offwidth = 1280
    v.global_.offheight = 960
    v.headlight.ambient = [0.35, 0.35, 0.35]
    v.headlight.diffuse = [0.35, 0.35, 0.35]
    v.headlight.specular = [0.05, 0.05, 0.05]
    v.quality.offsamples = 4
    v.map.stiffness = 300.0  # mouse perturbation spring (viewer): a firmer push per cm of drag


def _quat_z(angle: float) -> list[float]:
    return [np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)]


def _body_inertia(mass: float, inertia_z: float) -> list[float]:
    # Only the z inertia acts (every joint is about z or in the plane); x and y
    # get the same value so the inertia is valid (triangle inequality).
    return [inertia_z, inertia_z, inertia_z]


def _add_link(
    parent,
    name: str,
    pos,
    quat,
    mass: float,
    com: float,
    inertia: float,
    length: float,
    joint: str,
    viscous: float,
    coulomb: float,
    rgba,
):
    """A link body on a hinge about z at its proximal end, its centre of mass on its x axis, and
    a capsule from the hinge to the distal joint as collision geometry (geom_<name>)."""
    body = parent.add_body(name=name, pos=pos, quat=quat)
    body.mass = mass
    body.ipos = [com, 0, 0]
    body.inertia = _body_inertia(mass, inertia)
    body.explicitinertial = True
    body.add_joint(name=joint, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1], damping=viscous, frictionloss=coulomb)
    body.add_geom(
        name=f"geom_{name}",
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, 0, length, 0, 0],
        size=[LINK_RADIUS, 0, 0],
        rgba=rgba,
        contype=ROBOT_CONTYPE,
        conaffinity=ROBOT_CONAFFINITY,
        mass=0,
    )
    return body


IMU_SITE = "imu"
IMU_ACCELEROMETER, IMU_GYRO = "imu_accelerometer", "imu_gyro"


def _add_imu(spec: mujoco.MjSpec, platform, mount: ImuMount) -> None:
    """A platform IMU: a site at the mounting, with MuJoCo's accelerometer (specific force in the
    site frame) and gyro (angular velocity in the site frame) on it. sim.imu adds the part's noise."""
    platform.add_site(
        name=IMU_SITE,
        pos=[mount.position[0], mount.position[1], 0.0],
        quat=_quat_z(mount.yaw),
        size=[0.006, 0, 0],
        rgba=[0.1, 0.1, 0.1, 1],
    )
    for name, kind in (
        (IMU_ACCELEROMETER, mujoco.mjtSensor.mjSENS_ACCELEROMETER),
        (IMU_GYRO, mujoco.mjtSensor.mjSENS_GYRO),
    ):
        spec.add_sensor(name=name, type=kind, objtype=mujoco.mjtObj.mjOBJ_SITE, objname=IMU_SITE)


def build_spec(p: RobotParams, obstacles: tuple[ObstacleBody, ...] = (), imu: ImuMount | None = None) -> mujoco.MjSpec:
    """The twin's model; ``imu``: the mounting of a platform IMU, or None for none. The order in
    which elements are added fixes their ids: keep it."""
    spec = mujoco.MjSpec()
    spec.modelname = p.name
    _options(spec, p)
    _visual(spec)
    _scene(spec.worldbody)
    _legs(spec.worldbody, p)
    _platform(spec, p, imu)
    _closures_and_motors(spec, p)
    if not obstacles:  # nothing the robot can touch (its own geoms never collide): skip collision detection
        spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    for ob in obstacles:
        _add_obstacle(spec.worldbody, ob)
    _robot_contacts(spec)
    return spec


def _options(spec: mujoco.MjSpec, p: RobotParams) -> None:
    spec.option.timestep = TIMESTEP
    spec.option.gravity = list(p.gravity)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.iterations = 100
    spec.option.tolerance = 1e-12
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC


def _scene(world) -> None:
    """Light, floor and the top camera."""
    # Seen from above: one directional light straight down, no shadows (they fall under the
    # bodies in a top view and cost most of a software renderer's frame time).
    world.add_light(
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        pos=[0, 0, 3],
        dir=[0, 0, -1],
        diffuse=[0.55, 0.55, 0.55],
        specular=[0.1, 0.1, 0.1],
        castshadow=False,
    )
    world.add_geom(
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[2.0, 2.0, 0.01],
        pos=[0, 0, -0.1],
        rgba=[0.93, 0.93, 0.93, 1],
        contype=0,
        conaffinity=0,
    )
    # Top view framing the whole robot (base joints at ~0.69 m, motors 0.04 m): the vertical
    # field of view covers +-0.8 m at z = 0, wider images see more on the sides.
    world.add_camera(name="top", pos=[0, 0, TOP_CAMERA_HEIGHT], quat=[1, 0, 0, 0], fovy=TOP_CAMERA_FOVY)


def _legs(world, p: RobotParams) -> None:
    """Per chain: the base's motor housing, link 1 on the active joint, link 2 on the passive elbow."""
    A = p.base_joints
    colors = ([0.85, 0.33, 0.1, 1], [0.1, 0.45, 0.8, 1], [0.2, 0.65, 0.3, 1])
    for i in range(N_CHAINS):
        k = i + 1
        world.add_geom(
            name=f"base{k}",
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            size=[0.04, 0.02, 0],
            pos=[A[i, 0], A[i, 1], -0.03],
            rgba=[0.3, 0.3, 0.3, 1],
            contype=0,
            conaffinity=0,
        )
        link1 = _add_link(
            world,
            f"link1_{k}",
            [A[i, 0], A[i, 1], 0.0],
            _quat_z(p.base_frame_angle[i]),
            p.m1[i],
            p.c1[i],
            p.i1[i],
            p.l1[i],
            f"qa{k}",
            p.active_viscous[i],
            p.active_coulomb[i],
            colors[i],
        )
        link2 = _add_link(
            link1,
            f"link2_{k}",
            [p.l1[i], 0, 0],
            [1, 0, 0, 0],
            p.m2[i],
            p.c2[i],
            p.i2[i],
            p.l2[i],
            f"qp{k}",
            p.passive_viscous[i],
            p.passive_coulomb[i],
            [c * 0.8 for c in colors[i][:3]] + [1],
        )
        link2.add_site(name=f"leg_end{k}", pos=[p.l2[i], 0, 0], size=[0.01, 0, 0])


def _platform(spec: mujoco.MjSpec, p: RobotParams, imu: ImuMount | None) -> None:
    """The platform: free in the plane (x, y, phi), its collision disc, the coupling sites, the IMU."""
    platform = spec.worldbody.add_body(name="platform", pos=[0, 0, 0])
    platform.mass = p.m_platform
    platform.ipos = [0, 0, 0]
    platform.inertia = _body_inertia(p.m_platform, p.i_platform)
    platform.explicitinertial = True
    platform.add_joint(name="px", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    platform.add_joint(name="py", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[0, 1, 0])
    platform.add_joint(name="pphi", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
    b = p.platform_joints_local
    platform.add_geom(
        name="geom_platform",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        size=[PLATFORM_COLLISION_RADIUS, 0, 0],
        rgba=[0.5, 0.5, 0.55, 0.0],
        group=3,
        contype=ROBOT_CONTYPE,
        conaffinity=ROBOT_CONAFFINITY,
        mass=0,
    )
    platform.add_geom(
        name="visual_platform",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[PLATFORM_COLLISION_RADIUS, 0.01, 0],
        pos=[0, 0, 0.03],
        rgba=[0.5, 0.5, 0.55, 1],
        contype=0,
        conaffinity=0,
        mass=0,
    )
    for i in range(N_CHAINS):
        platform.add_site(name=f"coupling{i + 1}", pos=[b[i, 0], b[i, 1], 0.0], size=[0.012, 0, 0])
    platform.add_site(name="platform_origin", pos=[0, 0, 0], size=[0.008, 0, 0])
    if imu is not None:
        _add_imu(spec, platform, imu)


def _closures_and_motors(spec: mujoco.MjSpec, p: RobotParams) -> None:
    """Each leg's end connected to its coupling site (the closed loop) and its motor."""
    for i in range(N_CHAINS):
        eq = spec.add_equality(
            name=f"close{i + 1}",
            type=mujoco.mjtEq.mjEQ_CONNECT,
            objtype=mujoco.mjtObj.mjOBJ_SITE,
            name1=f"leg_end{i + 1}",
            name2=f"coupling{i + 1}",
        )
        eq.solref = list(EQUALITY_SOLREF)
        eq.solimp = list(EQUALITY_SOLIMP)
        spec.add_actuator(
            name=f"motor{i + 1}",
            target=f"qa{i + 1}",
            trntype=mujoco.mjtTrn.mjTRN_JOINT,
            gear=[1, 0, 0, 0, 0, 0],
            ctrllimited=True,
            ctrlrange=[-p.torque_limit, p.torque_limit],
        )


def _robot_contacts(spec: mujoco.MjSpec) -> None:
    # A contact's parameters are mixed from both geoms; robot geoms carry the same hard values.
    # MuJoCo takes the larger condim and the larger friction of the two geoms: robot geoms are
    # frictionless (condim 1, friction 0) so that the obstacle's own friction setting decides.
    for g in spec.geoms:
        if g.contype == ROBOT_CONTYPE and g.conaffinity == ROBOT_CONAFFINITY and g.name.startswith("geom_"):
            g.solref = list(CONTACT_SOLREF)
            g.solimp = list(CONTACT_SOLIMP)
            g.condim = 1
            g.friction = [0.0, 0.005, 0.0001]


def _planar_spring(body, name: str, stiffness: float, mass: float, damping_ratio: float) -> None:
    """Two slide joints (x, y) with a spring to the body's rest position and a damper of the given
    ratio of the body's own spring-mass mode."""
    damping = 2.0 * damping_ratio * np.sqrt(stiffness * mass)
    for axis, ax in (("x", [1, 0, 0]), ("y", [0, 1, 0])):
        body.add_joint(
            name=f"{name}_{axis}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=ax, stiffness=stiffness, damping=damping
        )


def _add_obstacle(world, ob: ObstacleBody) -> None:
    """Core at the anchor (welded to ground, or on its spring) and the pads on their springs to it."""
    core = world.add_body(name=ob.name, pos=[ob.position[0], ob.position[1], 0.0])
    if ob.core_mass is not None:
        core.mass = ob.core_mass
        core.inertia = [1e-5, 1e-5, 1e-5]
        core.explicitinertial = True
        _planar_spring(core, ob.name, ob.core_stiffness, ob.core_mass, ob.core_damping_ratio)
    core.add_geom(
        name=f"visual_{ob.name}",
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        size=[ob.radius * 0.5, OBSTACLE_HALF_HEIGHT * 0.5, 0],
        rgba=[0.85, 0.55, 0.45, 0.5] if ob.core_mass is not None else [0.5, 0.5, 0.5, 0.5],
        contype=0,
        conaffinity=0,
        mass=0,
    )
    for k, (direction, r_pad) in enumerate(ob.pads):
        offset = (ob.radius - r_pad) * np.asarray(direction, float)
        pad = core.add_body(name=f"{ob.name}_pad{k}", pos=[offset[0], offset[1], 0.0])
        pad.mass = ob.pad_mass
        pad.inertia = [1e-6, 1e-6, 1e-6]
        pad.explicitinertial = True
        _planar_spring(pad, f"{ob.name}_pad{k}", ob.pad_stiffness, ob.pad_mass, ob.pad_damping_ratio)
        _obstacle_geom(pad, f"geom_{ob.name}_pad{k}", r_pad, ob.friction)


def _obstacle_geom(body, name: str, radius: float, friction: float):
    geom = body.add_geom(
        name=name,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0, 0, -OBSTACLE_HALF_HEIGHT, 0, 0, OBSTACLE_HALF_HEIGHT],
        size=[radius, 0, 0],
        rgba=[0.9, 0.7, 0.2, 0.9],
        contype=OBSTACLE_CONTYPE,
        conaffinity=OBSTACLE_CONAFFINITY,
        mass=0,
    )
    geom.solref = list(CONTACT_SOLREF)
    geom.solimp = list(CONTACT_SOLIMP)
    geom.condim = 3 if friction > 0 else 1
    geom.friction = [friction, 0.005, 0.0001]
    return geom


def build_model(
    p: RobotParams, obstacles: tuple[ObstacleBody, ...] = (), imu: ImuMount | None = None
) -> mujoco.MjModel:
    return build_spec(p, obstacles, imu).compile()
