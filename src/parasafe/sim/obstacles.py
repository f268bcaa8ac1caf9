"""Obstacles of the twin: a compliant cylinder to collide with, or an object clamped in a chain's elbow.

Both are cylinders (vertical capsules) held at an anchor by a planar spring:
- a collision obstacle's spring is the compliance of the body part it stands
  for (DESIGN.md: 10 N/mm calibrated to the paper, 75 N/mm for a hand);
- a clamping object stands for a hand held in the gap by the person's arm: the
  spring is the compliance of that arm-and-hand suspension. When the elbow
  closes, the object is squeezed between link 1 and link 2 and pushed out of
  the closing wedge against the spring, so the squeeze force grows as the
  elbow closes.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .builder import ObstacleBody

KINDS = ("collision", "clamping")


@dataclass(frozen=True)
class Obstacle:
    kind: str                       # "collision" | "clamping"
    position: tuple[float, float]   # m, anchor (rest position of the centre)
    radius: float = 0.02            # m
    stiffness: float = 10.0         # N/mm, spring to the anchor
    chain: int | None = None        # clamping: the chain whose elbow closes on it
    mass: float = 0.02              # kg: a light contact plate in front of the spring; heavier plates
                                    # add an impact spike m v / (contact time) before the spring phase
    friction: float = 0.0           # robot-object contact friction coefficient

    def __post_init__(self):
        if self.kind not in KINDS:
            raise ValueError(f"Obstacle.kind must be one of {KINDS}, got {self.kind!r}")
        pos = np.asarray(self.position, float)
        if pos.shape != (2,) or not np.all(np.isfinite(pos)):
            raise ValueError(f"Obstacle.position must be 2 finite numbers, got {self.position!r}")
        for name in ("radius", "stiffness", "mass"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"Obstacle.{name} must be > 0, got {v!r}")
        if self.kind == "clamping" and self.chain not in (1, 2, 3):
            raise ValueError(f"Obstacle.chain must be 1, 2 or 3 for a clamping object, got {self.chain!r}")

    def body(self, index: int) -> ObstacleBody:
        return ObstacleBody(name=f"obstacle{index}", position=(float(self.position[0]), float(self.position[1])),
                            radius=self.radius, stiffness=self.stiffness * 1e3, mass=self.mass,
                            friction=self.friction)
