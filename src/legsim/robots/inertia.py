"""Closed-form inertia of the primitive shapes the parametric robots are made of.

All return the (3,) principal moments [kg·m²] about the centre of mass, in the shape's frame.
"""

import numpy as np


def box_inertia(mass: float, size: np.ndarray) -> np.ndarray:
    """Solid box of full edge lengths size (a, b, c) [m]: I = m/12 (b²+c², a²+c², a²+b²)."""
    a, b, c = size
    return mass / 12.0 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])


def cylinder_inertia(mass: float, radius: float, length: float, axis: int) -> np.ndarray:
    """Solid cylinder along ``axis`` (0, 1, 2): I_axis = m r²/2, I_perp = m (3 r² + l²)/12."""
    perp = mass * (3 * radius * radius + length * length) / 12.0
    moments = np.full(3, perp)
    moments[axis] = mass * radius * radius / 2.0
    return moments
