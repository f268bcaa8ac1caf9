"""The bridge's settings (SI units). The C++ configs (LoopConfig, PdConfig) carry the same field names."""

from __future__ import annotations

from dataclasses import dataclass

from ..model.validation import as_number


@dataclass(frozen=True)
class LoopSettings:
    """The controller's real-time loop (src/core/realtime_loop.hpp). Its cycle is the robot's (the
    handshake tells it); a measurement is due one cycle after the previous one:

    - deadline: a cycle must have sent its command within half a cycle of its measurement's
      expected arrival; the other half is the robot's (sampling, its own computing, the wire);
    - read_timeout: a measurement that has not come 0.3 ms after it was due is missing, and the
      cycle runs with the last one (the controller bridges it, then trips). The stale cycle's
      command must still reach the drives inside their command window (0.6 ms after they sent the
      measurement): read_timeout + compute + the wire must stay below it, with a margin for a loaded
      machine, and read_timeout above the measurement's own latency (docs/protocol.md, "A controller cycle");
    - priority: SCHED_FIFO priority where permitted (the authors' bench runs its EtherLab
      application at 98 on PREEMPT_RT; 80 leaves the kernel's own real-time threads above it).
    """

    deadline: float = 0.5e-3  # s
    read_timeout: float = 0.3e-3  # s
    start_timeout: float = 2.0  # s to wait for the first measurement after the handshake
    silence_timeout: float = 1.0  # s without a measurement: the robot is gone, the loop ends
    connect_timeout: float = 5.0  # s for the handshake
    priority: int = 80
    cpu: int = -1  # -1: any CPU
    lock_memory: bool = True
    record_capacity: int = 65536  # cycles of records between two drains (65 s at 1 kHz)
    event_capacity: int = 4096

    def __post_init__(self) -> None:
        for name in ("deadline", "read_timeout", "start_timeout", "silence_timeout", "connect_timeout"):
            as_number(getattr(self, name), f"LoopSettings.{name}", low=0, low_open=True)
        as_number(self.priority, "LoopSettings.priority", low=0, high=99, integer=True)
        as_number(self.cpu, "LoopSettings.cpu", low=-1, integer=True)
        as_number(self.record_capacity, "LoopSettings.record_capacity", low=2, integer=True)
        as_number(self.event_capacity, "LoopSettings.event_capacity", low=2, integer=True)


@dataclass(frozen=True)
class PdSettings:
    """The stand-in cycle (src/core/pd_cycle.hpp): a joint-space PD on the task's inverse
    kinematics. kp and kd give about 8 Hz and a damping ratio near 1 on the bench's links (about
    0.4 kg m^2 at a motor); max_stale_cycles is the supervisor's rule (SupervisorSettings)."""

    kp: float = 1000.0  # Nm/rad
    kd: float = 40.0  # Nm s/rad
    max_stale_cycles: int = 3

    def __post_init__(self) -> None:
        as_number(self.kp, "PdSettings.kp", low=0)
        as_number(self.kd, "PdSettings.kd", low=0)
        as_number(self.max_stale_cycles, "PdSettings.max_stale_cycles", low=0, integer=True)


@dataclass(frozen=True)
class DriveSettings:
    """The twin server's drives. Their watchdog, as a drive's fault reaction: after
    ``watchdog_cycles`` cycles without a new valid command the drives brake, each joint with
    tau = -brake_damping * qd_a (its own velocity) clipped to the motor's torque limit, and hold
    that until a command carrying the reset flag arrives (docs/protocol.md, "Watchdogs")."""

    watchdog_cycles: int = 3
    brake_damping: float = 5.0  # Nm s/rad per joint: a time constant of ~0.1 s on the bench's links
    # s after sending a measurement that the twin waits for its answer before integrating the cycle
    # without it: a bit more than the controller's deadline, leaving the twin 0.4 ms of its 1 ms cycle
    command_window: float = 0.6e-3
    priority: int = 70  # SCHED_FIFO priority of the twin's loop where permitted (below the controller's)
    # s of each cycle's wait the twin spends polling the clock instead of asleep: a timer wake-up on a
    # kernel without PREEMPT_RT comes tens of us late, a fieldbus cycle does not. Off by default: a
    # real-time thread that spins can hold off the kernel's deferred work on its CPU (README, "The
    # soak over the bridge": 0.15 ms cut the jitter, and the run had more brakes)
    wake_spin: float = 0.0
    hello_timeout: float = 120.0  # s to wait for a controller (it builds its scenario first)

    def __post_init__(self) -> None:
        as_number(self.watchdog_cycles, "DriveSettings.watchdog_cycles", low=1, integer=True)
        as_number(self.brake_damping, "DriveSettings.brake_damping", low=0)
        as_number(self.priority, "DriveSettings.priority", low=0, high=99, integer=True)
        as_number(self.hello_timeout, "DriveSettings.hello_timeout", low=0, low_open=True)
        as_number(self.command_window, "DriveSettings.command_window", low=0)
        as_number(self.wake_spin, "DriveSettings.wake_spin", low=0, high=0.5e-3)
