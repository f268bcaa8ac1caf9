"""Faults injected on the bridge (``parasafe run --bridge --fault ...``): what a bad link and a dying
process do to the packets, applied by the twin server to the measurements it sends and to the
commands it receives, seeded.

A spec is ``KIND=VALUE``; ``KIND:DIRECTION=VALUE`` restricts a packet fault to ``measurements`` or
``commands`` (default: both):

- ``loss=10%``: each packet is dropped with this probability (a fraction or a percentage);
- ``delay=2``: every packet arrives this many cycles late;
- ``duplicate=1%``: a packet arrives twice;
- ``reorder=1%``: a packet is held back and arrives after the next one;
- ``corrupt=1%``: one byte of the packet is flipped (the receiver's checksum must catch it);
- ``kill-controller=1.5``: the controller process is killed (SIGKILL) at 1.5 s of robot time;
- ``kill-twin=1.5``: the twin falls silent at 1.5 s (no more packets, no goodbye) and ends.
"""

from __future__ import annotations

import dataclasses
import random
from collections.abc import Iterable
from dataclasses import dataclass, field

from ..errors import InputError

PACKET_FAULTS = ("loss", "delay", "duplicate", "reorder", "corrupt")
DIRECTIONS = ("measurements", "commands")


@dataclass(frozen=True)
class PacketFaults:
    """What happens to the packets of one direction (probabilities per packet; delay in cycles)."""

    loss: float = 0.0
    delay: int = 0
    duplicate: float = 0.0
    reorder: float = 0.0
    corrupt: float = 0.0

    @property
    def any(self) -> bool:
        return bool(self.loss or self.delay or self.duplicate or self.reorder or self.corrupt)


@dataclass(frozen=True)
class BridgeFaults:
    measurements: PacketFaults = PacketFaults()
    commands: PacketFaults = PacketFaults()
    kill_controller_s: float | None = None
    kill_twin_s: float | None = None
    seed: int = 0
    specs: tuple[str, ...] = field(default=())  # as given, for the run's record

    def as_dict(self) -> dict:
        return dataclasses.asdict(self)


def _probability(spec: str, text: str) -> float:
    try:
        v = float(text[:-1]) / 100 if text.endswith("%") else float(text)
    except ValueError:
        raise InputError(f"--fault {spec}: {text!r} is not a probability (a fraction such as 0.1 or 10%)") from None
    if not 0.0 <= v <= 1.0:
        raise InputError(f"--fault {spec}: the probability must be within 0..1 (0..100 %), got {text}")
    return v


def _seconds(spec: str, text: str) -> float:
    try:
        v = float(text)
    except ValueError:
        raise InputError(f"--fault {spec}: {text!r} is not a time in s") from None
    if not v >= 0.0:
        raise InputError(f"--fault {spec}: the time must be >= 0 s, got {text}")
    return v


def parse_faults(specs: Iterable[str], seed: int = 0) -> BridgeFaults:
    """The faults of the ``--fault`` specs (module docstring); InputError naming the bad one."""
    specs = tuple(specs)
    per_dir: dict[str, dict[str, float | int]] = {d: {} for d in DIRECTIONS}
    kills: dict[str, float] = {}
    for spec in specs:
        key, sep, value = spec.partition("=")
        if not sep or not value:
            raise InputError(f"--fault {spec}: expected KIND=VALUE, e.g. loss=10%")
        kind, _, direction = key.strip().partition(":")
        if kind in ("kill-controller", "kill-twin"):
            if direction:
                raise InputError(f"--fault {spec}: {kind} has no direction")
            kills[kind] = _seconds(spec, value)
            continue
        if kind not in PACKET_FAULTS:
            known = ", ".join((*PACKET_FAULTS, "kill-controller", "kill-twin"))
            raise InputError(f"--fault {spec}: unknown fault {kind!r} (one of {known})")
        if direction and direction not in DIRECTIONS:
            raise InputError(f"--fault {spec}: direction must be measurements or commands, got {direction!r}")
        if kind == "delay":
            try:
                parsed: float | int = int(value)
            except ValueError:
                raise InputError(f"--fault {spec}: the delay is a whole number of cycles, got {value!r}") from None
            if parsed < 0:
                raise InputError(f"--fault {spec}: the delay must be >= 0 cycles, got {value}")
        else:
            parsed = _probability(spec, value)
        for d in (direction,) if direction else DIRECTIONS:
            per_dir[d][kind] = parsed
    return BridgeFaults(
        measurements=PacketFaults(**per_dir["measurements"]),  # type: ignore[arg-type]
        commands=PacketFaults(**per_dir["commands"]),  # type: ignore[arg-type]
        kill_controller_s=kills.get("kill-controller"),
        kill_twin_s=kills.get("kill-twin"),
        seed=seed,
        specs=specs,
    )


class Injector:
    """The faults of one direction applied to its packet stream. ``push(cycle, data)`` hands a
    packet to the link at a cycle; ``due(cycle)`` returns what arrives at that cycle, in order."""

    def __init__(self, faults: PacketFaults, seed: int):
        self.f = faults
        self.rng = random.Random(seed)
        self.pending: list[tuple[int, int, bytes]] = []  # (cycle it arrives, order, packet)
        self.held: tuple[int, bytes] | None = None  # held back by a reorder: (cycle held, packet)
        self.order = 0
        self.counts = {"sent": 0, "dropped": 0, "corrupted": 0, "duplicated": 0, "reordered": 0}

    def _schedule(self, cycle: int, data: bytes) -> None:
        self.pending.append((cycle + self.f.delay, self.order, data))
        self.order += 1

    def push(self, cycle: int, data: bytes) -> None:
        self.counts["sent"] += 1
        f, rng = self.f, self.rng
        if not f.any:
            self._schedule(cycle, data)
            return
        if rng.random() < f.loss:
            self.counts["dropped"] += 1
            return
        if rng.random() < f.corrupt:
            b = bytearray(data)
            b[rng.randrange(len(b))] ^= 1 << rng.randrange(8)
            data = bytes(b)
            self.counts["corrupted"] += 1
        copies = 2 if rng.random() < f.duplicate else 1
        self.counts["duplicated"] += copies - 1
        if self.held is None and rng.random() < f.reorder:
            self.held = (cycle, data)
            self.counts["reordered"] += 1
            copies -= 1
        for _ in range(copies):
            self._schedule(cycle, data)
        if self.held is not None and self.held[0] < cycle:  # the next packet went first
            self._schedule(cycle, self.held[1])
            self.held = None

    def due(self, cycle: int) -> list[bytes]:
        if not self.pending:
            return []
        if not self.f.delay:
            out = [d for _, _, d in self.pending]
            self.pending.clear()
            return out
        self.pending.sort()
        n = 0
        while n < len(self.pending) and self.pending[n][0] <= cycle:
            n += 1
        out = [d for _, _, d in self.pending[:n]]
        del self.pending[:n]
        return out
