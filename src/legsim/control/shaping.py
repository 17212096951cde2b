"""Signal shaping blocks, vectorised over n channels: first-order lag, rate limiter, dead band.

Each block has ``step(x) -> y`` for x (n,) and ``reset()``. ``step`` writes into the block's own
output buffer ``y`` (n,) and returns it (overwritten by the next step: copy it to keep it).

    FirstOrderLag   y_k = a·y_(k-1) + (1 - a)·x_k,            a = exp(-dt/τ)
    RateLimiter     y_k = y_(k-1) + clip(x_k - y_(k-1), ±r·dt)
    dead_band       y = 0 for |x| ≤ w/2,  y = x - sign(x)·w/2 otherwise   (w the FULL width)
"""

import numpy as np
from numba import njit


def _per_channel(value, n: int, name: str) -> np.ndarray:
    """A scalar or (n,) parameter as a fresh (n,) float array; one clear error otherwise."""
    arr = np.asarray(value, dtype=float)
    if arr.ndim > 1 or (arr.ndim == 1 and arr.shape[0] != n):
        raise ValueError(f"{name}: expected a scalar or shape ({n},), got shape {arr.shape}")
    return np.broadcast_to(arr, (n,)).copy()


class FirstOrderLag:
    """Exact discretisation of τ ẏ = x - y, with x taken constant over each period and the
    current sample x_k acting at once (no extra step of delay):

        y_k = a·y_(k-1) + (1 - a)·x_k,   a = exp(-dt/τ),   τ = 1/(2π f_c)

    From y = 0, a unit step gives y_k = 1 - exp(-k·dt/τ) on the k-th call (k = 1, 2, ...), i.e. the
    continuous lag sampled at t = k·dt. Give exactly one of cutoff_hz [Hz] or time_constant_s [s],
    each a scalar or (n,), > 0; dt [s] the call period; n channels. f_c is the corner of the
    continuous prototype.
    """

    def __init__(self, dt: float, n: int, *, cutoff_hz=None, time_constant_s=None):
        if (cutoff_hz is None) == (time_constant_s is None):
            raise ValueError("FirstOrderLag: give exactly one of cutoff_hz or time_constant_s")
        tau_s = (1.0 / (2.0 * np.pi * _per_channel(cutoff_hz, n, "cutoff_hz"))
                 if time_constant_s is None else _per_channel(time_constant_s, n, "time_constant_s"))
        if not np.all(tau_s > 0.0):
            raise ValueError(f"FirstOrderLag: time constant must be > 0 s, got {tau_s}")
        self.time_constant_s = tau_s
        self.pole = np.exp(-float(dt) / tau_s)  # a (n,)
        self.y = np.zeros(n)

    def reset(self, value=0.0) -> None:
        """Set the output state y_(k-1) to value (scalar or (n,)), e.g. the first measurement."""
        self.y[:] = value

    def step(self, x: np.ndarray) -> np.ndarray:
        """x (n,) -> y (n,), the block's buffer."""
        _lag_step(x, self.pole, self.y)
        return self.y


@njit(cache=True)
def _lag_step(x, pole, y):
    """y ← pole·y + (1 - pole)·x, in place, per channel."""
    for j in range(x.shape[0]):
        y[j] = pole[j] * y[j] + (1.0 - pole[j]) * x[j]


class RateLimiter:
    """Slew-rate limit: y_k = y_(k-1) + clip(x_k - y_(k-1), ±rate·dt), so |y_k - y_(k-1)| ≤ rate·dt.

    rate_per_s: scalar or (n,) [units of x per s], > 0; dt [s] the call period; n channels.
    The state starts at 0 (or the value given to reset) and walks to x at the limited rate."""

    def __init__(self, rate_per_s, dt: float, n: int):
        rate = _per_channel(rate_per_s, n, "rate_per_s")
        if not np.all(rate > 0.0):
            raise ValueError(f"RateLimiter: rate_per_s must be > 0, got {rate}")
        self.rate_per_s = rate
        self.max_step = rate * float(dt)  # (n,) largest change per call
        self.y = np.zeros(n)

    def reset(self, value=0.0) -> None:
        """Set the output state y_(k-1) to value (scalar or (n,))."""
        self.y[:] = value

    def step(self, x: np.ndarray) -> np.ndarray:
        """x (n,) target -> y (n,), the block's buffer."""
        _rate_step(x, self.max_step, self.y)
        return self.y


@njit(cache=True)
def _rate_step(x, max_step, y):
    for j in range(x.shape[0]):
        y[j] += min(max(x[j] - y[j], -max_step[j]), max_step[j])


def dead_band(x, width) -> np.ndarray:
    """Continuous dead band of FULL width w (the band is -w/2 ≤ x ≤ w/2):

        y = 0 inside the band,   y = x - sign(x)·w/2 outside   (= sign(x)·max(|x| - w/2, 0))

    x any shape; width ≥ 0, scalar or broadcastable to x. Returns a new array like x."""
    x = np.asarray(x, dtype=float)
    return np.sign(x) * np.maximum(np.abs(x) - 0.5 * np.asarray(width, dtype=float), 0.0)


class DeadBand:
    """dead_band as a block, without allocation: width (FULL width) ≥ 0, scalar or (n,); n
    channels. Stateless: reset() does nothing and is there for the common block interface."""

    def __init__(self, width, n: int):
        width_arr = _per_channel(width, n, "width")
        if not np.all(width_arr >= 0.0):
            raise ValueError(f"DeadBand: width must be ≥ 0, got {width_arr}")
        self.width = width_arr
        self.half_width = 0.5 * width_arr
        self.y = np.zeros(n)

    def reset(self) -> None:
        """No state to forget."""

    def step(self, x: np.ndarray) -> np.ndarray:
        """x (n,) -> y (n,), the block's buffer."""
        _dead_band_step(x, self.half_width, self.y)
        return self.y


@njit(cache=True)
def _dead_band_step(x, half_width, y):
    for j in range(x.shape[0]):
        if x[j] > half_width[j]:
            y[j] = x[j] - half_width[j]
        elif x[j] >= -half_width[j]:
            y[j] = 0.0
        else:  # below the band, or NaN, which passes through as NaN
            y[j] = x[j] + half_width[j]
