"""The bridge's packet codec (src/core/protocol.cpp, docs/protocol.md): round trips, the layout the
docs print (a client written from the docs alone agrees with the codec byte by byte), and the
rejection of every kind of bad packet."""

from __future__ import annotations

import re
import struct
import zlib
from pathlib import Path

import numpy as np
import pytest

from parasafe import _core

ROOT = Path(__file__).resolve().parents[1]


def doc_client() -> dict:
    """The Python client of docs/protocol.md ("Writing a client in another language"), run as written."""
    text = (ROOT / "docs" / "protocol.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert len(blocks) == 1
    ns: dict = {}
    exec(blocks[0], ns)
    return ns


def measurement(rng: np.random.Generator, imu: bool = True) -> _core.MeasurementPacket:
    p = _core.MeasurementPacket()
    p.session = int(rng.integers(1, 2**32))
    p.ack = int(rng.integers(0, 2**63))
    p.send_ns = int(rng.integers(-(2**62), 2**62))
    p.braking = bool(rng.integers(2))
    p.missed_commands = int(rng.integers(0, 2**32))
    p.commands_ok = int(rng.integers(0, 101))
    m = p.m
    m.t, m.seq = float(rng.normal()), int(rng.integers(1, 2**63))
    m.qa, m.qp, m.tau = rng.normal(size=3), rng.normal(size=3), rng.normal(size=3) * 50
    if imu:
        s = _core.ImuSample()
        s.t, s.seq, s.acc, s.gyro = (
            float(rng.normal()),
            int(rng.integers(0, 2**62)),
            rng.normal(size=3),
            rng.normal(size=3),
        )
        m.has_imu, m.imu = True, s
    p.m = m
    return p


def command(rng: np.random.Generator) -> _core.CommandPacket:
    c = _core.CommandPacket()
    c.session, c.seq, c.ack = int(rng.integers(1, 2**32)), int(rng.integers(1, 2**63)), int(rng.integers(0, 2**63))
    c.reset = bool(rng.integers(2))
    c.tau = rng.normal(size=3) * 20
    c.mode = _core.Mode(int(rng.integers(0, 6)))
    c.fault = _core.Fault(int(rng.integers(0, 19)))
    return c


def test_crc32_is_zlibs():
    rng = np.random.default_rng(0)
    assert _core.crc32(b"123456789") == 0xCBF43926  # the check value of CRC-32/IEEE
    for n in (0, 1, 7, 64, 200):
        data = rng.integers(0, 256, n, dtype=np.uint8).tobytes()
        assert _core.crc32(data) == zlib.crc32(data)


def test_sizes_are_the_documented_ones():
    sizes = {"HELLO": 32, "WELCOME": 48, "MEASUREMENT": 200, "COMMAND": 64, "BYE": 28, "HEADER": 24}
    for name, size in sizes.items():
        assert getattr(_core, f"{name}_SIZE") == size
    ns = doc_client()
    assert ns["MEASUREMENT"].size == 200 and ns["COMMAND"].size == 64


def test_measurement_round_trip_with_and_without_imu():
    rng = np.random.default_rng(1)
    for k in range(200):
        p = measurement(rng, imu=k % 2 == 0)
        data = _core.encode(p)
        assert len(data) == 200
        status, q = _core.decode_measurement(data)
        assert status == _core.DecodeStatus.OK
        for name in ("session", "ack", "send_ns", "braking", "missed_commands", "commands_ok"):
            assert getattr(q, name) == getattr(p, name), name
        for name in ("t", "seq", "has_imu"):
            assert getattr(q.m, name) == getattr(p.m, name), name
        for name in ("qa", "qp", "tau"):
            np.testing.assert_array_equal(getattr(q.m, name), getattr(p.m, name))  # bit for bit
        if p.m.has_imu:
            assert (q.m.imu.t, q.m.imu.seq) == (p.m.imu.t, p.m.imu.seq)
            np.testing.assert_array_equal(q.m.imu.acc, p.m.imu.acc)
            np.testing.assert_array_equal(q.m.imu.gyro, p.m.imu.gyro)
        assert _core.encode(q) == data  # and back


def test_command_hello_welcome_bye_round_trip():
    rng = np.random.default_rng(2)
    for _ in range(200):
        c = command(rng)
        status, d = _core.decode_command(_core.encode(c))
        assert status == _core.DecodeStatus.OK
        assert (d.session, d.seq, d.ack, d.reset, d.mode, d.fault) == (
            c.session,
            c.seq,
            c.ack,
            c.reset,
            c.mode,
            c.fault,
        )
        np.testing.assert_array_equal(d.tau, c.tau)
    h = _core.HelloPacket()
    h.session, h.period_ns = 0xDEADBEEF, 1_000_000
    status, h2 = _core.decode_hello(_core.encode(h))
    assert status == _core.DecodeStatus.OK and (h2.session, h2.period_ns) == (h.session, h.period_ns)
    w = _core.WelcomePacket()
    w.session, w.period_ns, w.watchdog_cycles, w.has_imu, w.torque_limit = 7, 1_000_000, 3, True, 50.0
    status, w2 = _core.decode_welcome(_core.encode(w))
    assert status == _core.DecodeStatus.OK
    assert (w2.session, w2.period_ns, w2.watchdog_cycles, w2.has_imu, w2.torque_limit) == (7, 1_000_000, 3, True, 50.0)
    b = _core.ByePacket()
    b.session, b.seq = 9, 12345
    status, b2 = _core.decode_bye(_core.encode(b))
    assert status == _core.DecodeStatus.OK and (b2.session, b2.seq) == (9, 12345)


def test_a_client_written_from_the_docs_agrees_with_the_codec():
    """docs/protocol.md's struct-based client decodes the codec's measurements and encodes the
    same command bytes as the codec: the tables are the layout."""
    ns = doc_client()
    rng = np.random.default_rng(3)
    for _ in range(50):
        p = measurement(rng)
        d = ns["decode_measurement"](_core.encode(p))
        assert d["seq"] == p.m.seq and d["ack"] == p.ack and d["session"] == p.session
        assert d["t"] == p.m.t and d["send_ns"] == p.send_ns
        assert d["flags"] == 1 | (2 if p.braking else 0)
        np.testing.assert_array_equal(d["qa"], p.m.qa)
        np.testing.assert_array_equal(d["qp"], p.m.qp)
        np.testing.assert_array_equal(d["tau"], p.m.tau)
        np.testing.assert_array_equal(d["imu_acc"], p.m.imu.acc)
        np.testing.assert_array_equal(d["imu_gyro"], p.m.imu.gyro)
        assert (d["imu_t"], d["imu_seq"], d["missed_commands"], d["commands_ok"]) == (
            p.m.imu.t,
            p.m.imu.seq,
            p.missed_commands,
            p.commands_ok,
        )
        c = command(rng)
        ours = ns["encode_command"](c.session, c.seq, c.ack, c.tau, int(c.mode), int(c.fault), c.reset)
        assert ours == _core.encode(c)


def reseal(data: bytes) -> bytes:
    """``data`` with its CRC recomputed (a well-formed packet with whatever the bytes say)."""
    return data[:-4] + struct.pack("<I", zlib.crc32(data[:-4]))


def test_bad_packets_are_rejected_with_their_reason():
    rng = np.random.default_rng(4)
    data = _core.encode(measurement(rng))
    dec = _core.decode_measurement
    S = _core.DecodeStatus
    assert dec(data)[0] == S.OK
    # another protocol version, correctly sealed: rejected for its version
    assert dec(reseal(data[:4] + struct.pack("<H", 2) + data[6:]))[0] == S.VERSION
    assert dec(reseal(struct.pack("<I", 0x12345678) + data[4:]))[0] == S.MAGIC
    assert dec(reseal(data[:6] + bytes([9]) + data[7:]))[0] == S.KIND  # unknown kind
    assert dec(_core.encode(command(rng)))[0] == S.KIND  # a command is not a measurement
    assert dec(reseal(data[:12] + struct.pack("<I", 64) + data[16:]))[0] == S.SIZE  # size field lies
    assert dec(data[:-1])[0] == S.CHECKSUM  # truncated: the last 4 bytes are not its CRC
    assert dec(data[:20])[0] == S.SIZE  # shorter than a header and a CRC
    assert dec(data + b"\0")[0] == S.SIZE  # longer than any packet
    assert _core.decode_command(_core.encode(command(rng)) + b"\0")[0] == S.CHECKSUM
    # one flipped bit anywhere (the CRC included) is caught by the checksum
    for i in range(len(data)):
        for bit in (0, 7):
            b = bytearray(data)
            b[i] ^= 1 << bit
            assert dec(bytes(b))[0] == S.CHECKSUM, (i, bit)
    # a command's fields out of range
    c = _core.encode(command(rng))
    assert _core.decode_command(reseal(c[:56] + bytes([6]) + c[57:]))[0] == S.RANGE  # mode 6
    assert _core.decode_command(reseal(c[:57] + bytes([19]) + c[58:]))[0] == S.RANGE  # fault 19
    nan_tau = c[:32] + struct.pack("<d", float("nan")) + c[40:]
    assert _core.decode_command(reseal(nan_tau))[0] == S.RANGE
    status, kind = _core.check_packet(c)
    assert status == S.OK and kind == _core.PacketKind.COMMAND


@pytest.mark.parametrize(
    ("arrivals", "verdicts", "lost"),
    [
        ([1, 2, 3, 4], "NNNN", 0),
        ([1, 2, 2, 3], "NNDN", 0),  # duplicated
        ([1, 3, 2, 4], "NNRN", 0),  # reordered: 2 was counted lost at 3, and taken back
        ([1, 4, 5], "NNN", 2),  # 2 and 3 lost
        ([1, 3, 2, 2, 4], "NNRDN", 0),  # the late one again is a duplicate
        ([5, 1], "NR", 0),  # older than the first seen: reordered (nothing counted lost before it)
        ([1, 100, 30], "NNR", 98),  # outside the 64-number window: reordered, and it stays counted lost
    ],
)
def test_sequence_numbers(arrivals, verdicts, lost):
    t = _core.SequenceTracker()
    names = {"N": _core.SequenceVerdict.NEW, "D": _core.SequenceVerdict.DUPLICATE, "R": _core.SequenceVerdict.REORDERED}
    total = 0
    for seq, v in zip(arrivals, verdicts):
        verdict, delta = t.classify(seq)
        assert verdict == names[v], (seq, verdict)
        total += delta
    assert total == lost
    assert t.newest == max(arrivals)
