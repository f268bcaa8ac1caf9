"""The bridge's fault injection (parasafe.bridge.faults): the --fault specs, and what each fault
does to a packet stream (the receivers' handling of it is tests/test_bridge_link.py's)."""

from __future__ import annotations

import numpy as np
import pytest

from parasafe import _core
from parasafe.bridge.faults import Injector, PacketFaults, parse_faults
from parasafe.errors import InputError


def stream(faults: PacketFaults, n: int = 2000, seed: int = 0) -> tuple[list[list[bytes]], Injector]:
    """What arrives in each of n cycles when packet k (its index as 4 bytes) is sent in cycle k."""
    inj = Injector(faults, seed)
    arrived = []
    for k in range(n):
        inj.push(k, k.to_bytes(4, "little"))
        arrived.append(inj.due(k))
    return arrived, inj


def flat(arrived: list[list[bytes]]) -> list[int]:
    return [int.from_bytes(p, "little") for cycle in arrived for p in cycle]


def test_specs():
    f = parse_faults(["loss=10%", "delay:commands=2", "corrupt:measurements=0.01", "kill-twin=1.5"], seed=4)
    assert f.measurements.loss == f.commands.loss == 0.1
    assert (f.commands.delay, f.measurements.delay) == (2, 0)
    assert (f.measurements.corrupt, f.commands.corrupt) == (0.01, 0.0)
    assert f.kill_twin_s == 1.5 and f.kill_controller_s is None and f.seed == 4
    assert parse_faults([]).measurements == PacketFaults()
    bad = {
        "loss": "expected KIND=VALUE",
        "loss=": "expected KIND=VALUE",
        "loss=lots": "not a probability",
        "loss=150%": "within 0..1",
        "jitter=1": "unknown fault 'jitter'",
        "loss:sideways=0.1": "direction must be measurements or commands",
        "delay=1.5": "whole number of cycles",
        "delay=-1": ">= 0 cycles",
        "kill-twin=soon": "not a time in s",
        "kill-twin:commands=1": "has no direction",
    }
    for spec, problem in bad.items():
        with pytest.raises(InputError, match=problem) as e:
            parse_faults([spec])
        assert str(e.value).startswith(f"--fault {spec}:")


def test_no_fault_passes_everything_on_time():
    arrived, inj = stream(PacketFaults(), 100)
    assert all(cycle == [k.to_bytes(4, "little")] for k, cycle in enumerate(arrived))
    assert inj.counts["sent"] == 100 and inj.counts["dropped"] == 0


def test_loss_drops_the_given_fraction():
    arrived, inj = stream(PacketFaults(loss=0.1), 5000)
    got = flat(arrived)
    assert len(got) + inj.counts["dropped"] == 5000
    assert 400 <= inj.counts["dropped"] <= 600  # binomial(5000, 0.1): 500 +- 4.7 sigma
    assert got == sorted(got)  # nothing else changes


def test_delay_shifts_every_packet():
    arrived, _ = stream(PacketFaults(delay=3), 50)
    for k in range(50):
        assert arrived[k] == ([] if k < 3 else [(k - 3).to_bytes(4, "little")])


def test_duplicates_arrive_twice_in_the_same_cycle():
    arrived, inj = stream(PacketFaults(duplicate=0.2), 1000)
    doubled = [cycle for cycle in arrived if len(cycle) == 2]
    assert len(doubled) == inj.counts["duplicated"] and 120 <= len(doubled) <= 280
    assert all(a == b for a, b in doubled)


def test_reorder_swaps_a_packet_with_the_next():
    arrived, inj = stream(PacketFaults(reorder=0.1), 1000)
    got = flat(arrived)
    swaps = [i for i in range(len(got) - 1) if got[i] > got[i + 1]]
    assert len(swaps) == inj.counts["reordered"] >= 50
    for i in swaps:
        assert got[i] == got[i + 1] + 1  # the held one comes right after its successor
    assert sorted(got) == list(range(len(got)))  # nothing lost (the last one may still be held)


def test_corruption_flips_one_bit_and_the_codec_catches_every_one():
    inj = Injector(PacketFaults(corrupt=0.5), 3)
    p = _core.CommandPacket()
    p.session, p.tau = 77, np.array([1.0, 2.0, 3.0])
    sent = []
    for k in range(400):
        p.seq, p.ack = k + 1, k
        sent.append(_core.encode(p))
        inj.push(k, sent[-1])
    arrived = inj.due(400)
    assert len(arrived) == 400 and 150 <= inj.counts["corrupted"] <= 250
    flipped = 0
    for a, b in zip(arrived, sent):
        diff = sum(bin(x ^ y).count("1") for x, y in zip(a, b))
        assert diff in (0, 1)
        if diff:
            flipped += 1
            assert _core.decode_command(a)[0] == _core.DecodeStatus.CHECKSUM
        else:
            assert _core.decode_command(a)[0] == _core.DecodeStatus.OK
    assert flipped == inj.counts["corrupted"]


def test_the_same_seed_gives_the_same_faults():
    f = PacketFaults(loss=0.1, duplicate=0.05, reorder=0.05, corrupt=0.05)
    assert flat(stream(f, 500, seed=9)[0]) == flat(stream(f, 500, seed=9)[0])
    assert flat(stream(f, 500, seed=9)[0]) != flat(stream(f, 500, seed=10)[0])
