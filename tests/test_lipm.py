"""LIPM and cart-table model against their closed forms."""

import numpy as np

from legsim.core.constants import GRAVITY
from legsim.task.biped.lipm import cart_table, lipm_step, lipm_transition, orbital_energy, time_constant

Z_C = 0.26  # [m] COM height of the default biped


def test_free_pendulum_follows_cosh_sinh():
    """p = 0: x(t) = x0 cosh(t/Tc) + Tc ẋ0 sinh(t/Tc), ẋ(t) = x0/Tc sinh(t/Tc) + ẋ0 cosh(t/Tc)."""
    dt, n = 0.005, 200
    x0, xd0 = 0.01, -0.05
    tc = np.sqrt(Z_C / GRAVITY)
    assert time_constant(Z_C) == tc
    step = lipm_transition(dt, Z_C)
    state = np.array([x0, xd0])
    xs = [state]
    for _ in range(n):
        state = lipm_step(state, 0.0, step)
        xs.append(state)
    xs = np.array(xs)
    t = dt * np.arange(n + 1)
    x_exact = x0 * np.cosh(t / tc) + tc * xd0 * np.sinh(t / tc)
    xd_exact = x0 / tc * np.sinh(t / tc) + xd0 * np.cosh(t / tc)
    np.testing.assert_allclose(xs[:, 0], x_exact, rtol=1e-10, atol=1e-14)
    np.testing.assert_allclose(xs[:, 1], xd_exact, rtol=1e-10, atol=1e-14)


def test_orbital_energy_conserved():
    """E = ẋ²/2 − g x²/(2 zc) stays constant along the discrete free pendulum (within 1e-9)."""
    step = lipm_transition(0.01, Z_C)
    state = np.array([-0.03, 0.2])  # swings over the ZMP and away: E > 0
    energies = []
    for _ in range(150):
        energies.append(orbital_energy(state[0], state[1], Z_C))
        state = lipm_step(state, 0.0, step)
    assert energies[0] > 0
    assert np.max(np.abs(np.array(energies) - energies[0])) < 1e-9


def test_held_zmp_shifts_the_pendulum():
    """With the ZMP p held the pendulum is the free one about p: x − p = (x0 − p) cosh + Tc ẋ0 sinh."""
    tc = time_constant(Z_C)
    state = lipm_step(np.array([0.02, 0.0]), 0.05, lipm_transition(0.3, Z_C))
    assert np.isclose(state[0], 0.05 + (0.02 - 0.05) * np.cosh(0.3 / tc), rtol=1e-12)


def test_cart_table_zmp_output():
    """Cart-table: constant jerk u over h gives x = x0 + ẋ0 h + ẍ0 h²/2 + u h³/6; p = x − zc/g ẍ."""
    a, b, c = cart_table(0.01, Z_C)
    s0, u = np.array([0.1, 0.2, 0.3]), 5.0
    s1 = a @ s0 + b * u
    h = 0.01
    assert np.isclose(s1[0], 0.1 + 0.2 * h + 0.3 * h * h / 2 + u * h**3 / 6)
    assert np.isclose(s1[2], 0.3 + u * h)
    assert np.isclose(c @ s1, s1[0] - Z_C / GRAVITY * s1[2])
