"""Obstacles of the twin: an ISO/TS 15066 body region, mounted as a measuring device or held by a person.

Every obstacle is the same mechanism (SI units throughout: m, kg, N/m):

    contact pad(s) --[region spring k]-- core --[mount]-- anchor (ground)

- The pads are what the robot touches: one at the centre for a collision obstacle, two for an
  object clamped in a chain's elbow (one facing link 1, one facing link 2; the squeeze is the
  smaller of the two link forces). Each pad sits on a planar spring of the body region's
  spring constant k to the core: per contact the robot meets the region's spring, as in the
  transient-contact model of ISO/TS 15066 Annex A.3.2 (``contact.iso_ts_15066``).
- ``mount = "fixed"``: the core is ground. A measuring device, the paper's force-sensor
  fixture: the region's spring against ground. The paper's figures are reproduced with it.
- ``mount = "held"`` (the default: a person): the core is the region's effective mass m_H
  (ISO/TS 15066 Table A.3), held at the anchor by the person's arm, a planar spring of
  ``hold_stiffness`` (default ``ARM_STIFFNESS_N_PER_M``, see below) with damping ratio
  ``hold_damping_ratio``.

The defaults come from the region (``contact.iso_ts_15066.body_region``); explicit values
override them. Today's soft hand (10 N/mm pads on a 10 N/mm arm, 0.3 kg) is
``Obstacle("clamping", ..., mount="held", stiffness=1e4, mass=0.3, hold_stiffness=1e4)``
(``SOFT_HAND``); the paper-calibrated collision obstacle (docs/design.md: 10 N/mm against ground)
is ``Obstacle("collision", ..., mount="fixed", stiffness=1e4)`` (``PAPER_FIXTURE``).

A compressible clamped object is needed: a rigid object pinned between two hard links would
stop the robot's momentum with the contact solver's stiffness alone (~570 N spikes measured at
0.4 m/s before the hand had its compliance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any, TypeVar

import numpy as np

from ..contact.iso_ts_15066 import body_region
from ..errors import InputError
from .builder import ObstacleBody

KINDS = ("collision", "clamping")
MOUNTS = ("fixed", "held")

# The person's arm holding the body region (mount "held"): its end-point stiffness in the plane.
# An assumption, stated plainly: 1 N/mm, the order of the planar hand end-point stiffness measured
# in postural tasks (Mussa-Ivaldi, Hogan & Bizzi 1985, J. Neurosci. 5(10):2732-2743: some hundred
# N/m with relaxed muscles; raised to about a kN/m and more by co-contraction, e.g. Burdet et al.
# 2001, Nature 414:446-449). It is not a measured value for a hand held in a robot's elbow; a
# scenario sets its own. The arm's damping ratio of 1 is likewise an assumption: a well-damped arm
# (a light, undamped hand would snap back into the wedge at metres per second once released).
ARM_STIFFNESS_N_PER_M = 1000.0
ARM_DAMPING_RATIO = 1.0

# The contact pads, per kind (kg, damping ratio of the pad on its spring). A collision pad is a
# light contact plate, small against the robot's ~3.9 kg so that the fixed mount's impact is the
# spring-mass one of docs/design.md (a heavy plate adds an impact spike m v / contact time before the
# spring phase); a clamping pad is the skin surface facing one link.
PAD_DEFAULTS = {"collision": (0.02, 0.3), "clamping": (0.01, 0.5)}
# A pad in lasting contact on both sides (a clamped object, a held region) must be a mode the physics
# resolves: at most PAD_MODE_MAX_HZ (a tenth of the 2 kHz physics rate, ten steps a period), so its
# default mass is at least k / (2 pi f)^2 (0.047 kg for a hand's 75 N/mm); a lighter pad rattles
# between link and core at rest (docs/clamping.md, "The clamped object"). The fixed collision plate
# keeps its 0.02 kg: its impacts match the closed-form spring-mass model (tests/test_twin.py).
PAD_MODE_MAX_HZ = 200.0
PAD_RADIUS_FRACTION = 0.5  # clamping: pad radius / object radius

T = TypeVar("T")


def _resolved(value: T | None) -> T:
    """A field that ``Obstacle.__post_init__`` has filled in or validated (None only before it ran)."""
    assert value is not None, "Obstacle field read before __post_init__ resolved it"
    return value


@dataclass(frozen=True)
class Obstacle:
    """One obstacle, SI units. ``None`` fields take their default from ``region`` and ``mount``
    when the obstacle is created (read the resolved values from the instance)."""

    kind: str  # "collision" | "clamping"
    position: tuple[float, float]  # m, anchor: rest position of the centre
    radius: float = 0.02  # m
    region: str = "hand_fingers"  # ISO/TS 15066 body region (contact.iso_ts_15066.REGIONS)
    mount: str = "held"  # "fixed" (measuring device on ground) | "held" (the person's arm)
    stiffness: float | None = None  # N/m, each pad's spring to the core (default: the region's)
    mass: float | None = None  # kg, held: the core's moving mass (default: the region's effective mass)
    hold_stiffness: float | None = None  # N/m, held: the arm's spring from the core to the anchor
    hold_damping_ratio: float | None = None  # held: of the core on the arm's spring
    pad_mass: float | None = None  # kg, per pad (default per kind: PAD_DEFAULTS)
    pad_damping_ratio: float | None = None  # of a pad on its spring (default per kind)
    chain: int | None = None  # clamping: the chain whose elbow closes on it
    pad_directions: tuple | None = None  # clamping: unit vectors from the centre towards link 1 and link 2
    friction: float = 0.0  # robot-object contact friction coefficient

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            raise InputError(f"Obstacle.kind must be one of {KINDS}, got {self.kind!r}")
        if self.mount not in MOUNTS:
            raise InputError(f"Obstacle.mount must be one of {MOUNTS}, got {self.mount!r}")
        pos = np.asarray(self.position, float)
        if pos.shape != (2,) or not np.all(np.isfinite(pos)):
            raise InputError(f"Obstacle.position must be 2 finite numbers (m), got {self.position!r}")
        region = body_region(self.region)
        pad_mass, pad_zeta = PAD_DEFAULTS[self.kind]
        if self.kind == "clamping" or self.mount == "held":
            k = region.spring_N_per_m if self.stiffness is None else self.stiffness
            if _real(k) and k > 0:
                pad_mass = max(pad_mass, k / (2 * math.pi * PAD_MODE_MAX_HZ) ** 2)
        defaults = {
            "stiffness": region.spring_N_per_m,
            "pad_mass": pad_mass,
            "pad_damping_ratio": pad_zeta,
        }
        if self.mount == "held":
            defaults.update(
                mass=region.effective_mass_kg,
                hold_stiffness=ARM_STIFFNESS_N_PER_M,
                hold_damping_ratio=ARM_DAMPING_RATIO,
            )
        else:
            for name in ("mass", "hold_stiffness", "hold_damping_ratio"):
                if getattr(self, name) is not None:
                    raise InputError(
                        f"Obstacle.{name} is for mount 'held' (a core held by the arm); a 'fixed' obstacle's core "
                        f"is ground, got {name} = {getattr(self, name)!r}"
                    )
        for name, value in defaults.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, float(value))
        for name in ("radius", "stiffness", "pad_mass") + (("mass", "hold_stiffness") if self.held else ()):
            v = getattr(self, name)
            if not (_real(v) and v > 0):
                raise InputError(f"Obstacle.{name} must be a finite number > 0, got {v!r}")
        for name in ("pad_damping_ratio", "friction") + (("hold_damping_ratio",) if self.held else ()):
            v = getattr(self, name)
            if not (_real(v) and v >= 0):
                raise InputError(f"Obstacle.{name} must be a finite number >= 0, got {v!r}")
        if self.kind == "clamping":
            if self.chain not in (1, 2, 3):
                raise InputError(f"Obstacle.chain must be 1, 2 or 3 for a clamping object, got {self.chain!r}")
            d = np.asarray(self.pad_directions, float) if self.pad_directions is not None else None
            if d is None or d.shape != (2, 2) or not np.allclose(np.linalg.norm(d, axis=1), 1.0):
                raise InputError(
                    "Obstacle.pad_directions must be two unit vectors for a clamping object, "
                    f"got {self.pad_directions!r}"
                )

    @property
    def held(self) -> bool:
        return self.mount == "held"

    @property
    def n_pads(self) -> int:
        return 2 if self.kind == "clamping" else 1

    @property
    def contact_mass(self) -> float:
        """kg, what the robot's impact meets behind the region's spring: the held core's mass, or
        infinite for a fixed mount (for ``contact.impact`` / ``iso_ts_15066.reduced_mass``)."""
        return float(_resolved(self.mass)) if self.held else math.inf

    def moved(self, position) -> Obstacle:
        """The same obstacle at another anchor."""
        return replace(self, position=(float(position[0]), float(position[1])))

    def body(self, index: int) -> ObstacleBody:
        """The builder's description of this obstacle, named ``obstacle{index}``."""
        if self.kind == "clamping":
            r_pad = PAD_RADIUS_FRACTION * self.radius
            pads = tuple((tuple(float(v) for v in d), r_pad) for d in _resolved(self.pad_directions))
        else:
            pads = (((0.0, 0.0), self.radius),)
        return ObstacleBody(
            name=f"obstacle{index}",
            position=(float(self.position[0]), float(self.position[1])),
            radius=self.radius,
            pads=pads,
            pad_stiffness=_resolved(self.stiffness),
            pad_mass=_resolved(self.pad_mass),
            pad_damping_ratio=_resolved(self.pad_damping_ratio),
            core_mass=self.mass if self.held else None,
            core_stiffness=_resolved(self.hold_stiffness) if self.held else 0.0,
            core_damping_ratio=_resolved(self.hold_damping_ratio) if self.held else 0.0,
            friction=self.friction,
        )


def _real(v) -> bool:
    return isinstance(v, (int, float, np.integer, np.floating)) and not isinstance(v, bool) and math.isfinite(v)


# Named models for comparison (keyword arguments of Obstacle).
SOFT_HAND = dict(mount="held", stiffness=1.0e4, mass=0.3, hold_stiffness=1.0e4, hold_damping_ratio=1.0)
PAPER_FIXTURE: dict[str, Any] = dict(
    mount="fixed", stiffness=1.0e4
)  # docs/design.md: 10 N/mm reproduces Fig. 8a's 50 N at 0.25 m/s
