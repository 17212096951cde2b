"""Linear inverted pendulum (LIPM) and the cart-table model, discrete, one horizontal axis.

A point mass at constant height z_c over a ZMP p (Kajita 2003):

    ẍ = (g / z_c) (x − p),      T_c = √(z_c / g),  ω = 1 / T_c

With p held over a step h the flow is exact (no discretisation error):

    [x − p, ẋ]_(k+1) = [[cosh(h/T_c), T_c sinh(h/T_c)], [sinh(h/T_c)/T_c, cosh(h/T_c)]] [x − p, ẋ]_k

so the free pendulum (p = 0) follows x(t) = x0 cosh(t/T_c) + T_c ẋ0 sinh(t/T_c) and conserves the
orbital energy E = ẋ²/2 − g x²/(2 z_c) to rounding.

The cart-table model is the same system seen from the ZMP: state (x, ẋ, ẍ), input the jerk u,
output the ZMP p = x − (z_c/g) ẍ; ``cart_table`` gives its exact zero-order-hold matrices.
"""

import numpy as np

from legsim.core.constants import GRAVITY


def time_constant(com_height_m: float, gravity: float = GRAVITY) -> float:
    """T_c = √(z_c / g) [s]."""
    return float(np.sqrt(com_height_m / gravity))


def lipm_transition(dt: float, com_height_m: float, gravity: float = GRAVITY) -> np.ndarray:
    """(2, 2) exact transition of (x − p, ẋ) over dt [s] with the ZMP p held."""
    tc = time_constant(com_height_m, gravity)
    c, s = np.cosh(dt / tc), np.sinh(dt / tc)
    return np.array([[c, tc * s], [s / tc, c]])


def lipm_step(state: np.ndarray, zmp: float, transition: np.ndarray) -> np.ndarray:
    """state (2,) x [m], ẋ [m/s] -> the state one step later with the ZMP ``zmp`` [m] held."""
    rel = transition @ np.array([state[0] - zmp, state[1]])
    return np.array([rel[0] + zmp, rel[1]])


def orbital_energy(x: np.ndarray, xd: np.ndarray, com_height_m: float, gravity: float = GRAVITY) -> np.ndarray:
    """E = ẋ²/2 − g x²/(2 z_c) [m²/s²] about a ZMP at the origin."""
    return 0.5 * np.asarray(xd) ** 2 - gravity * np.asarray(x) ** 2 / (2.0 * com_height_m)


def cart_table(dt: float, com_height_m: float, gravity: float = GRAVITY):
    """(A (3, 3), B (3,), C (3,)) of the cart-table model: state (x, ẋ, ẍ), jerk held over dt,
    p = C·state = x − (z_c/g) ẍ."""
    a = np.array([[1.0, dt, dt * dt / 2.0], [0.0, 1.0, dt], [0.0, 0.0, 1.0]])
    b = np.array([dt**3 / 6.0, dt * dt / 2.0, dt])
    c = np.array([1.0, 0.0, -com_height_m / gravity])
    return a, b, c
