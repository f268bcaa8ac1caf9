"""Model error: the twin runs with perturbed ("true") parameters while the
controller keeps the nominal robot file. Seeded and reproducible."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.params import RobotParams


@dataclass(frozen=True)
class ModelError:
    """Relative perturbations, drawn uniformly in [-e, +e] per body and per chain.

    Defaults (5 % masses and inertias, 20 % friction) are what a careful
    identification leaves on a bench like this one; ``geometry=True`` also makes
    the twin use the per-chain (calibrated) geometry while the controller uses
    the symmetric nominal geometry (mean lengths and radii).
    """

    mass: float = 0.05
    inertia: float = 0.05
    friction: float = 0.20
    geometry: bool = False
    seed: int = 0

    def __post_init__(self):
        for name in ("mass", "inertia", "friction"):
            v = getattr(self, name)
            if not (np.isfinite(v) and 0 <= v < 1):
                raise ValueError(f"ModelError.{name} must be in [0, 1), got {v!r}")

    @staticmethod
    def none() -> "ModelError":
        return ModelError(mass=0.0, inertia=0.0, friction=0.0, geometry=False)

    def apply(self, p: RobotParams) -> tuple[RobotParams, RobotParams]:
        """(true parameters for the twin, nominal parameters for the controller)."""
        rng = np.random.default_rng(self.seed)
        u = lambda e, shape: 1.0 + rng.uniform(-e, e, shape)  # noqa: E731
        true = p.with_changes(
            m1=p.m1 * u(self.mass, 3), m2=p.m2 * u(self.mass, 3),
            m_platform=float(p.m_platform * u(self.mass, 1)[0]),
            i1=p.i1 * u(self.inertia, 3), i2=p.i2 * u(self.inertia, 3),
            i_platform=float(p.i_platform * u(self.inertia, 1)[0]),
            active_viscous=p.active_viscous * u(self.friction, 3),
            active_coulomb=p.active_coulomb * u(self.friction, 3),
            passive_viscous=p.passive_viscous * u(self.friction, 3),
            passive_coulomb=p.passive_coulomb * u(self.friction, 3))
        nominal = p.nominal() if self.geometry else p
        return true, nominal
