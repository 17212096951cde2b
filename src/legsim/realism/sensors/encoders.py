"""Joint encoders: white noise, quantisation to the nearest LSB, sample and hold.

Each sample (every ``period_steps`` physics steps, period = 1 / rate_hz):

    q_meas = LSB · round((q + σ·n) / LSB),   LSB = 2π / 2^bits,   n ~ N(0, 1)

and the reading is held until the next sample. 14 bit per turn (seed 000 §5.5): LSB = 3.83e-4 rad
= 0.022°; for angles spread over many LSB the quantisation error is uniform on [−LSB/2, LSB/2]
(variance LSB²/12) and independent of the noise, so the total error variance is LSB²/12 + σ².
Disabled: the true angles, every physics step.
"""

import math

import numpy as np
from numba import njit

from legsim.core.config.sensors import EncoderConfig, period_steps
from legsim.realism.sensors.noise import NormalBlock


def lsb_rad(resolution_bits: int) -> float:
    """Quantisation step [rad] of an encoder with ``resolution_bits`` bits per turn."""
    return 2.0 * math.pi / 2**resolution_bits


class Encoders:
    """n joint encoders sampled together.

    q_rad: (n,) the latest reading [rad] (updated in place, held between samples);
    time_s: when it was sampled [s].
    """

    def __init__(self, cfg: EncoderConfig, n_joints: int, physics_dt: float, rng: np.random.Generator):
        self.enabled = cfg.enabled
        self.physics_dt = physics_dt
        self.period_steps = period_steps(cfg.rate_hz, physics_dt, "1 / sensors.encoder.rate_hz") if cfg.enabled else 1
        self.lsb_rad = lsb_rad(cfg.resolution_bits)
        self.noise_std_rad = cfg.noise_std_rad
        self.noise = NormalBlock(rng, n_joints)
        self.q_rad = np.zeros(n_joints)
        self.time_s = 0.0

    def step(self, k: int, q_true_rad: np.ndarray) -> bool:
        """Physics step ``k`` with the true angles q_true_rad (n,) [rad]; True if a sample was taken."""
        if k % self.period_steps:
            return False
        if self.enabled:
            row = self.noise.next_row()
            _sample(q_true_rad, self.noise_std_rad, self.lsb_rad, self.noise.values, row, self.q_rad)
        else:
            self.q_rad[:] = q_true_rad
        self.time_s = k * self.physics_dt
        return True


@njit(cache=True)
def _sample(q_true, noise_std, lsb, normals, row, q_out):
    """q_out[j] = lsb·round((q_true[j] + noise_std·normals[row, j]) / lsb) (halves round up)."""
    for j in range(q_true.shape[0]):
        q_out[j] = lsb * math.floor((q_true[j] + noise_std * normals[row, j]) / lsb + 0.5)
