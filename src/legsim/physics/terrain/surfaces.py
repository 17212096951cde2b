"""Terrain behind one interface: height and outward normal at (x, y), signed distance of points,
the arguments of the compiled ground query
(:mod:`legsim.physics.terrain.ground_query`) and, in :mod:`legsim.physics.terrain.geoms`, the MuJoCo
geometry that stands for it (trunk/leg collisions and display).

- :class:`PlaneTerrain`: a plane through the origin inclined by θ, rising along the azimuth φ
  (from +x towards +y): height = tan θ·(x cos φ + y sin φ), n = (−sin θ cos φ, −sin θ sin φ, cos θ).
- :class:`StairsTerrain`: ``count`` steps of ``rise`` [m] up along +x, treads ``run`` [m], first
  riser at ``start_x`` [m]: height = rise·min(⌊(x − start_x)/run⌋ + 1, count) for x ≥ start_x;
  ``down``: the same staircase mirrored in x and lowered, so its steps fall along +x from z = 0.
- :class:`GridTerrain`: a height field (regular grid, bilinear), e.g. :func:`rough_terrain`.

Every terrain has ``normal_w``, the mean ground normal (the plane's normal; +z for stairs and
rough ground), which the fall check and the standing pose use.
"""

from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from legsim.core.config.terrain import TerrainConfig
from legsim.core.rotations import quat_from_axis_angle
from legsim.physics.terrain.ground_query import (
    GRID,
    PLANE,
    STAIRS,
    GroundQuery,
    ground_distances,
    ground_heights,
)
from legsim.physics.terrain.heightfield import fractal_heights, smooth_step

NO_GRID = np.zeros((1, 1))


class _Queried:
    """height / normal / signed_distance through the compiled ground query of ``ground``."""

    ground: GroundQuery

    def height(self, xy: np.ndarray) -> np.ndarray:
        """xy: (..., 2) world [m] -> (...,) ground height [m]."""
        xy = np.asarray(xy, dtype=float)
        out = np.empty(xy.shape[:-1])
        ground_heights(self.ground, xy.reshape(-1, 2), out.reshape(-1))
        return out

    def height_at(self, x: float, y: float) -> float:
        """Ground height [m] at one point (x, y) world [m]."""
        return float(self.height(np.array([x, y])))

    def normal(self, xy: np.ndarray) -> np.ndarray:
        """xy: (..., 2) world [m] -> (..., 3) outward unit normals of the ground under them."""
        xy = np.asarray(xy, dtype=float)
        points = np.concatenate([xy, self.height(xy)[..., None]], axis=-1)
        return self._query(points)[1]

    def signed_distance(self, points_w: np.ndarray) -> np.ndarray:
        """points_w: (..., 3) world [m] -> (...,) distance above the ground along its normal [m]
        (negative below); exact for planes and stairs, from the tangent plane for height fields."""
        return self._query(points_w)[0]

    def _query(self, points_w):
        points = np.asarray(points_w, dtype=float)
        distance, normal = np.empty(points.shape[:-1]), np.empty(points.shape)
        ground_distances(self.ground, points.reshape(-1, 3), distance.reshape(-1), normal.reshape(-1, 3))
        return distance, normal


@dataclass(frozen=True)
class PlaneTerrain(_Queried):
    """Inclined plane through the world origin: ``slope_rad`` θ, rising along ``azimuth_rad`` φ
    (0: along +x)."""

    slope_rad: float = 0.0
    azimuth_rad: float = 0.0

    @cached_property
    def normal_w(self) -> np.ndarray:
        """(3,) outward unit normal, world."""
        s, c = np.sin(self.slope_rad), np.cos(self.slope_rad)
        return np.array([-s * np.cos(self.azimuth_rad), -s * np.sin(self.azimuth_rad), c])

    @cached_property
    def ground(self) -> GroundQuery:
        return GroundQuery(PLANE, np.append(self.normal_w, 0.0), NO_GRID)

    def height_at(self, x: float, y: float) -> float:
        """Ground height [m] at one point (x, y) world [m] (scalar fast path of ``height``)."""
        n = self.normal_w
        return -(x * n[0] + y * n[1]) / n[2]

    @cached_property
    def tan_slope(self) -> float:
        """tan θ: rise of the ground per metre along the azimuth [-]."""
        return float(np.tan(self.slope_rad))

    def normal(self, xy: np.ndarray) -> np.ndarray:
        return np.broadcast_to(self.normal_w, np.asarray(xy).shape[:-1] + (3,))

    def signed_distance(self, points_w: np.ndarray) -> np.ndarray:
        return np.asarray(points_w) @ self.normal_w

    def geom_quat(self) -> np.ndarray:
        """(4,) orientation (w, x, y, z) of a MuJoCo plane geom whose +z is the normal: a turn by
        θ about the horizontal axis ẑ × n."""
        axis = np.array([-np.sin(self.azimuth_rad), np.cos(self.azimuth_rad), 0.0])
        return quat_from_axis_angle(axis, -self.slope_rad)


@dataclass(frozen=True, eq=False)
class StairsTerrain(_Queried):
    """``count`` steps of ``rise`` [m] up along +x with treads ``run`` [m], the first riser at
    ``start_x`` [m]; flat ground before, a landing at count·rise after."""

    rise: float
    run: float
    count: int
    start_x: float
    down: bool = False
    normal_w: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]), compare=False)

    @cached_property
    def ground(self) -> GroundQuery:
        mirror = 2 * self.start_x + (self.count - 1) * self.run if self.down else 0.0
        return GroundQuery(STAIRS, np.array([self.rise, self.run, float(self.count), self.start_x, mirror]), NO_GRID)


@dataclass(frozen=True, eq=False)
class GridTerrain(_Queried):
    """Height field: ``heights`` (ny, nx) [m] at x = x0 + i·dx, y = y0 + j·dy (see
    :mod:`legsim.physics.terrain.heightfield`)."""

    heights: np.ndarray
    x0: float
    y0: float
    dx: float
    dy: float
    normal_w: np.ndarray = field(default_factory=lambda: np.array([0.0, 0.0, 1.0]), compare=False)

    @cached_property
    def ground(self) -> GroundQuery:
        return GroundQuery(GRID, np.array([self.x0, self.y0, self.dx, self.dy]), np.ascontiguousarray(self.heights, dtype=float))

    def sample_points(self) -> tuple[np.ndarray, np.ndarray]:
        """The grid's sample coordinates x (nx,), y (ny,) [m]."""
        ny, nx = self.heights.shape
        return self.x0 + self.dx * np.arange(nx), self.y0 + self.dy * np.arange(ny)


Terrain = PlaneTerrain | StairsTerrain | GridTerrain


def rough_terrain(
    rng: np.random.Generator,
    amplitude: float,
    wavelength: float,
    octaves: int,
    start_x: float,
    extent_x: tuple[float, float],
    extent_y: tuple[float, float],
    resolution: float,
) -> GridTerrain:
    """Fractal rough ground of peak |h| = ``amplitude`` [m] and base ``wavelength`` [m] from ``rng``,
    on a grid of ``resolution`` [m] over ``extent_x`` × ``extent_y`` [m]; flat (h = 0) before
    ``start_x`` and blended in over one wavelength after it (smooth step), so the robot starts on
    level ground."""
    x = np.arange(extent_x[0], extent_x[1] + 0.5 * resolution, resolution)
    y = np.arange(extent_y[0], extent_y[1] + 0.5 * resolution, resolution)
    heights = fractal_heights(rng, x, y, amplitude, wavelength, octaves)
    heights *= smooth_step((x - start_x) / wavelength)[None, :]
    return GridTerrain(heights, float(x[0]), float(y[0]), resolution, resolution)


def make_terrain(cfg: TerrainConfig) -> Terrain:
    """Terrain from the config's ``terrain`` table (core.config.terrain.TerrainConfig); its material
    (the contact law) goes to the plant (physics.contact.layer.contact_params). Rough ground draws
    from its own Generator seeded with ``terrain.rough.seed``, so the ground is the same whatever
    the run's seed."""
    if cfg.kind == "plane":
        return PlaneTerrain(float(np.deg2rad(cfg.slope_deg)), float(np.deg2rad(cfg.slope_azimuth_deg)))
    if cfg.kind == "stairs":
        s = cfg.stairs
        return StairsTerrain(s.rise, s.run, s.count, s.start_x, s.direction == "down")
    if cfg.kind == "rough":
        r = cfg.rough
        rng = np.random.default_rng(r.seed)
        return rough_terrain(
            rng, r.amplitude, r.wavelength, r.octaves, r.start_x, r.extent_x, r.extent_y, r.resolution
        )
    raise ValueError(f"unknown terrain kind {cfg.kind!r}")
