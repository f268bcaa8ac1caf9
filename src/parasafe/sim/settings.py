"""Every parameter of the twin, declared once: how the simulated robot differs from the controller's model.

``TwinSettings`` is a scenario's ``[twin]`` table, its fields the keys and sub-tables (``config.param``,
``config.table``, ``config.fixed``, as ``control.settings``): the sensors, the platform IMU, the
parameter perturbation and the bus. SI units. The seeds are the scenario's (``experiments.build``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import fixed, param, table
from ..control.settings import (
    BMI088_ACCEL_NOISE_DENSITY,
    BMI088_ACCEL_OFFSET,
    BMI088_GYRO_NOISE_DENSITY,
    BMI088_GYRO_OFFSET,
    IMU_MOUNT_DEFAULT,
    IMU_ODR_DEFAULT,
    ImuMount,
)
from ..errors import InputError
from ..model.params import RobotParams
from ..model.validation import as_number

SEED = "the scenario's seed"


@dataclass(frozen=True)
class SensorSettings:
    """Seeded sensor imperfections of the bench's encoders and torque read-back. The defaults are
    assumptions, not bench data sheets."""

    active_counts: int = param(
        2**20, "active encoder counts per revolution (6 urad: absolute encoders of direct drives)", low=1
    )
    passive_counts: int = param(
        2**14, "passive encoder counts per revolution (0.022 deg; they only seed the forward kinematics)", low=1
    )
    torque_noise: float = param(
        0.05,
        "torque read-back noise, 1 sigma (0.1 % of the 50 Nm peak: current measurement noise)",
        unit="Nm",
        low=0.0,
        high=10.0,
    )
    noise_scale: float = param(
        1.0,
        "multiplies every noise source, the encoders' quantisation too (0: ideal sensors; robustness: x3, x10)",
        low=0.0,
        high=100.0,
    )
    seed: int = fixed(0, SEED)

    def __post_init__(self) -> None:
        for name in ("active_counts", "passive_counts"):
            as_number(getattr(self, name), f"SensorSettings.{name}", low=1, integer=True)
        for name in ("torque_noise", "noise_scale"):
            as_number(getattr(self, name), f"SensorSettings.{name}", low=0)
        as_number(self.seed, "SensorSettings.seed", low=0, integer=True)


@dataclass(frozen=True)
class ImuSettings:
    """The platform IMU of the twin (sim.imu): a Bosch BMI088's typical data-sheet values. Its noise
    is also scaled and seeded by the sensors' (one scenario seed and noise scale drive every sensor)."""

    mount: ImuMount = table(
        IMU_MOUNT_DEFAULT, "where it sits on the platform (the estimator's FusionSettings.mount must say the same)"
    )
    accel_noise_density: float = param(
        BMI088_ACCEL_NOISE_DENSITY, "accelerometer noise density", unit="m/s^2/sqrt(Hz)", low=0.0, high=1.0
    )
    accel_offset: float = param(
        BMI088_ACCEL_OFFSET,
        "accelerometer offsets, drawn uniformly in +-this per axis",
        unit="m/s^2",
        low=0.0,
        high=10.0,
    )
    gyro_noise_density: float = param(
        BMI088_GYRO_NOISE_DENSITY, "gyro noise density", unit="rad/s/sqrt(Hz)", low=0.0, high=1.0
    )
    gyro_offset: float = param(
        BMI088_GYRO_OFFSET, "gyro offsets, drawn uniformly in +-this", unit="rad/s", low=0.0, high=1.0
    )
    odr_hz: float = param(
        IMU_ODR_DEFAULT, "output data rate seen on the bus (1 kHz / n)", unit="Hz", positive=True, high=1000.0
    )
    latency_cycles: int = param(1, "bus cycles from the sample instant to the controller", low=0, high=100)
    noise_scale: float = param(1.0, "multiplies its noise and offsets (on top of the sensors')", low=0.0, high=100.0)
    seed: int = fixed(0, "its own stream, next to the scenario's seed")

    def __post_init__(self) -> None:
        for name in ("accel_noise_density", "accel_offset", "gyro_noise_density", "gyro_offset", "noise_scale"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v >= 0):
                raise InputError(f"ImuSettings.{name} must be finite and >= 0, got {v!r}")
        if not (np.isfinite(self.odr_hz) and self.odr_hz > 0):
            raise InputError(f"ImuSettings.odr_hz must be > 0, got {self.odr_hz!r}")
        if isinstance(self.latency_cycles, bool) or not isinstance(self.latency_cycles, int) or self.latency_cycles < 0:
            raise InputError(f"ImuSettings.latency_cycles must be an integer >= 0, got {self.latency_cycles!r}")


@dataclass(frozen=True)
class ParameterPerturbation:
    """The twin's ("true") parameters against the robot file the controller keeps: relative
    perturbations drawn uniformly in [-e, +e] per body and per chain, then systematic scalings.

    The defaults (5 % masses and inertias, 20 % friction) are what a careful identification leaves
    on a bench like this one. Seeded and reproducible."""

    mass: float = param(0.05, "masses: relative, uniform +-", low=0.0, high=0.9)
    inertia: float = param(0.05, "inertias: relative, uniform +-", low=0.0, high=0.9)
    friction: float = param(0.20, "friction coefficients: relative, uniform +-", low=0.0, high=0.9)
    geometry: bool = param(
        False, "the twin uses the per-chain (calibrated) geometry, the controller the symmetric nominal one"
    )
    # one robot over runs of different seeds (noise, lost frames): a calibration's logs come from one
    seed: int | None = param(None, "the model error's draw (default: the scenario's seed; 0 outside a scenario)", low=0)
    mass_scale: float = param(
        1.0,
        "systematic: every mass of the twin (links, platform) = the model's x this, after the random part "
        "(1.2 = 20 % heavier)",
        positive=True,
        high=10.0,
    )
    inertia_scale: float = param(
        1.0, "systematic: every inertia = the model's x this, after the random part", positive=True, high=10.0
    )
    friction_scale: float = param(
        1.0,
        "systematic: every friction coefficient (viscous, Coulomb, active, passive) = the model's x this",
        positive=True,
        high=10.0,
    )

    def __post_init__(self) -> None:
        for name in ("mass", "inertia", "friction"):
            as_number(getattr(self, name), f"ParameterPerturbation.{name}", low=0, high=1, high_open=True)
        for name in ("mass_scale", "inertia_scale", "friction_scale"):
            as_number(getattr(self, name), f"ParameterPerturbation.{name}", low=0, low_open=True)
        if self.seed is not None:
            as_number(self.seed, "ParameterPerturbation.seed", low=0, integer=True)
        if not isinstance(self.geometry, (bool, np.bool_)):
            raise InputError(f"ParameterPerturbation.geometry = {self.geometry!r}: must be True or False")

    @staticmethod
    def none() -> ParameterPerturbation:
        return ParameterPerturbation(mass=0.0, inertia=0.0, friction=0.0, geometry=False)

    def apply(self, p: RobotParams) -> tuple[RobotParams, RobotParams]:
        """(true parameters for the twin, nominal parameters for the controller)."""
        rng = np.random.default_rng(0 if self.seed is None else self.seed)
        u = lambda e, shape: 1.0 + rng.uniform(-e, e, shape)  # noqa: E731
        # the random draws come first and in a fixed order, so a scale changes no draw
        ks_m, ks_i, ks_f = float(self.mass_scale), float(self.inertia_scale), float(self.friction_scale)
        true = p.with_changes(
            m1=p.m1 * u(self.mass, 3) * ks_m,
            m2=p.m2 * u(self.mass, 3) * ks_m,
            m_platform=float(p.m_platform * u(self.mass, 1)[0]) * ks_m,
            i1=p.i1 * u(self.inertia, 3) * ks_i,
            i2=p.i2 * u(self.inertia, 3) * ks_i,
            i_platform=float(p.i_platform * u(self.inertia, 1)[0]) * ks_i,
            active_viscous=p.active_viscous * u(self.friction, 3) * ks_f,
            active_coulomb=p.active_coulomb * u(self.friction, 3) * ks_f,
            passive_viscous=p.passive_viscous * u(self.friction, 3) * ks_f,
            passive_coulomb=p.passive_coulomb * u(self.friction, 3) * ks_f,
        )
        nominal = p.nominal() if self.geometry else p
        return true, nominal


@dataclass(frozen=True)
class Channel:
    """The bus between sensors and controller: delay in cycles and the chance a sample is lost."""

    delay_cycles: int = param(0, "measurement delay in control cycles", low=0, high=100)
    drop_rate: float = param(0.0, "probability a measurement is lost (the controller sees it stale)", low=0.0, high=0.5)
    seed: int = fixed(0, SEED)


@dataclass(frozen=True)
class TwinSettings:
    """How the twin differs from the controller's model: drives, sensors, parameters, bus."""

    torque_scale: float = param(
        1.0, "actual / commanded motor torque (a torque-constant error)", positive=True, high=2.0
    )
    sensors: SensorSettings = table(SensorSettings(), "the encoders and the torque read-back")
    imu: ImuSettings = table(ImuSettings(), "the platform IMU")
    perturbation: ParameterPerturbation = table(
        ParameterPerturbation(), "the twin's parameters against the robot file the controller keeps"
    )
    bus: Channel = table(Channel(), "the bus between the sensors and the controller")
