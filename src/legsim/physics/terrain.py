"""Terrain behind one interface: height and outward normal at (x, y), signed distance of points,
the ground material the contact layer uses, and the MuJoCo geometry that stands for it (for
trunk/leg collisions and for display).

A plane through the origin inclined by ``slope_deg`` about the y axis rises along +x:
height(x, y) = x·tan(θ), normal n = (-sin θ, 0, cos θ).
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from legsim.core.rotations import quat_from_axis_angle
from legsim.physics.contact import ContactParams


@dataclass(frozen=True)
class PlaneTerrain:
    """Inclined plane through the world origin; ``slope_rad`` about +y (ground rises along +x);
    ``material``: the ground's contact parameters (None where only the geometry matters)."""

    slope_rad: float = 0.0
    material: ContactParams | None = None

    @property
    def normal_w(self) -> np.ndarray:
        """(3,) outward unit normal, world."""
        return np.array([-np.sin(self.slope_rad), 0.0, np.cos(self.slope_rad)])

    def height(self, xy: np.ndarray) -> np.ndarray:
        """xy: (..., 2) world [m] -> (...,) ground height [m]."""
        return np.asarray(xy)[..., 0] * self.tan_slope

    def height_at(self, x: float, y: float) -> float:
        """Ground height [m] at one point (x, y) world [m] (scalar fast path of ``height``)."""
        return x * self.tan_slope

    @cached_property
    def tan_slope(self) -> float:
        """tan θ: rise of the ground per metre along +x [-]."""
        return float(np.tan(self.slope_rad))

    def normal(self, xy: np.ndarray) -> np.ndarray:
        """xy: (..., 2) world [m] -> (..., 3) outward unit normals."""
        return np.broadcast_to(self.normal_w, np.asarray(xy).shape[:-1] + (3,))

    def signed_distance(self, points_w: np.ndarray) -> np.ndarray:
        """points_w: (..., 3) world [m] -> (...,) distance above the ground along the normal [m]."""
        return np.asarray(points_w) @ self.normal_w

    def geom_quat(self) -> np.ndarray:
        """(4,) orientation (w, x, y, z) of a MuJoCo plane geom whose +z is the normal."""
        return quat_from_axis_angle(np.array([0.0, 1.0, 0.0]), -self.slope_rad)


def make_terrain(kind: str, slope_deg: float, material: ContactParams | None = None) -> PlaneTerrain:
    """Terrain from the config's ``terrain`` table, made of ``material`` (the ``contact`` table)."""
    if kind == "plane":
        return PlaneTerrain(float(np.deg2rad(slope_deg)), material)
    raise ValueError(f"unknown terrain kind {kind!r}")
