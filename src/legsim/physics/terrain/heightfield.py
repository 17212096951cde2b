"""Height fields: a regular grid of ground heights, its compiled bilinear queries, and the seeded
fractal ("Perlin-like") rough ground that fills it.

Grid convention (shared with the MuJoCo hfield built from it): ``heights[j, i]`` [m] is the
ground height at x = x0 + i·dx, y = y0 + j·dy; between samples the height is bilinear, the normal
is (-∂h/∂x, -∂h/∂y, 1)/‖·‖ of that bilinear patch, and outside the grid the edge values hold.
"""

import numpy as np
from numba import njit

FADE_OCTAVE_GAIN = 0.5  # amplitude ratio of successive octaves (persistence)


@njit(cache=True)
def _cell(coord, origin, spacing, n):
    """Cell index (lower sample) and fraction in [0, 1] of ``coord`` along one grid axis, the
    coordinate clamped to the grid; returns (index, fraction, inside)."""
    u = (coord - origin) / spacing
    inside = 0.0 <= u <= n - 1
    u = min(max(u, 0.0), n - 1.0)
    i = min(int(u), n - 2)
    return i, u - i, inside


@njit(cache=True)
def grid_height_normal(heights, x0, y0, dx, dy, x, y):
    """Bilinear height [m] at (x, y) [m] and the outward unit normal (nx, ny, nz) of the bilinear
    patch there (flat outside the grid, along the axis that left it)."""
    i, fu, in_x = _cell(x, x0, dx, heights.shape[1])
    j, fv, in_y = _cell(y, y0, dy, heights.shape[0])
    h00, h10 = heights[j, i], heights[j, i + 1]
    h01, h11 = heights[j + 1, i], heights[j + 1, i + 1]
    low = h00 + fu * (h10 - h00)
    high = h01 + fu * (h11 - h01)
    height = low + fv * (high - low)
    gx = ((1.0 - fv) * (h10 - h00) + fv * (h11 - h01)) / dx if in_x else 0.0
    gy = (high - low) / dy if in_y else 0.0
    norm = np.sqrt(gx * gx + gy * gy + 1.0)
    return height, -gx / norm, -gy / norm, 1.0 / norm


def fractal_heights(
    rng: np.random.Generator, x: np.ndarray, y: np.ndarray, amplitude: float, wavelength: float, octaves: int
) -> np.ndarray:
    """Fractal value noise on the grid x (nx,) × y (ny,) [m] -> heights (ny, nx) [m].

    Octave o has lattice spacing wavelength/2^o and weight FADE_OCTAVE_GAIN^o; lattice values are
    uniform in [-1, 1] from ``rng`` and blended with the quintic fade 6t⁵ − 15t⁴ + 10t³ (C² like
    Perlin's); the sum is scaled so that its peak |h| equals ``amplitude``."""
    total = np.zeros((y.size, x.size))
    for octave in range(octaves):
        spacing = wavelength / 2**octave
        u, v = (x - x[0]) / spacing, (y - y[0]) / spacing
        lattice = rng.uniform(-1.0, 1.0, size=(int(v[-1]) + 2, int(u[-1]) + 2))
        i, j = np.floor(u).astype(int), np.floor(v).astype(int)
        fu, fv = _fade(u - i), _fade(v - j)
        low = lattice[np.ix_(j, i)] * (1 - fu) + lattice[np.ix_(j, i + 1)] * fu
        high = lattice[np.ix_(j + 1, i)] * (1 - fu) + lattice[np.ix_(j + 1, i + 1)] * fu
        total += FADE_OCTAVE_GAIN**octave * (low * (1 - fv)[:, None] + high * fv[:, None])
    return total * (amplitude / max(np.abs(total).max(), 1e-12))


def _fade(t: np.ndarray) -> np.ndarray:
    return t * t * t * (t * (6.0 * t - 15.0) + 10.0)


def smooth_step(t: np.ndarray) -> np.ndarray:
    """3t² − 2t³ of t clipped to [0, 1]: 0 before, 1 after, C¹."""
    t = np.clip(t, 0.0, 1.0)
    return t * t * (3.0 - 2.0 * t)
