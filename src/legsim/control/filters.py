"""Digital filters as second-order sections, vectorised over n channels.

Designs come from scipy.signal (``butter``, ``iirnotch``) at the control rate; the per-step
work is one numba kernel over the sections in Direct Form II transposed:

    y = b0·x + s1,   s1' = b1·x − a1·y + s2,   s2' = b2·x − a2·y      (per section, a0 = 1)

Each channel has its own (sections, 2) state; all channels share the coefficients.
"""

import numpy as np
from numba import njit
from scipy import signal


class SosFilter:
    """A second-order-section filter over n channels: sos (s, 6) rows (b0, b1, b2, 1, a1, a2)."""

    def __init__(self, sos: np.ndarray, n: int):
        self.sos = np.ascontiguousarray(sos, dtype=float)
        self.state = np.zeros((len(self.sos), 2, n))
        self.output = np.zeros(n)

    def reset(self, steady_input: np.ndarray | None = None) -> None:
        """Zero state, or the steady state for a constant input (n,) (no start-up transient)."""
        self.state[:] = 0.0
        if steady_input is not None:
            zi = signal.sosfilt_zi(self.sos)  # (s, 2) steady state for a unit step
            self.state[:] = zi[:, :, None] * np.asarray(steady_input, dtype=float)[None, None, :]

    def step(self, x: np.ndarray) -> np.ndarray:
        """x (n,) -> filtered (n,) (this filter's ``output`` buffer, overwritten by the next step)."""
        sos_step(self.sos, self.state, x, self.output)
        return self.output

    def frequency_response(self, omega_rad_s: np.ndarray, dt: float) -> np.ndarray:
        """(m,) complex response at z = exp(j ω dt)."""
        _, h = signal.sosfreqz(self.sos, worN=np.asarray(omega_rad_s, dtype=float) * dt)
        return h


def butterworth_lowpass(cutoff_hz: float, dt: float, n: int, order: int = 2) -> SosFilter:
    """Butterworth low-pass (default 2nd order, seed 003 §4.2 uses 15 Hz), unit DC gain,
    −3 dB at cutoff_hz (bilinear transform with prewarping, as scipy.signal.butter does)."""
    _check_below_nyquist("cutoff", cutoff_hz, dt)
    return SosFilter(signal.butter(order, cutoff_hz, btype="low", output="sos", fs=1.0 / dt), n)


def notch(center_hz: float, quality: float, dt: float, n: int) -> SosFilter:
    """Second-order notch at center_hz with quality factor Q = center / (−3 dB bandwidth), e.g.
    to remove 120 Hz and 240 Hz mains harmonics from a gyro (seed 003 §6.1)."""
    _check_below_nyquist("notch centre", center_hz, dt)
    b, a = signal.iirnotch(center_hz, quality, fs=1.0 / dt)
    return SosFilter(signal.tf2sos(b, a), n)


def _check_below_nyquist(name: str, freq_hz: float, dt: float) -> None:
    nyquist = 0.5 / dt
    if not 0.0 < freq_hz < nyquist:
        raise ValueError(f"{name} {freq_hz:g} Hz must be in (0, {nyquist:g}) Hz (Nyquist at dt = {dt:g} s)")


@njit(cache=True)
def sos_channel_push(sos, state, j, x) -> float:
    """Kernel: feeds x into channel j of the sections (direct form II transposed); returns y."""
    for s in range(sos.shape[0]):
        y = sos[s, 0] * x + state[s, 0, j]
        state[s, 0, j] = sos[s, 1] * x - sos[s, 4] * y + state[s, 1, j]
        state[s, 1, j] = sos[s, 2] * x - sos[s, 5] * y
        x = y
    return x


@njit(cache=True)
def sos_channel_free_response(sos, state, j) -> float:
    """Kernel: channel j's next output for a zero input, state unchanged."""
    y = 0.0
    for s in range(sos.shape[0]):
        y = sos[s, 0] * y + state[s, 0, j]
    return y


@njit(cache=True)
def sos_step(sos, state, x, out):
    """Kernel: every channel of x (n,) through the sections; out (n,)."""
    for j in range(x.shape[0]):
        out[j] = sos_channel_push(sos, state, j, x[j])
