"""The controller's end of the bridge, in this process: the UDP robot interface against a robot
played by the test (each packet fault detected and counted, never handed to the loop), the
real-time loop's rings, and the stand-in cycle's stale rule through the loop (safe state within
max_stale_cycles of the first missing measurement)."""

from __future__ import annotations

import socket
import struct
import threading
import time
import zlib

import numpy as np
import pytest

from parasafe import _core
from parasafe.bridge.control import check_cpu, loop_config, parse_robot_url, stand_in_cycle
from parasafe.bridge.settings import LoopSettings, PdSettings
from parasafe.control.trajectory import hold
from parasafe.errors import InputError
from parasafe.model.robot import Robot, load_robot

pytestmark = [pytest.mark.wall_clock, pytest.mark.xdist_group("wall_clock")]  # threads and sockets on time

PERIOD_S = 1e-3
# The loop tests below run the robot at 100 Hz: the loop's rules are in cycles, whatever the
# period, and a test thread in Python cannot keep a 1 kHz stream steady on a busy machine
SLOW_PERIOD_S = 10e-3


class FakeRobot:
    """The robot's end of docs/protocol.md, played by hand: answers the HELLO, then sends what the
    test tells it to."""

    def __init__(self):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.bind(("127.0.0.1", 0))
        self.sock.settimeout(5.0)
        self.port = self.sock.getsockname()[1]
        self.session = 0
        self.peer = None
        self.thread = threading.Thread(target=self._accept, daemon=True)
        self.thread.start()

    def _accept(self):
        data, self.peer = self.sock.recvfrom(256)
        status, hello = _core.decode_hello(data)
        assert status == _core.DecodeStatus.OK
        self.session = hello.session
        w = _core.WelcomePacket()
        w.session, w.period_ns, w.watchdog_cycles, w.torque_limit = hello.session, hello.period_ns, 3, 50.0
        self.sock.sendto(_core.encode(w), self.peer)

    def connect(self, period: float = PERIOD_S) -> _core.UdpRobot:
        robot = _core.UdpRobot()
        ok, error = robot.open("127.0.0.1", self.port, period, 5.0)
        assert ok, error
        self.thread.join()
        return robot

    def packet(self, seq: int, period: float = PERIOD_S, qa=(0.1, 0.2, 0.3)) -> bytes:
        p = _core.MeasurementPacket()
        p.session = self.session
        m = p.m
        m.seq, m.t = seq, (seq - 1) * period
        m.qa, m.qp, m.tau = np.array(qa), np.array([1.0, 1.0, 1.0]), np.zeros(3)
        p.m = m
        return _core.encode(p)

    def send(self, data: bytes):
        self.sock.sendto(data, self.peer)

    def close(self):
        self.sock.close()


@pytest.fixture
def fake():
    f = FakeRobot()
    yield f
    f.close()


def read(robot: _core.UdpRobot, timeout: float = 0.2):
    status, m = robot.read(timeout)
    return status, (m.seq if status == _core.ReadStatus.NEW else None)


def test_udp_robot_detects_each_packet_fault(fake):
    robot = fake.connect()
    NEW, TIMEOUT = _core.ReadStatus.NEW, _core.ReadStatus.TIMEOUT
    fake.send(fake.packet(1))
    assert read(robot) == (NEW, 1)
    fake.send(fake.packet(1))  # duplicated
    assert read(robot)[0] == TIMEOUT
    fake.send(fake.packet(2))
    assert read(robot) == (NEW, 2)
    fake.send(fake.packet(4))  # 3 is missing
    assert read(robot) == (NEW, 4)
    fake.send(fake.packet(3))  # arrives late, out of order
    assert read(robot)[0] == TIMEOUT
    bad = bytearray(fake.packet(5))
    bad[60] ^= 0x10  # one bit of qa flipped
    fake.send(bytes(bad))
    assert read(robot)[0] == TIMEOUT  # corrupt: never handed over
    other = fake.packet(5)
    other = other[:8] + struct.pack("<I", fake.session ^ 1) + other[12:-4]
    fake.send(other + struct.pack("<I", zlib.crc32(other)))  # another session, well formed
    assert read(robot)[0] == TIMEOUT
    v2 = fake.packet(5)
    v2 = v2[:4] + struct.pack("<H", 2) + v2[6:-4]
    fake.send(v2 + struct.pack("<I", zlib.crc32(v2)))  # protocol version 2
    assert read(robot)[0] == TIMEOUT
    fake.send(fake.packet(5))
    fake.send(fake.packet(6))  # two new ones before the loop reads: the newest wins
    time.sleep(0.05)
    assert read(robot) == (NEW, 6)
    s = robot.stats()
    assert s["accepted"] == 4  # 1, 2, 4, 6
    assert s["duplicated"] == 1
    assert s["reordered"] == 1
    assert s["lost"] == 0  # 3 was counted lost at 4 and taken back when it came
    assert s["corrupt"] == 3  # the flipped bit, the other session, the other version
    assert s["superseded"] == 1  # 5
    assert s["timeouts"] == 5
    fake.send(fake.packet(9))  # 7 and 8 never come
    assert read(robot) == (NEW, 9)
    assert robot.stats()["lost"] == 2
    bye = _core.ByePacket()
    bye.session = fake.session
    fake.send(_core.encode(bye))
    assert read(robot)[0] == _core.ReadStatus.CLOSED
    robot.close()


def test_udp_robot_says_when_nobody_answers():
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.bind(("127.0.0.1", 0))  # a port that is open but never answers
    port = s.getsockname()[1]
    robot = _core.UdpRobot()
    t0 = time.monotonic()
    ok, error = robot.open("127.0.0.1", port, PERIOD_S, 0.3)
    assert not ok and error == f"udp://127.0.0.1:{port}: no answer within 0.3 s (is the robot running?)"
    assert 0.3 <= time.monotonic() - t0 < 2.0
    ok, error = robot.open("no-such-host.invalid", port, PERIOD_S, 0.3)
    assert not ok and error.startswith("udp://no-such-host.invalid:") and "unknown host" in error
    s.close()


def test_robot_url_and_cpu_checks():
    assert parse_robot_url("udp://127.0.0.1:5555") == ("127.0.0.1", 5555)
    for bad in ("tcp://127.0.0.1:5555", "udp://127.0.0.1", "127.0.0.1:5555", "udp://:5555", "udp://h:99999"):
        with pytest.raises(InputError, match="expected udp://HOST:PORT"):
            parse_robot_url(bad)
    assert check_cpu(-1) == -1 and check_cpu(0) == 0
    with pytest.raises(InputError, match=r"--cpu 64: this machine lets the process run on CPUs 0\.\."):
        check_cpu(64)


def pd_cycle(max_stale: int = 3, period: float = PERIOD_S) -> _core.PdCycle:
    return stand_in_cycle(load_robot(), hold(np.zeros(3)), PdSettings(max_stale_cycles=max_stale), period)


def measurement_at(robot: Robot, seq: int, x=(0.0, 0.0, 0.0)) -> _core.Measurement:
    q = robot.inverse_kinematics(np.asarray(x, float))
    m = _core.Measurement()
    m.seq, m.t, m.qa, m.qp, m.tau = seq, (seq - 1) * PERIOD_S, q[0::3], q[1::3], np.zeros(3)
    return m


def test_pd_cycle_bridges_max_stale_cycles_then_trips_to_zero_torque():
    robot = load_robot()
    cycle = pd_cycle(max_stale=3)
    c = cycle.step(measurement_at(robot, 1, (0.01, 0.0, 0.0)))  # 1 cm off the held pose: a restoring torque
    assert c.mode == _core.Mode.TASK and np.abs(c.tau).max() > 0.1
    m = measurement_at(robot, 2, (0.01, 0.0, 0.0))
    first = cycle.step(m)
    for _ in range(3):  # the same sample again: bridged with the last command
        c = cycle.step(m)
        assert c.mode == _core.Mode.TASK
        np.testing.assert_array_equal(c.tau, first.tau)
    c = cycle.step(m)  # the fourth stale cycle trips
    assert c.mode == _core.Mode.SAFE_TORQUE_OFF and c.fault == _core.Fault.STALE_MEASUREMENT
    np.testing.assert_array_equal(c.tau, np.zeros(3))
    c = cycle.step(measurement_at(robot, 3))  # latched: new data does not bring it back
    assert c.mode == _core.Mode.SAFE_TORQUE_OFF
    cycle.request_reset()
    c = cycle.step(measurement_at(robot, 4))
    assert c.mode == _core.Mode.TASK and c.fault == _core.Fault.NONE
    bad = measurement_at(robot, 5)
    bad.qa = np.array([np.nan, 0.0, 0.0])
    c = cycle.step(bad)
    assert c.fault == _core.Fault.MEASUREMENT_NONFINITE and np.all(c.tau == 0)


def test_pd_cycle_holds_its_pose():
    """Displaced by 1 cm, the PD pushes back: the torque's virtual work on the displacement is negative."""
    robot = load_robot()
    cycle = pd_cycle()
    cycle.step(measurement_at(robot, 1))  # the held pose (the task's x = 0)
    st = robot.update(measurement_at(robot, 2, (0.01, 0.0, 0.0)).qa, np.zeros(3), x_guess=np.array([0.01, 0.0, 0.0]))
    c = cycle.step(measurement_at(robot, 2, (0.01, 0.0, 0.0)))
    F = np.linalg.solve(st.J_xqa.T, c.tau)  # the wrench the joint torques exert on the platform
    assert F[0] < -1.0  # pushes back along x


def lockstep_loop(cycle, record_capacity=65536, event_capacity=4096):
    robot = _core.InProcessRobot()
    cfg = loop_config(LoopSettings(record_capacity=record_capacity, event_capacity=event_capacity), PERIOD_S, True)
    cfg.priority, cfg.lock_memory = 0, False
    return robot, _core.RealtimeLoop(robot, cycle, cfg)


def test_ring_delivers_every_record_in_order_while_the_loop_runs():
    """The loop's thread pushes a record per cycle while this thread drains them concurrently:
    every cycle arrives once, in order, none dropped."""
    robot_model = load_robot()
    robot, loop = lockstep_loop(pd_cycle(), record_capacity=256)
    loop.start()
    seen = []
    m = measurement_at(robot_model, 1)
    for k in range(3000):
        m.seq, m.t = k + 1, k * PERIOD_S
        robot.put(m)
        assert robot.take(5.0) is not None
        if k % 50 == 0:
            seen.append(loop.drain_records()["cycle"])
    robot.close()
    loop.stop()
    seen.append(loop.drain_records()["cycle"])
    cycles = np.concatenate(seen)
    np.testing.assert_array_equal(cycles, np.arange(3000))
    assert loop.counters()["records_dropped"] == 0


def test_ring_drops_and_counts_when_nobody_drains():
    robot_model = load_robot()
    robot, loop = lockstep_loop(pd_cycle(), record_capacity=16)
    loop.start()
    m = measurement_at(robot_model, 1)
    for k in range(100):
        m.seq, m.t = k + 1, k * PERIOD_S
        robot.put(m)
        assert robot.take(5.0) is not None
    robot.close()
    loop.stop()
    rec = loop.drain_records()
    np.testing.assert_array_equal(rec["cycle"], np.arange(16))  # the first 16, then full
    assert loop.counters()["records_dropped"] == 100 - 16
    assert len(loop.drain_records()["cycle"]) == 0


class Streamer(threading.Thread):
    """Sends ``n`` measurements, one per SLOW_PERIOD_S, to a connected UdpRobot, then falls silent
    (the robot dies without a goodbye); ``drop`` skips those sequence numbers."""

    def __init__(self, fake: FakeRobot, n: int, drop=()):
        super().__init__(daemon=True)
        self.fake, self.n, self.drop = fake, n, set(drop)

    def run(self):
        t0 = time.monotonic()
        for k in range(self.n):
            time.sleep(max(0.0, t0 + k * SLOW_PERIOD_S - time.monotonic()))
            if k + 1 not in self.drop:
                self.fake.send(self.fake.packet(k + 1, SLOW_PERIOD_S))


def run_against(fake: FakeRobot, n: int, drop=()):
    robot = fake.connect(SLOW_PERIOD_S)
    settings = LoopSettings(
        priority=0, lock_memory=False, silence_timeout=0.5, read_timeout=SLOW_PERIOD_S / 2, deadline=SLOW_PERIOD_S / 2
    )
    loop = _core.RealtimeLoop(robot, pd_cycle(period=SLOW_PERIOD_S), loop_config(settings, SLOW_PERIOD_S))
    loop.start()
    streamer = Streamer(fake, n, drop)
    streamer.start()
    assert loop.wait(10.0), "the loop did not end after the robot fell silent"
    streamer.join()
    link = robot.stats()
    robot.close()
    return loop.drain_records(), [e for e in loop.drain_events()], link


def test_loop_enters_the_safe_state_when_measurements_stop(fake):
    """The robot streams 100 samples, then dies: the stale rule bridges max_stale_cycles (3) stale
    cycles and the next one is in the safe state, torque off; after silence_timeout the loop ends."""
    rec, events, _ = run_against(fake, 100)
    kinds = [e[2] for e in events]
    assert kinds[-1] == _core.EventKind.ROBOT_SILENT
    lost = [e for e in events if e[2] == _core.EventKind.MEASUREMENTS_LOST]
    faults = [e for e in events if e[2] == _core.EventKind.FAULT]
    assert len(faults) == 1 and faults[0][3] == int(_core.Fault.STALE_MEASUREMENT)
    last = lost[-1][0]  # the first cycle without a measurement after the last one
    assert rec["seq"][last - 1] == 100 and rec["fresh"][last - 1]
    trip = faults[0][0]
    assert trip - last == 3  # stale cycles last, last+1, last+2 bridged; last+3 trips
    np.testing.assert_array_equal(rec["tau"][trip:], 0.0)
    assert np.all(rec["mode"][trip:] == int(_core.Mode.SAFE_TORQUE_OFF))
    assert np.all(rec["mode"][last:trip] == int(_core.Mode.TASK))
    for k in range(last, trip):  # the bridged cycles repeat the last command
        np.testing.assert_array_equal(rec["tau"][k], rec["tau"][last - 1])
    # the loop kept cycling while the robot was silent (one stale cycle per period after the
    # first timeout) until silence_timeout (0.5 s) ended it
    assert 40 <= len(rec["cycle"]) - last <= 55


def test_loop_bridges_lost_measurements(fake):
    """Every tenth sample lost: each is counted lost and is a stale cycle that repeats the last
    command; single losses never trip the cycle, the robot's death does (or, on a machine too
    busy to run the streaming thread, a run of four stale cycles: the rule, wherever it comes).
    A sample that waits in the socket behind a newer one (the loop was late to read) is
    superseded, as the newest measurement wins: it is counted, never lost."""
    drop = set(range(20, 100, 10))
    rec, events, link = run_against(fake, 100, drop)
    assert link["lost"] == len(drop)
    fresh = rec["fresh"].astype(bool)
    used = set(rec["seq"][fresh].tolist())
    assert used <= set(range(1, 101)) - drop
    assert len(set(range(1, 101)) - drop - used) == link["superseded"]
    assert rec["seq"][fresh][-1] == 100
    for k in np.nonzero(~fresh)[0]:
        if rec["mode"][k] == int(_core.Mode.TASK):
            np.testing.assert_array_equal(rec["tau"][k], rec["tau"][k - 1])
    death = int(np.nonzero(rec["seq"] == 100)[0][0])
    back = [e for e in events if e[2] == _core.EventKind.MEASUREMENTS_BACK]
    starts = [e[0] for e in events if e[2] == _core.EventKind.MEASUREMENTS_LOST]
    assert len(back) >= len(drop)  # each loss a stale run (this machine's scheduling may add some)
    faults = [e[0] for e in events if e[2] == _core.EventKind.FAULT]
    assert len(faults) == 1
    if not any(e[4] > 3 for e in back):  # no run long enough to trip before the death
        assert faults[0] == death + 4  # the death trips it: its fourth stale cycle
    else:
        assert faults[0] - 3 in starts  # a stall of the machine tripped it, at a run's fourth cycle
    assert not np.any(rec["fresh"][death + 1 :])


@pytest.mark.parametrize("spin_ns", [0, 200_000])
def test_the_pacer_starts_each_cycle_on_its_grid_never_before_its_deadline(spin_ns):
    """Absolute deadlines t0 + k period, whether the wait ends asleep or polling the clock
    (DriveSettings.wake_spin); a spin longer than half a cycle is refused where it is set."""
    period = 1_000_000
    pacer = _core.Pacer(period, spin_ns)
    t0 = _core.monotonic_ns() + period
    pacer.start(t0)
    for k in range(20):
        deadline = pacer.wait()
        assert deadline == t0 + k * period and _core.monotonic_ns() >= deadline
    assert pacer.next_ns == t0 + 20 * period and pacer.spin_ns == spin_ns


def test_drive_settings_refuse_a_spin_beyond_half_a_cycle():
    from parasafe.bridge.settings import DriveSettings

    with pytest.raises(InputError, match="DriveSettings.wake_spin"):
        DriveSettings(wake_spin=1e-3)
