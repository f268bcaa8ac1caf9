"""parasafe's real-time core: the 1 kHz cycle, compiled (C++17, Eigen)"""

import enum
from typing import Annotated

import numpy
from numpy.typing import NDArray


compiler: str

class Mode(enum.IntEnum):
    TASK = 0

    REACTION = 1

    ZERO_G = 2

    SAFE_ZERO_G = 3

    SAFE_BRAKE = 4

    SAFE_TORQUE_OFF = 5

class Fault(enum.IntEnum):
    NONE = 0

    MEASUREMENT_NONFINITE = 1

    MEASUREMENT_RANGE = 2

    ENCODER_JUMP = 3

    STALE_MEASUREMENT = 4

    FK_FAILED = 5

    SINGULARITY = 6

    SINGULARITY_TYPE1 = 7

    SINGULARITY_TYPE2 = 8

    JOINT_LIMIT = 9

    WORKSPACE_LIMIT = 10

    SELF_COLLISION = 11

    TORQUE_LIMIT = 12

    TORQUE_NONFINITE = 13

    OVERRUN = 14

    IMU_MISSING = 15

    IMU_INVALID = 16

    IMU_NONFINITE = 17

    IMU_STALE = 18

class ImuSample:
    def __init__(self) -> None: ...

    @property
    def t(self) -> float: ...

    @t.setter
    def t(self, arg: float, /) -> None: ...

    @property
    def seq(self) -> int: ...

    @seq.setter
    def seq(self, arg: int, /) -> None: ...

    @property
    def acc(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @acc.setter
    def acc(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def gyro(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @gyro.setter
    def gyro(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

class Measurement:
    def __init__(self) -> None: ...

    @property
    def t(self) -> float: ...

    @t.setter
    def t(self, arg: float, /) -> None: ...

    @property
    def seq(self) -> int: ...

    @seq.setter
    def seq(self, arg: int, /) -> None: ...

    @property
    def qa(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @qa.setter
    def qa(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def qp(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @qp.setter
    def qp(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @tau.setter
    def tau(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def has_imu(self) -> bool: ...

    @has_imu.setter
    def has_imu(self, arg: bool, /) -> None: ...

    @property
    def imu(self) -> ImuSample: ...

    @imu.setter
    def imu(self, arg: ImuSample, /) -> None: ...

class Command:
    def __init__(self) -> None: ...

    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @tau.setter
    def tau(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def mode(self) -> Mode: ...

    @mode.setter
    def mode(self, arg: Mode, /) -> None: ...

    @property
    def x(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @x.setter
    def x(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def x_d(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @x_d.setter
    def x_d(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def F_hat(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @F_hat.setter
    def F_hat(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def fault(self) -> Fault: ...

    @fault.setter
    def fault(self, arg: Fault, /) -> None: ...

class Status(enum.IntEnum):
    OK = 0

    UNREACHABLE = 1

    SINGULAR1 = 2

    SINGULAR2 = 3

    NO_CONVERGENCE = 4

    WRONG_MODE = 5

    WRONG_ASSEMBLY = 6

TYPE1_SINGULAR: float = 1e-06

TYPE2_SINGULAR: float = 1e-06

FK_MAX_ITER: int = 10

COULOMB_SMOOTHING: float = 0.02

class ChainPoints:
    """
    Link directions and points of the three chains (each (3, 2), chain i in row i - 1)
    """

    @property
    def u1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @property
    def u2(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @property
    def n1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @property
    def n2(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @property
    def B(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @property
    def C(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

class ModelState:
    """One cycle's model (model_update)"""

    @property
    def status(self) -> Status: ...

    @property
    def fk_step(self) -> float: ...

    @property
    def fk_iterations(self) -> int: ...

    @property
    def qa(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def q(self) -> Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')]: ...

    @property
    def x(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def xd(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def J_qx(self) -> Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')]: ...

    @property
    def J_xqa(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]: ...

    @property
    def M(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]: ...

    @property
    def C(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]: ...

    @property
    def g(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def F_fr(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def type1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def type1_min(self) -> float: ...

    @property
    def type2(self) -> float: ...

    @property
    def chains(self) -> ChainPoints: ...

class Robot:
    """The model's constants of one planar 3-RRR robot"""

    def __init__(self, base_joints: Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')], platform_joints: Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')], psi: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], l1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], l2: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], elbow: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], m1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], m2: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], c1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], c2: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], i1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], i2: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], m_platform: float, i_platform: float, gravity: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], active_viscous: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], active_coulomb: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], passive_viscous: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], passive_coulomb: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], qa_min: float, qa_max: float, torque_limit: float) -> None: ...

    @property
    def assembly(self) -> float: ...

    @property
    def b_norm(self) -> float: ...

    @property
    def torque_limit(self) -> float: ...

    @property
    def base_joints(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @property
    def platform_joints(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @property
    def psi(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def l1(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def l2(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    def inverse_kinematics(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> tuple: ...

    def forward_kinematics(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> tuple: ...

    def fk_seed(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], /) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    def reduced_constraints(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> tuple: ...

    def type2_measure(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> float: ...

    def jacobian_x_qa(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> tuple: ...

    def chain_points(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], /) -> ChainPoints: ...

    def jacobian_q_x(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], arg1: float, /) -> tuple: ...

    def jacobian_q_x_dot(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], arg1: float, arg2: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], arg3: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')]: ...

    def mass_matrix(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], /) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]: ...

    def coriolis_matrix(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], arg2: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], arg3: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]: ...

    def gravity(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], /) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    def friction(self, J: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], xd: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], smoothing: float = 0.02) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    def min_chain_distance(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], /) -> float: ...

    def link_point(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], arg1: int, arg2: int, arg3: float, /) -> Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')]: ...

    def contact_jacobian(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], arg2: int, arg3: int, arg4: float, /) -> Annotated[NDArray[numpy.float64], dict(shape=(2, 3), order='C')]: ...

    def model_update(self, arg0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], arg2: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> ModelState: ...

def wrap_angle(arg: float, /) -> float: ...

def pose_from_points(arg0: Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')], /) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

def point_segment_distance(arg0: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], arg2: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], /) -> float: ...

def segment_segment_distance(arg0: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], arg1: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], arg2: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], arg3: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], /) -> float: ...

class Trajectory:
    """A jerk-limited trajectory as phases of constant jerk (trajectory.hpp)"""

    def __init__(self, start_time: float, duration: float, initial: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')], target: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], origin: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], delta: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], brake_duration: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)], brake_t: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)], brake_pvaj: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)], t: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)], pvaj: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)], final: Annotated[NDArray[numpy.float64], dict(order='C', device='cpu', writable=False)]) -> None: ...

    @property
    def start_time(self) -> float: ...

    @property
    def duration(self) -> float: ...

    @property
    def target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def n_dof(self) -> int: ...

    @property
    def end_time(self) -> float: ...

    def at(self, t: float) -> tuple:
        """(position, velocity, acceleration) at absolute time t"""

def transitions() -> list:
    """
    The controller's transition table: (from, trigger, trigger's guard, action, what the action does, outcome, to) per row, in the order the core tries them
    """

def hold(p: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], t0: float) -> Trajectory: ...

def braking(t0: float, p0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], v0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], a0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], decel: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Trajectory: ...

def solve3(M: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')], b: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
    """x with M x = b for a 3x3 M far from singular (cofactor inverse)"""

def sqrtm_spd(M: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]: ...

def factorization_damping(M: Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')], K: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], D_xi: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 3), order='C')]: ...

def impedance_force(state: ModelState, K: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], D_xi: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], x_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], xd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], xdd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

def zero_g_force(state: ModelState, settle_time: float) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

def chain_hypotheses(J_qx: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], F: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> tuple: ...
