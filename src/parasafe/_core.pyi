"""parasafe's real-time core: the 1 kHz cycle, compiled (C++17, Eigen)"""

from collections.abc import Callable
import enum
from typing import Annotated, overload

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

    def rows(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 3), order='C')]: ...

PROTOCOL_MAGIC: int = 1178686288

PROTOCOL_VERSION: int = 1

HEADER_SIZE: int = 24

HELLO_SIZE: int = 32

WELCOME_SIZE: int = 48

MEASUREMENT_SIZE: int = 200

COMMAND_SIZE: int = 64

BYE_SIZE: int = 28

class PacketKind(enum.IntEnum):
    HELLO = 1

    WELCOME = 2

    MEASUREMENT = 3

    COMMAND = 4

    BYE = 5

class DecodeStatus(enum.IntEnum):
    OK = 0

    SIZE = 1

    CHECKSUM = 2

    MAGIC = 3

    VERSION = 4

    KIND = 5

    RANGE = 6

class HelloPacket:
    def __init__(self) -> None: ...

    @property
    def session(self) -> int: ...

    @session.setter
    def session(self, arg: int, /) -> None: ...

    @property
    def period_ns(self) -> int: ...

    @period_ns.setter
    def period_ns(self, arg: int, /) -> None: ...

class WelcomePacket:
    def __init__(self) -> None: ...

    @property
    def session(self) -> int: ...

    @session.setter
    def session(self, arg: int, /) -> None: ...

    @property
    def period_ns(self) -> int: ...

    @period_ns.setter
    def period_ns(self, arg: int, /) -> None: ...

    @property
    def watchdog_cycles(self) -> int: ...

    @watchdog_cycles.setter
    def watchdog_cycles(self, arg: int, /) -> None: ...

    @property
    def has_imu(self) -> bool: ...

    @has_imu.setter
    def has_imu(self, arg: bool, /) -> None: ...

    @property
    def torque_limit(self) -> float: ...

    @torque_limit.setter
    def torque_limit(self, arg: float, /) -> None: ...

class MeasurementPacket:
    def __init__(self) -> None: ...

    @property
    def session(self) -> int: ...

    @session.setter
    def session(self, arg: int, /) -> None: ...

    @property
    def ack(self) -> int: ...

    @ack.setter
    def ack(self, arg: int, /) -> None: ...

    @property
    def send_ns(self) -> int: ...

    @send_ns.setter
    def send_ns(self, arg: int, /) -> None: ...

    @property
    def braking(self) -> bool: ...

    @braking.setter
    def braking(self, arg: bool, /) -> None: ...

    @property
    def missed_commands(self) -> int: ...

    @missed_commands.setter
    def missed_commands(self, arg: int, /) -> None: ...

    @property
    def commands_ok(self) -> int: ...

    @commands_ok.setter
    def commands_ok(self, arg: int, /) -> None: ...

    @property
    def m(self) -> Measurement: ...

    @m.setter
    def m(self, arg: Measurement, /) -> None: ...

class CommandPacket:
    def __init__(self) -> None: ...

    @property
    def session(self) -> int: ...

    @session.setter
    def session(self, arg: int, /) -> None: ...

    @property
    def seq(self) -> int: ...

    @seq.setter
    def seq(self, arg: int, /) -> None: ...

    @property
    def ack(self) -> int: ...

    @ack.setter
    def ack(self, arg: int, /) -> None: ...

    @property
    def reset(self) -> bool: ...

    @reset.setter
    def reset(self, arg: bool, /) -> None: ...

    @property
    def tau(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @tau.setter
    def tau(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def mode(self) -> Mode: ...

    @mode.setter
    def mode(self, arg: Mode, /) -> None: ...

    @property
    def fault(self) -> Fault: ...

    @fault.setter
    def fault(self, arg: Fault, /) -> None: ...

class ByePacket:
    def __init__(self) -> None: ...

    @property
    def session(self) -> int: ...

    @session.setter
    def session(self, arg: int, /) -> None: ...

    @property
    def seq(self) -> int: ...

    @seq.setter
    def seq(self, arg: int, /) -> None: ...

@overload
def encode(packet: HelloPacket) -> bytes: ...

@overload
def encode(packet: WelcomePacket) -> bytes: ...

@overload
def encode(packet: MeasurementPacket) -> bytes: ...

@overload
def encode(packet: CommandPacket) -> bytes: ...

@overload
def encode(packet: ByePacket) -> bytes: ...

def check_packet(data: bytes) -> tuple:
    """(status, kind or None) of a datagram"""

def decode_hello(data: bytes) -> tuple: ...

def decode_welcome(data: bytes) -> tuple: ...

def decode_measurement(data: bytes) -> tuple: ...

def decode_command(data: bytes) -> tuple: ...

def decode_bye(data: bytes) -> tuple: ...

class SequenceVerdict(enum.IntEnum):
    NEW = 0

    DUPLICATE = 1

    REORDERED = 2

class SequenceTracker:
    """new / duplicate / reordered, and the gaps, of one stream"""

    def __init__(self) -> None: ...

    def classify(self, seq: int) -> tuple:
        """(verdict, change of the lost count)"""

    @property
    def newest(self) -> int: ...

    def reset(self) -> None: ...

def monotonic_ns() -> int: ...

def sleep_until_ns(t_ns: int) -> None: ...

def available_cpus() -> int: ...

def apply_realtime(priority: int, cpu: int = -1, lock_memory: bool = True) -> dict:
    """real-time set-up of the calling thread (realtime.hpp)"""

class Pacer:
    """
    absolute-deadline pacing (clock_nanosleep TIMER_ABSTIME, then spin_ns of polling)
    """

    def __init__(self, period_ns: int, spin_ns: int = 0) -> None: ...

    def start(self, t0_ns: int) -> None: ...

    def wait(self) -> int:
        """sleep to the next deadline; returns it"""

    @property
    def period_ns(self) -> int: ...

    @property
    def spin_ns(self) -> int: ...

    @property
    def next_ns(self) -> int: ...

class DeadlineStats:
    """per-cycle jitter, compute time and missed deadlines"""

    def __init__(self, deadline_ns: int) -> None: ...

    def add(self, expected_ns: int, start_ns: int, end_ns: int) -> tuple:
        """(jitter_ns, compute_ns, missed)"""

    def summary(self) -> dict: ...

class ReadStatus(enum.IntEnum):
    NEW = 0

    TIMEOUT = 1

    CLOSED = 2

class RobotInterface:
    """read a measurement with a deadline, write a command"""

    def read(self, timeout_s: float) -> tuple: ...

    def write(self, command: Command, ack: int, reset: bool = False) -> None: ...

    def stats(self) -> dict: ...

    def status(self) -> dict: ...

class UdpRobot(RobotInterface):
    """the robot across UDP (docs/protocol.md)"""

    def __init__(self) -> None: ...

    def open(self, host: str, port: int, period_s: float, timeout_s: float) -> tuple:
        """(opened, one-line reason if not)"""

    def close(self) -> None: ...

    @property
    def is_open(self) -> bool: ...

    @property
    def session(self) -> int: ...

    @property
    def welcome(self) -> WelcomePacket: ...

class CommandSlot:
    @property
    def command(self) -> Command: ...

    @property
    def ack(self) -> int: ...

    @property
    def reset(self) -> bool: ...

class InProcessRobot(RobotInterface):
    """the robot in this process (lock-step simulation)"""

    def __init__(self) -> None: ...

    def put(self, measurement: Measurement) -> None: ...

    def take(self, timeout_s: float) -> CommandSlot | None:
        """the loop's newest command, or None after timeout_s"""

    def set_braking(self, braking: bool) -> None: ...

    def close(self) -> None: ...

class Cycle:
    """what the real-time loop drives (cycle.hpp)"""

    def step(self, arg: Measurement, /) -> Command: ...

class PythonCycle(Cycle):
    """
    a cycle written in Python (Measurement -> Command); takes the GIL on the loop's thread
    """

    def __init__(self, step: Callable) -> None: ...

    @property
    def error(self) -> str: ...

    @property
    def calls(self) -> int: ...

class PdConfig:
    def __init__(self) -> None: ...

    @property
    def kp(self) -> float: ...

    @kp.setter
    def kp(self, arg: float, /) -> None: ...

    @property
    def kd(self) -> float: ...

    @kd.setter
    def kd(self, arg: float, /) -> None: ...

    @property
    def max_stale_cycles(self) -> int: ...

    @max_stale_cycles.setter
    def max_stale_cycles(self, arg: int, /) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

class PdCycle(Cycle):
    """the stand-in cycle: a joint PD on the task, zero torque when data stop"""

    def __init__(self, robot: Robot, config: PdConfig) -> None: ...

    def set_task(self, task: Trajectory) -> None: ...

    def request_reset(self) -> None: ...

    @property
    def tripped(self) -> bool: ...

    @property
    def fault(self) -> Fault: ...

    @property
    def stale(self) -> int: ...

class EventKind(enum.IntEnum):
    STARTED = 0

    MODE_CHANGE = 1

    FAULT = 2

    MEASUREMENTS_LOST = 3

    MEASUREMENTS_BACK = 4

    DEADLINE_MISSED = 5

    ROBOT_BRAKING = 6

    ROBOT_RELEASED = 7

    ROBOT_CLOSED = 8

    ROBOT_SILENT = 9

class LoopConfig:
    def __init__(self) -> None: ...

    @property
    def period(self) -> float: ...

    @period.setter
    def period(self, arg: float, /) -> None: ...

    @property
    def deadline(self) -> float: ...

    @deadline.setter
    def deadline(self, arg: float, /) -> None: ...

    @property
    def read_timeout(self) -> float: ...

    @read_timeout.setter
    def read_timeout(self, arg: float, /) -> None: ...

    @property
    def start_timeout(self) -> float: ...

    @start_timeout.setter
    def start_timeout(self, arg: float, /) -> None: ...

    @property
    def silence_timeout(self) -> float: ...

    @silence_timeout.setter
    def silence_timeout(self, arg: float, /) -> None: ...

    @property
    def lockstep(self) -> bool: ...

    @lockstep.setter
    def lockstep(self, arg: bool, /) -> None: ...

    @property
    def priority(self) -> int: ...

    @priority.setter
    def priority(self, arg: int, /) -> None: ...

    @property
    def cpu(self) -> int: ...

    @cpu.setter
    def cpu(self, arg: int, /) -> None: ...

    @property
    def lock_memory(self) -> bool: ...

    @lock_memory.setter
    def lock_memory(self, arg: bool, /) -> None: ...

    @property
    def record_capacity(self) -> int: ...

    @record_capacity.setter
    def record_capacity(self, arg: int, /) -> None: ...

    @property
    def event_capacity(self) -> int: ...

    @event_capacity.setter
    def event_capacity(self, arg: int, /) -> None: ...

class RealtimeLoop:
    """the real-time loop's thread (realtime_loop.hpp)"""

    def __init__(self, robot: RobotInterface, cycle: Cycle, config: LoopConfig) -> None: ...

    def start(self, stop_time: float = float('inf')) -> bool: ...

    def stop(self) -> None: ...

    def wait(self, timeout_s: float) -> bool:
        """wait up to timeout_s for the loop to end by itself; True if it has"""

    @property
    def running(self) -> bool: ...

    @property
    def finished(self) -> bool: ...

    def request_robot_reset(self, cycles: int) -> None: ...

    def drain_records(self) -> dict:
        """the per-cycle records waiting in the ring, as columns"""

    def drain_events(self) -> list[tuple]:
        """[(cycle, t, kind, code, value)] waiting in the event ring"""

    def counters(self) -> dict:
        """live counters"""

    def stats(self) -> dict:
        """deadline statistics (after the loop has ended)"""

    @property
    def realtime(self) -> dict: ...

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

    def phases(self) -> tuple:
        """
        the arrays of control.trajectory.Segments, as nested lists: (initial, origin, delta, brake_duration, brake_t, brake_pvaj, t, pvaj, final)
        """

class MotionLimits:
    """Per-axis limits (x, y, phi) of a jerk-limited trajectory"""

    @overload
    def __init__(self) -> None: ...

    @overload
    def __init__(self, velocity: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], acceleration: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], jerk: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> None: ...

    @property
    def velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @velocity.setter
    def velocity(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def acceleration(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @acceleration.setter
    def acceleration(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def jerk(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @jerk.setter
    def jerk(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

def reaction_trajectory(p0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], v0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], a0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], target: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], limits: MotionLimits, t0: float) -> Trajectory | None:
    """
    Algorithm 1 line 21 by Ruckig's C++ library (trajectory.hpp); None when Ruckig finds no trajectory
    """

def return_on_line(p0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], v0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], a0: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], limits: MotionLimits, t0: float, return_share: float = 1.0) -> Trajectory | None:
    """
    The brake back (trajectory.hpp): on the line of v0 back to rest at p0; None for v0 = 0 or no trajectory
    """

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

def integrator_chain(h: float, order: int) -> Annotated[NDArray[numpy.float64], dict(shape=(None, None), order='C')]:
    """
    Transition matrix of `order` integrators over one step h (position, velocity, ...)
    """

class VelocityEstimatorConfig:
    """control.filters.VelocityEstimator's dt, cutoff_hz"""

    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def cutoff_hz(self) -> float: ...

    @cutoff_hz.setter
    def cutoff_hz(self, arg: float, /) -> None: ...

class StiffnessScheduleConfig:
    """control.impedance.StiffnessSchedule's blend (s)"""

    def __init__(self) -> None: ...

    @property
    def blend(self) -> float: ...

    @blend.setter
    def blend(self, arg: float, /) -> None: ...

class MomentumConfig:
    """EstimatorSettings.gain (1/s per axis), ControllerSettings.dt (s)"""

    def __init__(self) -> None: ...

    @property
    def gain(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @gain.setter
    def gain(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

class KalmanConfig:
    """ControllerSettings.dt (s)"""

    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

class KalmanGains:
    """MomentumKalman.gain (3, 2), derived from KalmanSettings"""

    def __init__(self) -> None: ...

    @property
    def gain(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]: ...

    @gain.setter
    def gain(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')], /) -> None: ...

class ImuMountConfig:
    """FusionSettings.mount (ImuMount): position (m), yaw (rad)"""

    def __init__(self) -> None: ...

    @property
    def position(self) -> Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')]: ...

    @position.setter
    def position(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], /) -> None: ...

    @property
    def yaw(self) -> float: ...

    @yaw.setter
    def yaw(self, arg: float, /) -> None: ...

class FusionConfig:
    """ControllerSettings.dt (s), FusionSettings.mount and .max_wait_cycles"""

    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def mount(self) -> ImuMountConfig: ...

    @mount.setter
    def mount(self, arg: ImuMountConfig, /) -> None: ...

    @property
    def max_wait_cycles(self) -> int: ...

    @max_wait_cycles.setter
    def max_wait_cycles(self, arg: int, /) -> None: ...

class FusionGains:
    """ImuFusion's C_xy, C_phi (2, 4), K_x, K_y, K_phi (4, 2), K_*_pose (4,)"""

    def __init__(self) -> None: ...

    @property
    def C_xy(self) -> Annotated[NDArray[numpy.float64], dict(shape=(2, 4), order='C')]: ...

    @C_xy.setter
    def C_xy(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(2, 4), order='C')], /) -> None: ...

    @property
    def C_phi(self) -> Annotated[NDArray[numpy.float64], dict(shape=(2, 4), order='C')]: ...

    @C_phi.setter
    def C_phi(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(2, 4), order='C')], /) -> None: ...

    @property
    def K_x(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 2), order='C')]: ...

    @K_x.setter
    def K_x(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(4, 2), order='C')], /) -> None: ...

    @property
    def K_y(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 2), order='C')]: ...

    @K_y.setter
    def K_y(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(4, 2), order='C')], /) -> None: ...

    @property
    def K_phi(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4, 2), order='C')]: ...

    @K_phi.setter
    def K_phi(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(4, 2), order='C')], /) -> None: ...

    @property
    def K_x_pose(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4), order='C')]: ...

    @K_x_pose.setter
    def K_x_pose(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(4), order='C')], /) -> None: ...

    @property
    def K_y_pose(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4), order='C')]: ...

    @K_y_pose.setter
    def K_y_pose(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(4), order='C')], /) -> None: ...

    @property
    def K_phi_pose(self) -> Annotated[NDArray[numpy.float64], dict(shape=(4), order='C')]: ...

    @K_phi_pose.setter
    def K_phi_pose(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(4), order='C')], /) -> None: ...

class VelocityEstimator:
    """Backward difference + exact first-order low-pass"""

    def __init__(self, config: VelocityEstimatorConfig) -> None: ...

    def reset(self, q_last: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None = None) -> None: ...

    def update(self, q: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], h: float) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def value(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def alpha(self) -> float: ...

class StiffnessSchedule:
    """Diagonal stiffness K(t) with a linear blend to a new value"""

    def __init__(self, config: StiffnessScheduleConfig, K: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> None: ...

    def reset(self, K: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> None: ...

    def set(self, K_new: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], t: float) -> None: ...

    def at(self, t: float) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

class MomentumObserver:
    """Generalized-momentum observer, eq. (9)-(10)"""

    def __init__(self, config: MomentumConfig) -> None: ...

    def reset(self) -> None: ...

    def update(self, st: ModelState, F_m: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], h: float) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def F_hat(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

class MomentumKalman:
    """Steady-state Kalman filter on the generalized momentum"""

    def __init__(self, config: KalmanConfig, gains: KalmanGains, robot: Robot) -> None: ...

    def reset(self) -> None: ...

    def update(self, st: ModelState, F_m: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], h: float) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def F_hat(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def momentum(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

class ImuFusion:
    """Kinematic Kalman filter on the FK pose and a platform IMU"""

    def __init__(self, config: FusionConfig, gains: FusionGains, robot: Robot) -> None: ...

    def reset(self) -> None: ...

    def update(self, st: ModelState, F_m: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], h: float, imu: ImuSample | None = None, t: float | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def F_hat(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def lag_s(self) -> float: ...

    @property
    def started(self) -> bool: ...

    @property
    def state(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 4), order='C')]: ...

    @property
    def records_waiting(self) -> int: ...

    @property
    def imu_pending(self) -> int: ...

    @property
    def capacity(self) -> int: ...

    @property
    def imu_dropped(self) -> int: ...

class EstimatorKind(enum.IntEnum):
    MOMENTUM = 0

    KALMAN = 1

    FUSION = 2

class Estimator:
    """One of the three wrench estimators, chosen at construction"""

    @overload
    def __init__(self, config: MomentumConfig) -> None: ...

    @overload
    def __init__(self, config: KalmanConfig, gains: KalmanGains, robot: Robot) -> None: ...

    @overload
    def __init__(self, config: FusionConfig, gains: FusionGains, robot: Robot) -> None: ...

    @property
    def kind(self) -> EstimatorKind: ...

    @property
    def uses_imu(self) -> bool: ...

    def reset(self) -> None: ...

    def update(self, st: ModelState, F_m: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], h: float, imu: ImuSample | None = None, t: float | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def F_hat(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def lag_s(self) -> float: ...

    @property
    def fusion(self) -> ImuFusion:
        """the IMU fusion it runs (None for another kind)"""

class ThresholdConfig:
    """control.detection.ThresholdSettings' fields"""

    def __init__(self) -> None: ...

    @property
    def floor(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @floor.setter
    def floor(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def accel_gain(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @accel_gain.setter
    def accel_gain(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def velocity_gain(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @velocity_gain.setter
    def velocity_gain(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def eps_g_factor(self) -> float: ...

    @eps_g_factor.setter
    def eps_g_factor(self, arg: float, /) -> None: ...

    @property
    def eps_g_min(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @eps_g_min.setter
    def eps_g_min(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def noise(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @noise.setter
    def noise(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def noise_gain(self) -> float: ...

    @noise_gain.setter
    def noise_gain(self, arg: float, /) -> None: ...

    @property
    def noise_sigmas(self) -> float: ...

    @noise_sigmas.setter
    def noise_sigmas(self, arg: float, /) -> None: ...

    @property
    def noise_mean_s(self) -> float: ...

    @noise_mean_s.setter
    def noise_mean_s(self, arg: float, /) -> None: ...

    @property
    def noise_window_s(self) -> float: ...

    @noise_window_s.setter
    def noise_window_s(self, arg: float, /) -> None: ...

    @property
    def noise_gate(self) -> float: ...

    @noise_gate.setter
    def noise_gate(self, arg: float, /) -> None: ...

    @property
    def noise_warn_ratio(self) -> float: ...

    @noise_warn_ratio.setter
    def noise_warn_ratio(self, arg: float, /) -> None: ...

    @property
    def arm_after_s(self) -> float: ...

    @arm_after_s.setter
    def arm_after_s(self, arg: float, /) -> None: ...

    @property
    def motion_hold_s(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @motion_hold_s.setter
    def motion_hold_s(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

def eps_r(config: ThresholdConfig, xd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], xdd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

class HeldThreshold:
    """eps_r cycle by cycle, its motion term held in a task (thresholds.hpp)"""

    def __init__(self, config: ThresholdConfig) -> None: ...

    def reset(self) -> None: ...

    def update(self, xd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], xdd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], hold: bool = True, *, h: float) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """h: s since the last update"""

def eps_g(config: ThresholdConfig, eps_r: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

def exceeds(F: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], eps: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> bool: ...

class QuasiStaticConfig:
    """control.squeeze.QuasiStaticSettings' fields"""

    def __init__(self) -> None: ...

    @property
    def enabled(self) -> bool: ...

    @enabled.setter
    def enabled(self, arg: bool, /) -> None: ...

    @property
    def squeeze_N(self) -> float: ...

    @squeeze_N.setter
    def squeeze_N(self, arg: float, /) -> None: ...

    @property
    def lever_m(self) -> float: ...

    @lever_m.setter
    def lever_m(self, arg: float, /) -> None: ...

    @property
    def rest_squeeze_N(self) -> float: ...

    @rest_squeeze_N.setter
    def rest_squeeze_N(self, arg: float, /) -> None: ...

    @property
    def rest_distance_m(self) -> float: ...

    @rest_distance_m.setter
    def rest_distance_m(self, arg: float, /) -> None: ...

    @property
    def rest_dwell_s(self) -> float: ...

    @rest_dwell_s.setter
    def rest_dwell_s(self, arg: float, /) -> None: ...

    @property
    def time_constant_s(self) -> float: ...

    @time_constant_s.setter
    def time_constant_s(self, arg: float, /) -> None: ...

    @property
    def residual_floor_Nm(self) -> float: ...

    @residual_floor_Nm.setter
    def residual_floor_Nm(self, arg: float, /) -> None: ...

    @property
    def max_distance_m(self) -> float: ...

    @max_distance_m.setter
    def max_distance_m(self, arg: float, /) -> None: ...

    @property
    def release_fraction(self) -> float: ...

    @release_fraction.setter
    def release_fraction(self, arg: float, /) -> None: ...

    @property
    def dwell_s(self) -> float: ...

    @dwell_s.setter
    def dwell_s(self, arg: float, /) -> None: ...

    @property
    def onset_fraction(self) -> float: ...

    @onset_fraction.setter
    def onset_fraction(self, arg: float, /) -> None: ...

    @property
    def accel_gain_Nm(self) -> float: ...

    @accel_gain_Nm.setter
    def accel_gain_Nm(self, arg: float, /) -> None: ...

    @property
    def rotation_lever_m(self) -> float: ...

    @rotation_lever_m.setter
    def rotation_lever_m(self, arg: float, /) -> None: ...

    @property
    def accel_hold_s(self) -> float: ...

    @accel_hold_s.setter
    def accel_hold_s(self, arg: float, /) -> None: ...

    @property
    def inertia_error(self) -> float: ...

    @inertia_error.setter
    def inertia_error(self, arg: float, /) -> None: ...

    @property
    def elbow_torque_Nm(self) -> float: ...

class SqueezeReading:
    """The quasi-static path's verdict in one cycle (chain 0: none)"""

    def __init__(self) -> None: ...

    @property
    def loaded(self) -> bool: ...

    @loaded.setter
    def loaded(self, arg: bool, /) -> None: ...

    @property
    def chain(self) -> int: ...

    @chain.setter
    def chain(self, arg: int, /) -> None: ...

    @property
    def opening_torque(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @opening_torque.setter
    def opening_torque(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def residual(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @residual.setter
    def residual(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def consistent(self) -> Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')]: ...

    @consistent.setter
    def consistent(self, arg: Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def squeeze_N(self) -> float: ...

    @squeeze_N.setter
    def squeeze_N(self, arg: float, /) -> None: ...

    @property
    def closed_since_onset(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @closed_since_onset.setter
    def closed_since_onset(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def free(self) -> Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')]: ...

    @free.setter
    def free(self, arg: Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def rest_near(self) -> Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')]: ...

    @rest_near.setter
    def rest_near(self, arg: Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def above_floor(self) -> Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')]: ...

    @above_floor.setter
    def above_floor(self, arg: Annotated[NDArray[numpy.bool_], dict(shape=(3), order='C')], /) -> None: ...

class QuasiStaticPath:
    def __init__(self, config: QuasiStaticConfig) -> None: ...

    def reset(self) -> None: ...

    def update(self, F_hat: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], st: ModelState, xdd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None = None, *, h: float) -> SqueezeReading:
        """h: s since the last sample"""

    def threshold(self, chain: int | None = None) -> float: ...

class DetectionConfig:
    """control.detection.DetectionSettings' fields"""

    def __init__(self) -> None: ...

    @property
    def thresholds(self) -> ThresholdConfig: ...

    @thresholds.setter
    def thresholds(self, arg: ThresholdConfig, /) -> None: ...

    @property
    def quasi_static(self) -> QuasiStaticConfig: ...

    @quasi_static.setter
    def quasi_static(self, arg: QuasiStaticConfig, /) -> None: ...

class Detection:
    """What the detector says in one cycle (chain 0: none)"""

    def __init__(self) -> None: ...

    @property
    def transient(self) -> bool: ...

    @transient.setter
    def transient(self, arg: bool, /) -> None: ...

    @property
    def gross(self) -> bool: ...

    @gross.setter
    def gross(self, arg: bool, /) -> None: ...

    @property
    def quasi_static(self) -> bool: ...

    @quasi_static.setter
    def quasi_static(self, arg: bool, /) -> None: ...

    @property
    def armed(self) -> bool: ...

    @armed.setter
    def armed(self, arg: bool, /) -> None: ...

    @property
    def eps_r(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @eps_r.setter
    def eps_r(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def eps_g(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @eps_g.setter
    def eps_g(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def chain(self) -> int: ...

    @chain.setter
    def chain(self, arg: int, /) -> None: ...

    @property
    def squeeze(self) -> SqueezeReading: ...

    @squeeze.setter
    def squeeze(self, arg: SqueezeReading, /) -> None: ...

    @property
    def detected(self) -> bool: ...

class NoiseMonitor:
    """The estimate's noise, online (detection.hpp)"""

    def __init__(self, config: ThresholdConfig, dt: float) -> None: ...

    def update(self, F_hat: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], detected: bool, gated: bool = True) -> None: ...

    @property
    def sigma(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """N, N, Nm: 1 sigma"""

    @property
    def warned(self) -> bool: ...

class Detector:
    def __init__(self, config: DetectionConfig, dt: float) -> None: ...

    def reset(self) -> None: ...

    def update(self, F_hat: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], st: ModelState, xd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], xdd_d: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], suspected: bool = False, task: bool = True, *, h: float) -> Detection:
        """h: s since the last sample"""

    @property
    def squeeze_threshold(self) -> float: ...

    @property
    def noise_raise(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """N, N, Nm: how far the online noise raises the floor"""

    @property
    def noise_sigma(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]:
        """N, N, Nm: the online noise estimate (1 sigma)"""

    @property
    def noise_warned(self) -> bool:
        """
        the noise has stayed above noise_warn_ratio x the calibrated level for noise_window_s
        """

class MeasurementCheck(enum.IntEnum):
    NEW = 0

    STALE = 1

    FAULT = 2

class SupervisorConfig:
    """
    control.supervisor.SupervisorSettings' fields, and release_max (RELEASE_MAX)
    """

    def __init__(self) -> None: ...

    @property
    def type1_min(self) -> float: ...

    @type1_min.setter
    def type1_min(self, arg: float, /) -> None: ...

    @property
    def type2_min(self) -> float: ...

    @type2_min.setter
    def type2_min(self, arg: float, /) -> None: ...

    @property
    def joint_limit_margin(self) -> float: ...

    @joint_limit_margin.setter
    def joint_limit_margin(self, arg: float, /) -> None: ...

    @property
    def workspace_xy(self) -> float: ...

    @workspace_xy.setter
    def workspace_xy(self, arg: float, /) -> None: ...

    @property
    def workspace_phi(self) -> float: ...

    @workspace_phi.setter
    def workspace_phi(self, arg: float, /) -> None: ...

    @property
    def chain_distance_min(self) -> float: ...

    @chain_distance_min.setter
    def chain_distance_min(self, arg: float, /) -> None: ...

    @property
    def encoder_jump(self) -> float: ...

    @encoder_jump.setter
    def encoder_jump(self, arg: float, /) -> None: ...

    @property
    def max_stale_cycles(self) -> int: ...

    @max_stale_cycles.setter
    def max_stale_cycles(self, arg: int, /) -> None: ...

    @property
    def torque_readback_factor(self) -> float: ...

    @torque_readback_factor.setter
    def torque_readback_factor(self, arg: float, /) -> None: ...

    @property
    def brake_damping(self) -> float: ...

    @brake_damping.setter
    def brake_damping(self, arg: float, /) -> None: ...

    @property
    def release_damping(self) -> float: ...

    @release_damping.setter
    def release_damping(self, arg: float, /) -> None: ...

    @property
    def zero_g_damping_s(self) -> float: ...

    @zero_g_damping_s.setter
    def zero_g_damping_s(self, arg: float, /) -> None: ...

    @property
    def wall_band_xy(self) -> float: ...

    @wall_band_xy.setter
    def wall_band_xy(self, arg: float, /) -> None: ...

    @property
    def wall_band_phi(self) -> float: ...

    @wall_band_phi.setter
    def wall_band_phi(self, arg: float, /) -> None: ...

    @property
    def wall_band_joint(self) -> float: ...

    @wall_band_joint.setter
    def wall_band_joint(self, arg: float, /) -> None: ...

    @property
    def wall_stiffness(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @wall_stiffness.setter
    def wall_stiffness(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def wall_joint_stiffness(self) -> float: ...

    @wall_joint_stiffness.setter
    def wall_joint_stiffness(self, arg: float, /) -> None: ...

    @property
    def cycle_budget_s(self) -> float: ...

    @cycle_budget_s.setter
    def cycle_budget_s(self, arg: float, /) -> None: ...

    @property
    def overrun(self) -> str: ...

    @overrun.setter
    def overrun(self, arg: str, /) -> None: ...

    @property
    def imu_max_age_s(self) -> float: ...

    @imu_max_age_s.setter
    def imu_max_age_s(self, arg: float, /) -> None: ...

    @property
    def release_max(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @release_max.setter
    def release_max(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

def safe_state_of(fault: Fault) -> Mode:
    """the safe state of a fault (TASK: none, for NONE)"""

class Trip:
    """A trip: its fault, time and the numbers its message names"""

    def __init__(self) -> None: ...

    @property
    def fault(self) -> Fault: ...

    @fault.setter
    def fault(self, arg: Fault, /) -> None: ...

    @property
    def t(self) -> float: ...

    @t.setter
    def t(self, arg: float, /) -> None: ...

    @property
    def value(self) -> float: ...

    @value.setter
    def value(self, arg: float, /) -> None: ...

    @property
    def limit(self) -> float: ...

    @limit.setter
    def limit(self, arg: float, /) -> None: ...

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
    def x(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @x.setter
    def x(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def x_limit(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @x_limit.setter
    def x_limit(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def imu(self) -> ImuSample: ...

    @imu.setter
    def imu(self, arg: ImuSample, /) -> None: ...

    @property
    def status(self) -> Status: ...

    @status.setter
    def status(self, arg: Status, /) -> None: ...

    @property
    def fk_step(self) -> float: ...

    @fk_step.setter
    def fk_step(self, arg: float, /) -> None: ...

class Supervisor:
    def __init__(self, robot: Robot, config: SupervisorConfig) -> None: ...

    def reset(self) -> None: ...

    @property
    def tripped(self) -> bool: ...

    @property
    def fault(self) -> Fault: ...

    @property
    def safe_state(self) -> Mode: ...

    @property
    def trip_record(self) -> Trip: ...

    @property
    def overruns(self) -> int: ...

    @property
    def stale(self) -> int: ...

    @property
    def last_command(self) -> Command | None: ...

    def trip(self, fault: Fault, t: float) -> Fault: ...

    def check_measurement(self, m: Measurement, imu_required: bool = False) -> MeasurementCheck: ...

    def check_imu(self, m: Measurement, t: float) -> Fault: ...

    def check_model(self, st: ModelState, t: float) -> bool: ...

    def check_state(self, st: ModelState, t: float) -> Fault: ...

    def state_violation(self, st: ModelState) -> tuple[Fault, Trip]: ...

    def check_torque(self, tau: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], st: ModelState, t: float, qd_a: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    def check_overrun(self, duration_s: float, cmd: Command) -> None: ...

    def safe_torque(self, st: ModelState | None, qd_a: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], release: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None = None) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

class BrakeReleaseConfig:
    """
    control.controller's RELEASE_FILTER_S, RELEASE_DONE_N and ReactionSettings.rest_speed
    """

    def __init__(self) -> None: ...

    @property
    def release_filter_s(self) -> float: ...

    @release_filter_s.setter
    def release_filter_s(self, arg: float, /) -> None: ...

    @property
    def release_done_N(self) -> float: ...

    @release_done_N.setter
    def release_done_N(self, arg: float, /) -> None: ...

    @property
    def rest_speed(self) -> float: ...

    @rest_speed.setter
    def rest_speed(self, arg: float, /) -> None: ...

class BrakeRelease:
    def __init__(self, config: BrakeReleaseConfig) -> None: ...

    def reset(self) -> None: ...

    def update(self, F_hat: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], det: Detection, xd: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], h: float) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None: ...

    @property
    def chain(self) -> int: ...

class SampleClockConfig:
    """ControllerSettings.dt and SupervisorSettings.max_stale_cycles"""

    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def max_stale_cycles(self) -> int: ...

    @max_stale_cycles.setter
    def max_stale_cycles(self, arg: int, /) -> None: ...

class SampleClock:
    def __init__(self, config: SampleClockConfig) -> None: ...

    def reset(self) -> None: ...

    def elapsed(self, t: float) -> float: ...

F_MIN: float = 1e-09

def minimal_lever(f: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')], m_z: float) -> Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')]: ...

def direction(f: Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')]: ...

def coupling_distances(F_ext: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], C: Annotated[NDArray[numpy.float64], dict(shape=(3, 2), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

def retraction_target(x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], F_ext: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], distance: float) -> Annotated[NDArray[numpy.float64], dict(shape=(2), order='C')]: ...

def opening_target(phi: float, dqp_dphi: float, gamma: float) -> float: ...

FEATURE_NAMES: tuple = ...

CHAIN_FEATURES: int = 5

CHAIN_FRAMES_AT: int = 8

NEAREST_AT: int = 23

CLOSING_AT: int = 28

def clamping_angle_gradient(J_qx: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], chain: int) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

def elbow_angle_rate(J_qx: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], chain: int) -> float: ...

def chain_frame_features(robot: Robot, q: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], J_qx: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], F: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3, 5), order='C')]: ...

def contact_features(robot: Robot, q: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], J_qx: Annotated[NDArray[numpy.float64], dict(shape=(9, 3), order='C')], F: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], xd: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(29), order='C')]: ...

def contact_features_of_state(state: ModelState, F: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(29), order='C')]: ...

MAX_ACTIVATION: float = 700.0

FNN_MAGIC: bytes = ...

FNN_VERSION: int = 1

FNN_NETWORKS: tuple = ('clamping', 'chain')

FNN_OUTPUTS: list = ['logistic', 'softmax']

FNN_ACTIVATIONS: list = ['tanh']

def crc32(data: bytes) -> int:
    """zlib's CRC-32: the weights file's and every bridge packet's checksum"""

class Classification:
    """Algorithm 1's answer (chain 0: none)"""

    @overload
    def __init__(self) -> None: ...

    @overload
    def __init__(self, clamping: bool, chain: int = 0, p_clamping: float = float('nan'), p_chain: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] = ...) -> None: ...

    @property
    def clamping(self) -> bool: ...

    @clamping.setter
    def clamping(self, arg: bool, /) -> None: ...

    @property
    def chain(self) -> int: ...

    @chain.setter
    def chain(self, arg: int, /) -> None: ...

    @property
    def p_clamping(self) -> float: ...

    @p_clamping.setter
    def p_clamping(self, arg: float, /) -> None: ...

    @property
    def p_chain(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @p_chain.setter
    def p_chain(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

class FnnStatus(enum.IntEnum):
    OK = 0

    CANNOT_READ = 1

    TRUNCATED = 2

    BAD_MAGIC = 3

    BAD_VERSION = 4

    BAD_CHECKSUM = 5

    TRAILING_BYTES = 6

    BAD_NETWORK = 7

    BAD_ACTIVATION = 8

    BAD_OUTPUT = 9

    BAD_CLASSES = 10

    UNKNOWN_FEATURE = 11

    DUPLICATE_FEATURE = 12

    BAD_SHAPE = 13

    NON_FINITE = 14

    BAD_SCALE = 15

    TOO_WIDE = 16

    TOO_LARGE = 17

class FnnLoad:
    """What FnnClassifier.load found"""

    @property
    def status(self) -> FnnStatus: ...

    @property
    def network(self) -> int: ...

    @property
    def layer(self) -> int: ...

    @property
    def detail(self) -> str: ...

    def ok(self) -> bool: ...

class FnnClassifier:
    """The two networks folded into one stack (classifier.hpp)"""

    def __init__(self) -> None: ...

    def load(self, path: str) -> FnnLoad: ...

    def parse(self, data: bytes) -> FnnLoad: ...

    @property
    def loaded(self) -> bool: ...

    def classify(self, z: Annotated[NDArray[numpy.float64], dict(shape=(29), order='C')]) -> Classification: ...

    def probabilities(self, X: Annotated[NDArray[numpy.float64], dict(shape=(None, 29), order='C')]) -> tuple:
        """
        per row of X (n, 29): the probabilities of both networks' classes, in classes() order
        """

    def features(self, network: int) -> list[str]: ...

    def classes(self, network: int) -> list[int]: ...

    def n_layers(self, network: int) -> int: ...

class OracleClassifier:
    """A fixed answer (the scenario's ground truth)"""

    def __init__(self, clamping: bool, chain: int = 0) -> None: ...

    @property
    def clamping(self) -> bool: ...

    @clamping.setter
    def clamping(self, arg: bool, /) -> None: ...

    @property
    def chain(self) -> int: ...

    @chain.setter
    def chain(self, arg: int, /) -> None: ...

    def classify(self) -> Classification: ...

PATH_SAMPLES: int = 4

MAX_HALVINGS: int = 6

INCREMENT: float = 0.03490658503988659

LEVERS: tuple = (0.05, 0.15)

MAX_INCREMENTS: int = 45

MAX_CONSTRAINTS: int = 8

class Margins:
    """The limits a reaction stays inside (Python's Margins, field by field)"""

    def __init__(self) -> None: ...

    @property
    def type1_min(self) -> float: ...

    @type1_min.setter
    def type1_min(self, arg: float, /) -> None: ...

    @property
    def type2_min(self) -> float: ...

    @type2_min.setter
    def type2_min(self, arg: float, /) -> None: ...

    @property
    def joint_limit_margin(self) -> float: ...

    @joint_limit_margin.setter
    def joint_limit_margin(self, arg: float, /) -> None: ...

    @property
    def workspace_xy(self) -> float: ...

    @workspace_xy.setter
    def workspace_xy(self, arg: float, /) -> None: ...

    @property
    def workspace_phi(self) -> float: ...

    @workspace_phi.setter
    def workspace_phi(self, arg: float, /) -> None: ...

    @property
    def chain_distance_min(self) -> float: ...

    @chain_distance_min.setter
    def chain_distance_min(self, arg: float, /) -> None: ...

    @property
    def step_length_max(self) -> float: ...

    @step_length_max.setter
    def step_length_max(self, arg: float, /) -> None: ...

    @property
    def step_rotation_max(self) -> float: ...

    @step_rotation_max.setter
    def step_rotation_max(self, arg: float, /) -> None: ...

def with_room(margins: Margins) -> Margins: ...

class Violation(enum.IntEnum):
    NONE = 0

    WORKSPACE = 1

    NO_INVERSE_KINEMATICS = 2

    JOINT_LIMIT = 3

    SINGULARITY_TYPE1 = 4

    SINGULARITY_TYPE2 = 5

    SELF_COLLISION = 6

    NO_STEP = 7

    STEP_TOO_LARGE = 8

class NoteCode(enum.IntEnum):
    ZERO_G = 1

    NO_CHAIN_ORIENTATION_KEPT = 2

    NO_CHAIN_RETRACTION = 3

    OPENING_HALVED = 4

    NO_OPENING_INSIDE_LIMITS = 5

    RELEASED = 6

    YIELDS_INSTEAD = 7

    NO_YIELDING_STEP = 8

    PRESSED_HARDER = 9

    CORRECTED = 10

    BRAKED_BACK = 11

    RETRACES = 12

    PROBES = 13

    PROBE_LOADED = 14

    PROBE_FREE = 15

class Note:
    """A note for the log: a code and its numbers (events.hpp)"""

    @property
    def t(self) -> float: ...

    @property
    def code(self) -> NoteCode: ...

    @property
    def i(self) -> int: ...

    @property
    def a(self) -> float: ...

    @property
    def b(self) -> float: ...

def min_norm_with_inequalities(rows: Annotated[NDArray[numpy.float64], dict(shape=(None, 3), order='C')], rhs: Annotated[NDArray[numpy.float64], dict(shape=(None,), order='C')], w: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')] | None: ...

def opening_constraints(robot: Robot, q: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], chain: int, angle: float, clearance: float) -> tuple: ...

def linear_step(robot: Robot, q: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], chain: int, angle: float, clearance: float, w: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> tuple: ...

def within(robot: Robot, x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], margins: Margins) -> Violation: ...

class OpeningWork:
    """What one opening_step did"""

    @property
    def attempts(self) -> int: ...

    @property
    def linear_steps(self) -> int: ...

    @property
    def subsets(self) -> int: ...

    @property
    def inverse_kinematics(self) -> int: ...

class OpeningStep:
    """The elbow-opening step (found false: none within the limits)"""

    @property
    def found(self) -> bool: ...

    @property
    def target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def opening(self) -> float: ...

    @property
    def link1_away(self) -> float: ...

    @property
    def halvings(self) -> int: ...

    @property
    def notes(self) -> list[Note]: ...

    @property
    def work(self) -> OpeningWork: ...

def opening_step(robot: Robot, q: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], chain: int, angle: float, clearance: float, margins: Margins) -> OpeningStep: ...

class OpeningStepper:
    """The elbow-opening step in slices of one attempt"""

    def __init__(self) -> None: ...

    def start(self, robot: Robot, q: Annotated[NDArray[numpy.float64], dict(shape=(9), order='C')], x: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], chain: int, angle: float, clearance: float, margins: Margins) -> None: ...

    def step(self) -> bool: ...

    @property
    def done(self) -> bool: ...

    def result(self) -> OpeningStep: ...

class Strategy(enum.IntEnum):
    NONE = 0

    ZERO_G = 1

    RETRACTION = 2

    STRUCTURE_OPENING = 3

    RETRACTION_STRUCTURE_OPENING = 4

    ELBOW_OPENING = 5

    AUTO = 6

class Executed(enum.IntEnum):
    NONE = 0

    ZERO_G = 1

    RETRACTION = 2

    STRUCTURE_OPENING = 3

    RETRACTION_STRUCTURE_OPENING = 4

    ELBOW_OPENING = 5

    HOLD = 6

    BRAKE_BACK = 7

    RETRACE = 8

def strategy_name(strategy: Strategy) -> str: ...

def strategy_from_name(name: str) -> Strategy: ...

def executed_name(executed: Executed) -> str: ...

def needs_chain(strategy: Strategy) -> bool: ...

def reacts(strategy: Strategy) -> bool: ...

class ReactionConfig:
    """Python's ReactionSettings, field by field"""

    def __init__(self) -> None: ...

    @property
    def strategy(self) -> str: ...

    @strategy.setter
    def strategy(self, arg: str, /) -> None: ...

    @property
    def stiffness(self) -> float: ...

    @stiffness.setter
    def stiffness(self, arg: float, /) -> None: ...

    @property
    def distance(self) -> float: ...

    @distance.setter
    def distance(self, arg: float, /) -> None: ...

    @property
    def opening_angle(self) -> float: ...

    @opening_angle.setter
    def opening_angle(self, arg: float, /) -> None: ...

    @property
    def start_from(self) -> str: ...

    @start_from.setter
    def start_from(self, arg: str, /) -> None: ...

    @property
    def limits(self) -> MotionLimits: ...

    @limits.setter
    def limits(self, arg: MotionLimits, /) -> None: ...

    @property
    def persist_s(self) -> float: ...

    @persist_s.setter
    def persist_s(self, arg: float, /) -> None: ...

    @property
    def eps_g_grace_s(self) -> float: ...

    @eps_g_grace_s.setter
    def eps_g_grace_s(self, arg: float, /) -> None: ...

    @property
    def zero_g_settle_s(self) -> float: ...

    @zero_g_settle_s.setter
    def zero_g_settle_s(self, arg: float, /) -> None: ...

    @property
    def torque_margin(self) -> float: ...

    @torque_margin.setter
    def torque_margin(self, arg: float, /) -> None: ...

    @property
    def return_share(self) -> float: ...

    @return_share.setter
    def return_share(self, arg: float, /) -> None: ...

    @property
    def rest_probe_angle(self) -> float: ...

    @rest_probe_angle.setter
    def rest_probe_angle(self, arg: float, /) -> None: ...

    @property
    def rest_probe_speed(self) -> float: ...

    @rest_probe_speed.setter
    def rest_probe_speed(self, arg: float, /) -> None: ...

    @property
    def rest_probe_acceleration(self) -> float: ...

    @rest_probe_acceleration.setter
    def rest_probe_acceleration(self, arg: float, /) -> None: ...

    @property
    def rest_probe_share(self) -> float: ...

    @rest_probe_share.setter
    def rest_probe_share(self, arg: float, /) -> None: ...

    @property
    def elbow_opening_angle(self) -> float: ...

    @elbow_opening_angle.setter
    def elbow_opening_angle(self, arg: float, /) -> None: ...

    @property
    def elbow_opening_max(self) -> float: ...

    @elbow_opening_max.setter
    def elbow_opening_max(self, arg: float, /) -> None: ...

    @property
    def rest_speed(self) -> float: ...

    @rest_speed.setter
    def rest_speed(self, arg: float, /) -> None: ...

    @property
    def clearance(self) -> float: ...

    @clearance.setter
    def clearance(self, arg: float, /) -> None: ...

    @property
    def elbow_opening_step_max(self) -> float: ...

    @elbow_opening_step_max.setter
    def elbow_opening_step_max(self, arg: float, /) -> None: ...

    @property
    def elbow_opening_rotation_max(self) -> float: ...

    @elbow_opening_rotation_max.setter
    def elbow_opening_rotation_max(self, arg: float, /) -> None: ...

    @property
    def release_settle_s(self) -> float: ...

    @release_settle_s.setter
    def release_settle_s(self, arg: float, /) -> None: ...

    @property
    def max_releases(self) -> int: ...

    @max_releases.setter
    def max_releases(self, arg: int, /) -> None: ...

    @property
    def press_factor(self) -> float: ...

    @press_factor.setter
    def press_factor(self, arg: float, /) -> None: ...

    @property
    def press_allowance_N(self) -> float: ...

    @press_allowance_N.setter
    def press_allowance_N(self, arg: float, /) -> None: ...

    @property
    def press_hold_s(self) -> float: ...

    @press_hold_s.setter
    def press_hold_s(self, arg: float, /) -> None: ...

    @property
    def brake_back(self) -> bool: ...

    @brake_back.setter
    def brake_back(self, arg: bool, /) -> None: ...

class ReactionContext:
    """Everything a strategy may use at the detection"""

    def __init__(self) -> None: ...

    @property
    def t(self) -> float: ...

    @t.setter
    def t(self, arg: float, /) -> None: ...

    @property
    def F_hat(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @F_hat.setter
    def F_hat(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def task_pose(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @task_pose.setter
    def task_pose(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def distance(self) -> float: ...

    @distance.setter
    def distance(self, arg: float, /) -> None: ...

    @property
    def opening_angle(self) -> float: ...

    @opening_angle.setter
    def opening_angle(self, arg: float, /) -> None: ...

    @property
    def has_classification(self) -> bool: ...

    @has_classification.setter
    def has_classification(self, arg: bool, /) -> None: ...

    @property
    def classification(self) -> Classification: ...

    @classification.setter
    def classification(self, arg: Classification, /) -> None: ...

    @property
    def chain(self) -> int: ...

    @chain.setter
    def chain(self, arg: int, /) -> None: ...

    @property
    def squeeze(self) -> bool: ...

    @squeeze.setter
    def squeeze(self, arg: bool, /) -> None: ...

    @property
    def elbow_opening_angle(self) -> float: ...

    @elbow_opening_angle.setter
    def elbow_opening_angle(self, arg: float, /) -> None: ...

    @property
    def clearance(self) -> float: ...

    @clearance.setter
    def clearance(self, arg: float, /) -> None: ...

    @property
    def margins(self) -> Margins: ...

    @margins.setter
    def margins(self, arg: Margins, /) -> None: ...

class ReactionPlan:
    """A target pose, or zero-g, and the notes"""

    @property
    def name(self) -> Executed: ...

    @property
    def zero_g(self) -> bool: ...

    @property
    def target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def notes(self) -> list[Note]: ...

def plan_reaction(strategy: Strategy, robot: Robot, state: ModelState, ctx: ReactionContext) -> ReactionPlan: ...

def elbow_opening_plan(robot: Robot, state: ModelState, ctx: ReactionContext, chain: int) -> ReactionPlan: ...

def acceleration_capacity(state: ModelState, u: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], cap: float) -> float: ...

def motor_limited(limits: MotionLimits, state: ModelState, torque_limit: float, margin: float, direction: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]) -> MotionLimits: ...

MAX_RELEASES: int = 20

MAX_HISTORY: int = 67

MAX_NOTES: int = 322

class ZeroGReason(enum.IntEnum):
    EPS_G = 1

    STRATEGY = 2

    PERSISTS = 3

    NO_OPENING = 4

    STOPPED_YIELD = 5

    NO_TRAJECTORY = 6

class DetectionPath(enum.IntEnum):
    NONE = 0

    TRANSIENT = 1

    QUASI_STATIC = 2

    AT_REST = 3

class Decision(enum.IntEnum):
    NONE = 0

    COLLISION = 1

    CLAMPING = 2

class Events:
    """What the planner saw and did (events.hpp; NaN: never, 0: no chain)"""

    @property
    def detection_s(self) -> float: ...

    @property
    def detection_path(self) -> DetectionPath: ...

    @property
    def reaction_start_s(self) -> float: ...

    @property
    def history(self) -> list[Executed]: ...

    @property
    def history_dropped(self) -> int: ...

    @property
    def classified(self) -> bool: ...

    @property
    def classification(self) -> Classification: ...

    @property
    def zero_g_s(self) -> float: ...

    @property
    def has_features(self) -> bool: ...

    @property
    def features(self) -> Annotated[NDArray[numpy.float64], dict(shape=(29), order='C')]: ...

    @property
    def has_target(self) -> bool: ...

    @property
    def target(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def squeeze_chain(self) -> int: ...

    @property
    def decided_as(self) -> Decision: ...

    @property
    def decided_chain(self) -> int: ...

    @property
    def releases(self) -> int: ...

    @property
    def release_s(self) -> float: ...

    @property
    def pressed_harder_s(self) -> float: ...

    @property
    def press_stops(self) -> int: ...

    @property
    def pressed_seen_N(self) -> float: ...

    @property
    def pressed_allowed_N(self) -> float: ...

    @property
    def corrected_s(self) -> float: ...

    @property
    def rest_probes(self) -> int: ...

    @property
    def rest_probes_free(self) -> int: ...

    @property
    def notes(self) -> list[Note]: ...

    @property
    def notes_dropped(self) -> int: ...

class PlannerOutput:
    """What the planner commands this cycle"""

    @property
    def x_d(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def xd_d(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def xdd_d(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def zero_g(self) -> bool: ...

    @property
    def K(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def settle_s(self) -> float: ...

class Planner:
    """
    The reactive motion planner, Algorithm 1 with our additions (planner.hpp)
    """

    def __init__(self, robot: Robot, task: Trajectory, K_task: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], config: ReactionConfig, classifier: object | None, margins: Margins, squeeze_lever_m: float, squeeze_distance_m: float, squeeze_rest_floor_Nm: float, stiffness_blend_s: float) -> None: ...

    def reset(self, task: Trajectory) -> None: ...

    def desired(self, t: float) -> tuple: ...

    def step(self, t: float, F_hat: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], det: Detection, st: ModelState) -> PlannerOutput: ...

    @property
    def mode(self) -> Mode: ...

    @property
    def events(self) -> Events: ...

    @property
    def trajectory(self) -> Trajectory: ...

    @property
    def margins(self) -> Margins: ...

class ControllerConfig:
    """everything the compiled cycle reads (control/core_config.py fills it)"""

    def __init__(self) -> None: ...

    @property
    def dt(self) -> float: ...

    @dt.setter
    def dt(self, arg: float, /) -> None: ...

    @property
    def K(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @K.setter
    def K(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def D_xi(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @D_xi.setter
    def D_xi(self, arg: Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')], /) -> None: ...

    @property
    def velocity(self) -> VelocityEstimatorConfig: ...

    @velocity.setter
    def velocity(self, arg: VelocityEstimatorConfig, /) -> None: ...

    @property
    def clock(self) -> SampleClockConfig: ...

    @clock.setter
    def clock(self, arg: SampleClockConfig, /) -> None: ...

    @property
    def estimator(self) -> EstimatorKind: ...

    @estimator.setter
    def estimator(self, arg: EstimatorKind, /) -> None: ...

    @property
    def momentum(self) -> MomentumConfig: ...

    @momentum.setter
    def momentum(self, arg: MomentumConfig, /) -> None: ...

    @property
    def kalman(self) -> KalmanConfig: ...

    @kalman.setter
    def kalman(self, arg: KalmanConfig, /) -> None: ...

    @property
    def kalman_gains(self) -> KalmanGains: ...

    @kalman_gains.setter
    def kalman_gains(self, arg: KalmanGains, /) -> None: ...

    @property
    def fusion(self) -> FusionConfig: ...

    @fusion.setter
    def fusion(self, arg: FusionConfig, /) -> None: ...

    @property
    def fusion_gains(self) -> FusionGains: ...

    @fusion_gains.setter
    def fusion_gains(self, arg: FusionGains, /) -> None: ...

    @property
    def detection(self) -> DetectionConfig: ...

    @detection.setter
    def detection(self, arg: DetectionConfig, /) -> None: ...

    @property
    def supervisor(self) -> SupervisorConfig: ...

    @supervisor.setter
    def supervisor(self, arg: SupervisorConfig, /) -> None: ...

    @property
    def release(self) -> BrakeReleaseConfig: ...

    @release.setter
    def release(self, arg: BrakeReleaseConfig, /) -> None: ...

    @property
    def reaction(self) -> ReactionConfig: ...

    @reaction.setter
    def reaction(self, arg: ReactionConfig, /) -> None: ...

    @property
    def margins(self) -> Margins: ...

    @margins.setter
    def margins(self, arg: Margins, /) -> None: ...

    @property
    def squeeze_lever_m(self) -> float: ...

    @squeeze_lever_m.setter
    def squeeze_lever_m(self, arg: float, /) -> None: ...

    @property
    def squeeze_distance_m(self) -> float: ...

    @squeeze_distance_m.setter
    def squeeze_distance_m(self, arg: float, /) -> None: ...

    @property
    def squeeze_rest_floor_Nm(self) -> float: ...

    @squeeze_rest_floor_Nm.setter
    def squeeze_rest_floor_Nm(self, arg: float, /) -> None: ...

    @property
    def stiffness_blend_s(self) -> float: ...

    @stiffness_blend_s.setter
    def stiffness_blend_s(self, arg: float, /) -> None: ...

class Controller(Cycle):
    """the whole 1 kHz cycle, compiled (controller.hpp)"""

    def __init__(self, robot: Robot, task: Trajectory, config: ControllerConfig, classifier: object | None) -> None: ...

    def restart(self, task: Trajectory) -> None: ...

    def reject(self, t: float, fault: Fault) -> Command: ...

    @property
    def mode(self) -> Mode: ...

    @property
    def model(self) -> ModelState | None: ...

    @property
    def model_fresh(self) -> bool: ...

    @property
    def detection(self) -> Detection | None: ...

    @property
    def F_hat(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def x_d(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def duration_s(self) -> float: ...

    @property
    def max_duration_s(self) -> float: ...

    @property
    def max_cpu_s(self) -> float: ...

    @property
    def cpu_overruns(self) -> int: ...

    @property
    def cycles(self) -> int: ...

    @property
    def noise_warned(self) -> bool: ...

    @property
    def noise_warned_t(self) -> float: ...

    @property
    def noise_warned_sigma(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def noise_warned_raise(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...

    @property
    def no_model(self) -> bool: ...

    @property
    def supervisor(self) -> Supervisor: ...

    @property
    def planner(self) -> Planner: ...

    @property
    def estimator(self) -> Estimator: ...

    @property
    def detector(self) -> Detector: ...

    @property
    def velocity(self) -> Annotated[NDArray[numpy.float64], dict(shape=(3), order='C')]: ...
