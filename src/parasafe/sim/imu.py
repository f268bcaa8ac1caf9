"""A consumer MEMS IMU on the platform: MuJoCo's accelerometer and gyro, plus noise, bias, rate and latency.

The twin carries an accelerometer and a gyroscope on the platform site ``imu`` (sim.builder).
MuJoCo gives their ideal readings; this module turns them into what the part would put on the bus:

- white noise of the part's noise density over its bandwidth, drawn from a seeded generator;
- a constant offset per axis (zero-g offset, zero-rate offset), drawn once per seed;
- a new sample every ``1 / odr_hz`` (a divisor of the 1 kHz bus: the part is read once per bus
  cycle, as an EtherCAT slave is), held in between (the sample counter stays);
- a latency of ``latency_cycles`` bus cycles between the sample instant and the controller.

Defaults are the typical values of the Bosch BMI088 data sheet (BST-BMI088-DS001, rev. 1.9, held
in control.settings): accelerometer output noise density 160 ug/sqrt(Hz) (x, y; 190 on z)
at +-3 g, zero-g offset +-20 mg; gyroscope rate noise density 0.014 deg/s/sqrt(Hz), zero-rate
offset +-1 deg/s. Their
16-bit resolution (0.09 mg, 0.004 deg/s at the smallest ranges) is far below the noise and is left
out. Assumptions of ours: the noise bandwidth is ODR / 2 (the most a sample can carry, a
conservative choice), the offsets are drawn uniformly within the data sheet's typical value and do
not drift within a run, and the latency is one bus cycle (the authors' bench reads its IMU as an
EtherCAT slave, ``imu_etherlab_config.m`` in their repository).

MuJoCo computes a step's sensors before it integrates, so the reading after a control cycle
belongs to the start of its last physics substep, ``t - TIMESTEP``; the sample's time stamp says so.
"""

from __future__ import annotations

from collections import deque

import numpy as np

from ..control.io import ImuSample
from ..control.settings import sample_sigma
from ..errors import InputError
from .settings import ImuSettings

__all__ = ["Imu", "ImuSettings"]  # ImuSettings: declared in sim.settings


class Imu:
    """Turns the twin's ideal accelerometer and gyro readings into the bus samples of the part."""

    def __init__(self, settings: ImuSettings, control_dt: float, seed: int = 0, noise_scale: float = 1.0):
        """``seed`` and ``noise_scale``: the twin's sensor seed and noise scale, combined with the
        IMU's own (one scenario seed and noise scale drive every sensor)."""
        s = settings
        period = 1.0 / s.odr_hz
        n = period / control_dt
        if abs(n - round(n)) > 1e-9 or round(n) < 1:
            raise InputError(
                f"ImuSettings.odr_hz must divide the bus rate {1 / control_dt:g} Hz (a sample every n cycles), "
                f"got {s.odr_hz!r}"
            )
        self.settings = s
        self.every = int(round(n))
        # its own stream: the encoder and torque noise stay what they were without an IMU
        rng = np.random.default_rng([seed, s.seed, 0x1A0])
        self.rng = rng
        scale = s.noise_scale * noise_scale
        self.sigma_acc = sample_sigma(s.accel_noise_density, s.odr_hz) * scale
        self.sigma_gyro = sample_sigma(s.gyro_noise_density, s.odr_hz) * scale
        self.acc_offset = rng.uniform(-1.0, 1.0, 3) * s.accel_offset * scale
        self.gyro_offset = rng.uniform(-1.0, 1.0, 3) * s.gyro_offset * scale
        # the noise of NOISE_BLOCK samples drawn at once (one standard normal per noisy axis, the
        # accelerometer's first): the same stream, and the same values, as drawn sample by sample
        self._scale = np.array(
            [self.sigma_acc] * 3 * (self.sigma_acc > 0) + [self.sigma_gyro] * 3 * (self.sigma_gyro > 0)
        )
        self._noise = np.zeros((0, len(self._scale)))
        self._offset = np.concatenate((self.acc_offset, self.gyro_offset))
        # where a draw lands in the joined (6,) reading: the noisy axes, the accelerometer's first
        self._noisy = slice(0 if self.sigma_acc > 0 else 3, 6 if self.sigma_gyro > 0 else 3)
        self._k = 0
        self._cycle = 0
        self._seq = 0
        self._held: ImuSample | None = None
        self._queue: deque[ImuSample] = deque()

    NOISE_BLOCK = 1024  # samples of noise drawn at once

    def _next_noise(self) -> np.ndarray:
        if self._k >= len(self._noise):
            self._noise = self.rng.standard_normal((self.NOISE_BLOCK, len(self._scale))) * self._scale
            self._k = 0
        self._k += 1
        return self._noise[self._k - 1]

    def read(self, t_sample: float, acc: np.ndarray, gyro: np.ndarray) -> ImuSample:
        """One bus cycle: the ideal readings ``acc`` (m/s^2) and ``gyro`` (rad/s) in the sensor
        frame at ``t_sample`` -> the sample the controller receives this cycle."""
        return self.read_joined(t_sample, np.concatenate((acc, gyro), dtype=float))

    def read_joined(self, t_sample: float, ideal: np.ndarray) -> ImuSample:
        """``read`` with both ideal readings in one float array ``ideal`` (6,), acc then gyro."""
        if self._cycle % self.every == 0 or self._held is None:
            self._seq += 1
            noisy = ideal + self._offset
            if self._scale.size:
                noisy[self._noisy] += self._next_noise()
            self._held = ImuSample(float(t_sample), self._seq, noisy[:3], noisy[3:])
        self._cycle += 1
        self._queue.append(self._held)
        if len(self._queue) > self.settings.latency_cycles + 1:
            self._queue.popleft()
        return self._queue[0]
