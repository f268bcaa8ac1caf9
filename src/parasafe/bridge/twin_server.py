"""The twin as a robot on the network (``parasafe serve-twin``): MuJoCo at wall-clock pace, 1 kHz,
one measurement out and one command in per cycle (docs/protocol.md), with the drives' watchdog.

Cycle k wakes at its absolute deadline t0 + k * dt and sends measurement k first (so that its
timing is the clock's, not the physics'), logs the ground truth of sample k as the lock-step run
does (``sim.runner.GroundTruthLog``), waits up to ``command_window`` for the controller's answer,
and integrates the physics over [t_k, t_{k+1}] with it: the lock-step run's order. Without a new
valid command it holds the last torque; after ``watchdog_cycles`` such cycles the drives brake
(``DriveSettings``) until a reset request.
"""

from __future__ import annotations

import gc
import logging
import select
import socket
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .. import _core
from ..control.io import core_measurement
from ..errors import InputError
from ..sim.runner import GroundTruthLog
from ..sim.twin import Twin
from .faults import BridgeFaults, Injector
from .settings import DriveSettings

log = logging.getLogger("parasafe.bridge")


class _Bye:
    """What ``_receive`` returns for the controller's goodbye."""


_BYE = _Bye()
COMMAND_WINDOW = 100  # cycles over which the robot reports the share of cycles with a new command


@dataclass
class CommandCounts:
    """What the twin counted of the commands it received (docs/protocol.md, "Counters")."""

    received: int = 0
    valid: int = 0  # new valid commands (applied unless the brake holds)
    corrupt: int = 0
    duplicated: int = 0
    reordered: int = 0
    lost: int = 0
    late: int = 0  # computed from an older measurement than the last one sent
    superseded: int = 0  # a newer one arrived in the same cycle
    missing_cycles: int = 0  # cycles without a new valid command

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


class _Drives:
    """The three drives: the torque they apply, their watchdog and its brake (docs/protocol.md,
    "Watchdogs")."""

    def __init__(self, settings: DriveSettings, torque_limit: float):
        self.s, self.lim = settings, torque_limit
        self.tau = np.zeros(3)  # held between commands
        self.applied_seq = self.applied_ack = 0
        self.missing = 0  # consecutive cycles without a new valid command
        self.braking = False
        self.recent = deque([True] * COMMAND_WINDOW, maxlen=COMMAND_WINDOW)
        self.commands_ok = COMMAND_WINDOW
        self.events: list[dict] = []

    def torque(
        self,
        k: int,
        t: float,
        command: _core.CommandPacket | None,
        sent_seq: int,
        counts: CommandCounts,
        qd_a: np.ndarray,
    ) -> np.ndarray:
        """The torque from sample k (at robot time t) on, given the cycle's new valid command (or
        None) and the drives' own joint velocity."""
        ok = command is not None
        self.commands_ok += int(ok) - int(self.recent[0])
        self.recent.append(ok)
        if command is not None:
            counts.valid += 1
            if command.ack < sent_seq:
                counts.late += 1
            self.missing = 0
            if self.braking and command.reset:
                self.braking = False
                self.events.append({"cycle": k, "t": t, "event": "reset", "command_seq": command.seq})
            self.applied_seq, self.applied_ack = command.seq, command.ack
            if not self.braking:
                self.tau = np.asarray(command.tau, float)
        else:
            self.missing += 1
            counts.missing_cycles += 1
            if self.missing >= self.s.watchdog_cycles and not self.braking:
                self.braking = True
                self.events.append(
                    {
                        "cycle": k,
                        "t": t,
                        "event": "brake",
                        "missing_cycles": self.missing,
                        "last_command_seq": self.applied_seq,
                    }
                )
        if self.braking:  # each drive damps its own velocity, within the motor's torque
            self.tau = np.clip(-self.s.brake_damping * qd_a, -self.lim, self.lim)
        return self.tau


@dataclass
class TwinRun:
    """A finished serve-twin run: its log (``GroundTruthLog``'s keys plus the bridge's), the
    watchdog events, the counts and the twin loop's deadline statistics."""

    log: dict[str, np.ndarray]
    watchdog_events: list[dict]
    commands: CommandCounts
    measurements_injected: dict[str, int]
    commands_injected: dict[str, int]
    stats: dict
    realtime: dict
    ended: str  # "duration" | "bye" (the controller said goodbye) | "died" (kill-twin)

    def summary(self) -> dict:
        """twin.json: everything but the log."""
        return {
            "ended": self.ended,
            "commands": self.commands.as_dict(),
            "measurements_injected": self.measurements_injected,
            "commands_injected": self.commands_injected,
            "watchdog_events": self.watchdog_events,
            "stats": self.stats,
            "realtime": self.realtime,
        }


class TwinServer:
    """Serves ``twin`` on UDP ``host:port``. Raises InputError (one line) when the port is taken."""

    def __init__(
        self,
        twin: Twin,
        port: int,
        drive: DriveSettings = DriveSettings(),
        faults: BridgeFaults = BridgeFaults(),
        host: str = "127.0.0.1",
    ):
        if isinstance(port, bool) or not isinstance(port, int) or not 0 <= port <= 65535:
            raise InputError(f"--port must be an integer in 0..65535, got {port!r}")
        self.twin, self.drive, self.faults = twin, drive, faults
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        try:
            self.sock.bind((host, port))
        except OSError as exc:
            self.sock.close()
            raise InputError(
                f"udp://{host}:{port}: cannot listen there ({exc.strerror}): is the port in use?"
            ) from None
        self.address = self.sock.getsockname()
        self.period_ns = int(round(twin.control_dt * 1e9))
        self.peer: tuple[str, int] | None = None
        self.session = 0

    @property
    def port(self) -> int:
        return int(self.address[1])

    def close(self) -> None:
        self.sock.close()

    def _welcome(self, session: int) -> bytes:
        w = _core.WelcomePacket()
        w.session, w.period_ns = session, self.period_ns
        w.watchdog_cycles = self.drive.watchdog_cycles
        w.torque_limit = float(self.twin.params.torque_limit)
        w.has_imu = self.twin.imu is not None
        return _core.encode(w)

    def wait_for_controller(self, timeout_s: float | None = None) -> None:
        """Answer the first HELLO (docs/protocol.md, "Handshake"); InputError after the timeout."""
        timeout_s = self.drive.hello_timeout if timeout_s is None else timeout_s
        end = _core.monotonic_ns() + int(timeout_s * 1e9)
        while True:
            left = (end - _core.monotonic_ns()) * 1e-9
            if left <= 0:
                raise InputError(f"udp://{self.address[0]}:{self.port}: no controller said hello within {timeout_s} s")
            self.sock.settimeout(left)
            try:
                data, peer = self.sock.recvfrom(2048)
            except TimeoutError:
                continue
            status, hello = _core.decode_hello(data)
            if status != _core.DecodeStatus.OK:
                continue
            if hello.period_ns != self.period_ns:
                log.warning(
                    "a controller asked for a %d ns cycle, the twin runs %d ns", hello.period_ns, self.period_ns
                )
            self.peer, self.session = peer, hello.session
            self.sock.sendto(self._welcome(hello.session), peer)
            self.sock.setblocking(False)
            return

    def run(self, duration: float, progress: Callable[[int, int], object] | None = None) -> TwinRun:
        """Serve ``duration`` s of wall-clock time (after ``wait_for_controller``)."""
        if self.peer is None:
            raise InputError("no controller: call wait_for_controller() first")
        twin, drive, faults, peer = self.twin, self.drive, self.faults, self.peer
        n = int(round(duration / twin.control_dt))
        truth = GroundTruthLog(twin, n)
        lg = truth.log
        lg["braking"] = np.zeros(n, dtype=bool)  # the drives braked from sample k on
        lg["tau_cmd"] = np.zeros((n, 3))  # the torque the drives were told to apply from sample k on
        lg["qd_a"] = np.zeros((n, 3))  # the drives' own joint velocity at sample k (what the brake damps)
        lg["command_seq"] = np.zeros(n, dtype=np.int64)  # the command applied from sample k on (0: none)
        lg["command_ack"] = np.zeros(n, dtype=np.int64)  # the measurement it was computed from
        lg["send_ns"] = np.zeros(n, dtype=np.int64)  # when measurement k was sent (CLOCK_MONOTONIC)
        lg["seq"] = np.zeros(n, dtype=np.int64)  # its sequence number
        meas_link = Injector(faults.measurements, faults.seed * 2 + 1)
        cmd_link = Injector(faults.commands, faults.seed * 2 + 2)
        counts = CommandCounts()
        tracker = _core.SequenceTracker()
        drives = _Drives(drive, float(twin.params.torque_limit))
        stats = _core.DeadlineStats(self.period_ns)
        realtime = _core.apply_realtime(drive.priority, -1, True)
        if realtime["warning"]:
            log.warning("twin server: %s", realtime["warning"])
        window_ns = int(round(drive.command_window * 1e9))
        pkt = _core.MeasurementPacket()
        pkt.session = self.session
        pacer = _core.Pacer(self.period_ns, int(round(drive.wake_spin * 1e9)))
        sent_seq = 0  # the newest measurement sent

        def prepare(k: int, due_ns: int) -> list[bytes]:
            """Measurement k's packet, stamped with the time it is due to leave, and what the
            injected faults let out in cycle k; sample k's log row. Built before the cycle's
            deadline: at the deadline only the send is left."""
            nonlocal sent_seq
            m = twin.last_measurement
            pkt.m = core_measurement(m)
            pkt.ack, pkt.braking = drives.applied_seq, drives.braking
            pkt.missed_commands, pkt.commands_ok = drives.missing, drives.commands_ok
            pkt.send_ns = due_ns
            meas_link.push(k, _core.encode(pkt))
            sent_seq = int(m.seq)
            lg["seq"][k] = sent_seq
            truth.record(k)
            lg["qd_a"][k] = twin.true_qd_a()
            return meas_link.due(k)

        def transmit(k: int, packets: list[bytes]) -> None:
            lg["send_ns"][k] = _core.monotonic_ns()  # when it left (the latency's start)
            for data in packets:
                try:
                    self.sock.sendto(data, peer)
                except OSError:
                    pass  # the controller's port is gone: the watchdog handles its silence

        def send(k: int) -> None:
            """Measurement k to the controller now (through the injected faults)."""
            transmit(k, prepare(k, _core.monotonic_ns()))

        def step(k: int, command: _core.CommandPacket | None) -> None:
            """The drives' torque from sample k on (the command, held, or the brake), integrated."""
            tau = drives.torque(k, twin.time, command, sent_seq, counts, lg["qd_a"][k])
            twin.step(tau)
            lg["tau_cmd"][k], lg["tau"][k], lg["braking"][k] = tau, twin.tau_applied, drives.braking
            lg["command_seq"][k], lg["command_ack"][k] = drives.applied_seq, drives.applied_ack

        ended, rows = "duration", n
        gc.collect()
        gc.freeze()  # the objects made so far are never scanned again
        gc.disable()  # no collection pauses in the loop (reference counting still frees)
        try:
            # sample 0 goes out until the controller answers it: its first command starts the clock
            # (docs/protocol.md, "The session"), so that a slow start of the controller costs no cycle
            send(0)
            first = self._first_command(send, cmd_link, tracker, counts)
            t0 = _core.monotonic_ns()  # the clock's origin: the first command's arrival
            if isinstance(first, _Bye):
                ended, rows = "bye", 0
            else:
                step(0, first)
                pacer.start(t0 + self.period_ns)
            for k in range(1, n if ended == "duration" else 1):
                packets = prepare(k, pacer.next_ns)
                expected = pacer.wait()
                start = _core.monotonic_ns()
                if faults.kill_twin_s is not None and twin.time >= faults.kill_twin_s - 1e-9:
                    ended, rows = "died", k  # silent from here: no measurement, no goodbye
                    break
                transmit(k, packets)
                command = self._await_command(k, sent_seq, expected + window_ns, cmd_link, tracker, counts)
                if isinstance(command, _Bye):
                    ended, rows = "bye", k  # sample k was sent, its torque never applied
                    break
                step(k, command)
                stats.add(expected, start, _core.monotonic_ns())
                if progress is not None and k % 100 == 0:
                    progress(k, n)
        finally:
            gc.enable()
            gc.unfreeze()
        if rows < n:
            for key in list(lg):
                lg[key] = lg[key][:rows]
        if ended != "died":
            self.say_bye()
        return TwinRun(
            truth.finish(),
            drives.events,
            counts,
            meas_link.counts,
            cmd_link.counts,
            stats.summary(),
            realtime,
            ended,
        )

    def _first_command(
        self,
        send: Callable[[int], None],
        link: Injector,
        tracker: _core.SequenceTracker,
        counts: CommandCounts,
    ) -> _core.CommandPacket | _Bye:
        """Wait for the controller's first valid command (the answer to sample 0), sending sample 0
        again every 100 ms; ``_BYE`` if it says goodbye instead. InputError after hello_timeout."""
        t0 = _core.monotonic_ns()
        end = t0 + int(self.drive.hello_timeout * 1e9)
        resend = t0 + 100_000_000
        while True:
            now = _core.monotonic_ns()
            cycle = (now - t0) // self.period_ns  # the link's clock while the twin's stands still
            got = self._receive(cycle, link, tracker, counts)
            if got is not None:
                return got
            if now >= end:
                raise InputError(f"the controller sent no command within {self.drive.hello_timeout} s of the handshake")
            if now >= resend:
                send(0)
                resend = now + 100_000_000
            select.select([self.sock], [], [], 1e-3)

    def _await_command(
        self,
        k: int,
        seq: int,
        until_ns: int,
        link: Injector,
        tracker: _core.SequenceTracker,
        counts: CommandCounts,
    ) -> _core.CommandPacket | _Bye | None:
        """The newest new valid command of cycle k: waits until the answer to measurement ``seq``
        has come or ``until_ns`` has passed (then an older one, or None)."""
        newest: _core.CommandPacket | None = None
        while True:
            got = self._receive(k, link, tracker, counts)
            if isinstance(got, _Bye):
                return got
            if got is not None:
                if newest is not None:
                    counts.superseded += 1
                newest = got
                if newest.ack >= seq:
                    return newest
            left = until_ns - _core.monotonic_ns()
            if left <= 0:
                return newest
            select.select([self.sock], [], [], left * 1e-9)

    def _receive(
        self, k: int, link: Injector, tracker: _core.SequenceTracker, counts: CommandCounts
    ) -> _core.CommandPacket | _Bye | None:
        """The newest new valid command that arrived (through the injected faults, due at cycle k),
        None if there is none, ``_BYE`` if the controller said goodbye; counts the rest."""
        while True:
            try:
                data = self.sock.recv(2048)
            except BlockingIOError:
                break
            except ConnectionRefusedError:  # the ICMP error of an earlier send: read on
                continue
            link.push(k, data)
        newest: _core.CommandPacket | None = None
        for data in link.due(k):
            counts.received += 1
            status, c = _core.decode_command(data)
            if status != _core.DecodeStatus.OK or c is None or c.session != self.session:
                kind = _core.check_packet(data)[1]
                if kind == _core.PacketKind.BYE:
                    bye = _core.decode_bye(data)[1]
                    if bye is not None and bye.session == self.session:
                        return _BYE
                if kind not in (_core.PacketKind.HELLO, _core.PacketKind.BYE):  # a repeated hello is no fault
                    counts.corrupt += 1
                continue
            verdict, lost_delta = tracker.classify(c.seq)
            counts.lost += lost_delta
            if verdict == _core.SequenceVerdict.DUPLICATE:
                counts.duplicated += 1
            elif verdict == _core.SequenceVerdict.REORDERED:
                counts.reordered += 1
            else:
                if newest is not None:
                    counts.superseded += 1
                newest = c
        return newest

    def say_bye(self) -> None:
        if self.peer is None:
            return
        bye = _core.ByePacket()
        bye.session = self.session
        try:
            self.sock.sendto(_core.encode(bye), self.peer)
        except OSError:
            pass
