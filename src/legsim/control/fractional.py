"""Fractional-order operators D^α, vectorised over n channels, for discrete controllers at period dt.

α > 0 is a derivative of order α, α < 0 a fractional integral of order −α. Two realisations:

Grünwald-Letnikov (GL), a FIR over the last N samples (short memory):

    D^α x_t ≈ dt^(−α) · Σ_(k=0..N−1) w_k x_(t−k),   w_0 = 1,  w_k = w_(k−1)·(1 − (α+1)/k) = (−1)^k·C(α, k)

History before the first sample is zero. With full memory (N ≥ t/dt) the error is O(dt); α = 1
is the backward difference (x_t − x_(t−1))/dt and α = −1 the rectangle rule dt·Σ_(i≤t) x_i.

Short-memory principle (Podlubny, Fractional Differential Equations, 1999, §7.3): dropping the
history older than L = N·dt changes the derivative of order 0 < α of a signal with |x| ≤ M by

    |E| ≤ M · L^(−α) / |Γ(1 − α)|

(zero for integer α, where D^α is local; no bound for integrals, whose dropped tail grows with t).
It depends on L alone, not on dt: at 1 kHz, N = 100 remembers only L = 0.1 s, and for α = 0.85,
M = 1 the bound is 0.1^(−0.85)/Γ(0.15) = 1.138, of the order of the signal itself. A constant
error of 1 held longer than L reads as a steady D^0.85 of ≈ 1.14 instead of the full-memory
t^(−α)/Γ(1−α) → 0; likewise the short-memory integral of order λ has the finite DC gain
≈ L^λ/Γ(1 + λ) (0.13 s^0.9 for λ = 0.9) instead of growing like t^λ.

Oustaloup, a recursive band-limited approximation of s^α on [ω_b, ω_h] (Oustaloup et al., IEEE
TCS-I 47(1), 2000), for order N with k = −N..N and r = ω_h/ω_b:

    s^α ≈ ω_h^α · Π_k (s + ω'_k)/(s + ω_k),  ω'_k = ω_b·r^((k + N + (1 − α)/2)/(2N + 1)),
                                              ω_k  = ω_b·r^((k + N + (1 + α)/2)/(2N + 1))

for |α| ≤ 1. For |α| > 1 the unit part is split off, s^α = s^(±1)·s^(α ∓ 1), and s^(±1) is
band-limited to ω_h^(±1)·((s + ω_b)/(s + ω_h))^(±1) (the same formula at α = ±1 after its
pole-zero cancellations), so the filter stays proper and stable. Outside the band it is flat:
the integral has the finite DC gain ω_b^α. The continuous filter is discretised with Tustin's
bilinear map, optionally prewarped to be exact at one frequency ω_p, and run as second-order
sections (direct form II transposed). Tustin compresses frequencies, ω_analog = (2/dt)·tan(ω dt/2),
so keep ω_h well below the Nyquist frequency π/dt (it is required to be below it).
"""

import math

import numpy as np
import scipy.signal
import scipy.special
from numba import njit

from legsim.control.filters import sos_step


def gl_weights(alpha: float, n_terms: int) -> np.ndarray:
    """Grünwald-Letnikov weights (n_terms,) of order alpha: w_0 = 1, w_k = w_(k−1)·(1 − (α+1)/k)."""
    if n_terms < 1:
        raise ValueError(f"n_terms must be >= 1, got {n_terms}")
    ratios = 1.0 - (alpha + 1.0) / np.arange(1, n_terms)
    return np.concatenate(([1.0], np.cumprod(ratios)))


def short_memory_error_bound(alpha: float, n_terms: int, dt: float, f_bound: float) -> float:
    """Podlubny's bound M·L^(−α)/|Γ(1−α)| on the error of dropping the history older than
    L = n_terms·dt [s] from the derivative of order alpha > 0 of a signal with |f| ≤ f_bound."""
    if alpha <= 0.0:
        raise ValueError(f"the short-memory bound holds for derivatives (alpha > 0), got {alpha}")
    memory_s = n_terms * dt
    return f_bound * memory_s ** (-alpha) * abs(scipy.special.rgamma(1.0 - alpha))


class GrunwaldLetnikov:
    """Short-memory GL operator of order alpha over n channels at period dt [s].

    ``coeffs`` (n_terms,) = dt^(−α)·w_k [s^(−α)], the FIR taps; state: the last n_terms inputs
    ``history`` (n_terms, n), a ring buffer whose row ``head[0]`` is the newest."""

    def __init__(self, alpha: float, n_terms: int, dt: float, n: int):
        self.alpha, self.dt = float(alpha), float(dt)
        self.weights = gl_weights(alpha, n_terms)
        self.coeffs = self.dt ** (-self.alpha) * self.weights
        self.feedthrough = self.coeffs[0]  # ∂ output / ∂ current input
        self.history = np.zeros((n_terms, n))
        self.head = np.zeros(1, dtype=np.int64)
        self.output = np.zeros(n)

    def reset(self) -> None:
        self.history[:] = 0.0
        self.head[0] = 0

    def step(self, x: np.ndarray) -> np.ndarray:
        """x (n,) -> D^α x (n,) [unit of x · s^(−α)] (``output``, overwritten next step)."""
        _gl_step(x, self.coeffs, self.history, self.head, self.output)
        return self.output

    def frequency_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """(m,) complex dt^(−α)·Σ_k w_k z^(−k) at z = exp(j ω dt) for omega (m,) [rad/s]."""
        delays = np.exp(-1j * np.outer(np.asarray(omega_rad_s, dtype=float) * self.dt,
                                       np.arange(len(self.coeffs))))
        return delays @ self.coeffs


@njit(cache=True)
def gl_advance(history, head) -> int:
    """Kernel: moves the ring position head[0] on to the row of history the new sample goes to."""
    head[0] = (head[0] + 1) % history.shape[0]
    return head[0]


@njit(cache=True)
def gl_sum(coeffs, history, newest, first_term, out):
    """Kernel: out (n,) = Σ_(k ≥ first_term) coeffs[k]·history[newest − k], rows taken cyclically."""
    n_terms = history.shape[0]
    out[:] = 0.0
    for k in range(first_term, n_terms):
        row = newest - k
        if row < 0:
            row += n_terms
        for j in range(out.shape[0]):
            out[j] += coeffs[k] * history[row, j]


@njit(cache=True)
def _gl_step(x, coeffs, history, head, out):
    newest = gl_advance(history, head)
    history[newest] = x
    gl_sum(coeffs, history, newest, 0, out)


def oustaloup_zpk(alpha: float, order: int, band_rad_s: tuple[float, float]):
    """Continuous zeros (p,), poles (p,) [rad/s] and gain of Oustaloup's approximation of s^alpha
    on band_rad_s = (ω_b, ω_h): p = 2·order + 1 pairs for |α| ≤ 1, one more per unit of |α| − 1."""
    w_b, w_h = band_rad_s
    if not 0.0 < w_b < w_h:
        raise ValueError(f"band must satisfy 0 < w_b < w_h, got {band_rad_s}")
    if order < 1:
        raise ValueError(f"order must be >= 1, got {order}")
    if abs(alpha) > 1.0:
        unit = math.copysign(1.0, alpha)
        zeros, poles, gain = oustaloup_zpk(alpha - unit, order, band_rad_s)
        lead_zero, lead_pole = (-w_b, -w_h) if unit > 0 else (-w_h, -w_b)
        return np.append(zeros, lead_zero), np.append(poles, lead_pole), gain * w_h**unit
    k = np.arange(-order, order + 1)
    ratio, n_pairs = w_h / w_b, 2 * order + 1
    zeros = -w_b * ratio ** ((k + order + (1.0 - alpha) / 2.0) / n_pairs)
    poles = -w_b * ratio ** ((k + order + (1.0 + alpha) / 2.0) / n_pairs)
    return zeros, poles, w_h**alpha


class OustaloupOperator:
    """Oustaloup's s^alpha (band_rad_s, order as in :func:`oustaloup_zpk`) discretised with Tustin
    at period dt [s], prewarped to be exact at prewarp_rad_s if given, over n channels.

    ``sos`` (S, 6): second-order sections [b0 b1 b2 1 a1 a2]; state (S, 2, n)."""

    def __init__(self, alpha, order, band_rad_s, dt, n, prewarp_rad_s=None):
        self.alpha, self.dt = float(alpha), float(dt)
        if band_rad_s[1] >= math.pi / dt:
            raise ValueError(f"band top {band_rad_s[1]} rad/s not below Nyquist {math.pi / dt:.1f}")
        self.zpk = scipy.signal.bilinear_zpk(*oustaloup_zpk(alpha, order, band_rad_s),
                                             _tustin_rate_hz(dt, prewarp_rad_s))
        self.sos = scipy.signal.zpk2sos(*self.zpk)
        self.feedthrough = float(np.prod(self.sos[:, 0]))  # ∂ output / ∂ current input
        self.state = np.zeros((self.sos.shape[0], 2, n))
        self.output = np.zeros(n)

    def reset(self) -> None:
        self.state[:] = 0.0

    def step(self, x: np.ndarray) -> np.ndarray:
        """x (n,) -> ≈ D^α x (n,) [unit of x · s^(−α)] (``output``, overwritten next step)."""
        sos_step(self.sos, self.state, x, self.output)
        return self.output

    def frequency_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """(m,) complex response of the discrete filter at z = exp(j ω dt) for omega (m,) [rad/s]."""
        omega = np.asarray(omega_rad_s, dtype=float)
        return scipy.signal.sosfreqz(self.sos, worN=omega * self.dt)[1]


def _tustin_rate_hz(dt: float, prewarp_rad_s: float | None) -> float:
    """The fs of s = 2·fs·(z − 1)/(z + 1): 1/dt, or ω_p/(2·tan(ω_p dt/2)) to be exact at ω_p."""
    if prewarp_rad_s is None:
        return 1.0 / dt
    return prewarp_rad_s / (2.0 * math.tan(prewarp_rad_s * dt / 2.0))
