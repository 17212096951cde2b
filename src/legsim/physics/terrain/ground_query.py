"""Compiled ground queries behind every terrain kind: the signed distance of a point from the
ground and the outward unit normal there, in one call per contact point per physics step.

A terrain hands the kernels a :class:`GroundQuery` (kind, geom, grid):

- PLANE: geom = (nx, ny, nz, offset): the plane n·p = offset; distance n·p − offset (exact).
- STAIRS: geom = (rise, run, count, start_x, mirror): ``count`` steps of ``rise`` up along +x, the
  first riser at x = start_x, treads ``run`` long, a landing at count·rise beyond; the staircase is
  a prism along y, and the distance is the exact one from its x-z profile (faces, edges and
  corners), so a foot rolling over a nosing sees the edge. mirror m > 0: stairs going down, the
  same staircase at x' = m − x lowered by count·rise (m = 2 start_x + (count − 1) run puts its
  first drop at start_x).
- GRID: geom = (x0, y0, dx, dy): ``grid`` (ny, nx) heights of :mod:`legsim.physics.terrain.heightfield`;
  distance from the tangent plane of the bilinear surface under the point, (z − h(x, y))·n_z.

``grid`` is a (1, 1) placeholder for the analytic kinds. Heights: ``ground_height``.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.physics.terrain.heightfield import grid_height_normal

PLANE, STAIRS, GRID = 0, 1, 2  # GroundQuery.kind


class GroundQuery(NamedTuple):
    """The ground as the kernels query it: kind (PLANE, STAIRS or GRID), geom (4,) or (5,) its parameters
    and grid (ny, nx) the heights [m] of a GRID ((1, 1) placeholder otherwise); see the module
    docstring."""

    kind: int
    geom: np.ndarray
    grid: np.ndarray


@njit(cache=True)
def ground_distance(ground, px, py, pz):
    """Point (px, py, pz) world [m] -> (signed distance above the ground [m], nx, ny, nz)."""
    kind, geom, grid = ground.kind, ground.geom, ground.grid
    if kind == PLANE:
        return geom[0] * px + geom[1] * py + geom[2] * pz - geom[3], geom[0], geom[1], geom[2]
    if kind == STAIRS:
        if geom[4] > 0.0:  # going down: the mirrored staircase
            d, nx, ny, nz = _stairs_distance(geom[0], geom[1], int(geom[2]), geom[3], geom[4] - px, pz + geom[2] * geom[0])
            return d, -nx, ny, nz
        return _stairs_distance(geom[0], geom[1], int(geom[2]), geom[3], px, pz)
    height, nx, ny, nz = grid_height_normal(grid, geom[0], geom[1], geom[2], geom[3], px, py)
    return (pz - height) * nz, nx, ny, nz


@njit(cache=True)
def ground_height(ground, x, y):
    """Ground height [m] at (x, y) world [m]."""
    kind, geom, grid = ground.kind, ground.geom, ground.grid
    if kind == PLANE:
        return (geom[3] - geom[0] * x - geom[1] * y) / geom[2]
    if kind == STAIRS:
        if geom[4] > 0.0:
            return _stairs_height(geom[0], geom[1], int(geom[2]), geom[3], geom[4] - x) - geom[2] * geom[0]
        return _stairs_height(geom[0], geom[1], int(geom[2]), geom[3], x)
    return grid_height_normal(grid, geom[0], geom[1], geom[2], geom[3], x, y)[0]


@njit(cache=True)
def ground_distances(ground, points, out_distance, out_normal):
    """Vectorised ``ground_distance``: points (n, 3) -> out_distance (n,), out_normal (n, 3)."""
    for k in range(points.shape[0]):
        d, nx, ny, nz = ground_distance(ground, points[k, 0], points[k, 1], points[k, 2])
        out_distance[k] = d
        out_normal[k, 0], out_normal[k, 1], out_normal[k, 2] = nx, ny, nz


@njit(cache=True)
def ground_heights(ground, xy, out):
    """Vectorised ``ground_height``: xy (n, 2) -> out (n,)."""
    for k in range(xy.shape[0]):
        out[k] = ground_height(ground, xy[k, 0], xy[k, 1])


@njit(cache=True)
def _stairs_height(rise, run, count, start_x, x):
    if x < start_x:
        return 0.0
    return rise * min(np.floor((x - start_x) / run) + 1.0, count)


@njit(cache=True)
def _stairs_distance(rise, run, count, start_x, px, pz):
    """Exact signed distance and normal from the staircase's x-z profile (see module doc)."""
    best, cx, cz, fnx, fnz = np.inf, 0.0, 0.0, 0.0, 1.0  # closest point and its face normal
    step = int(np.floor((px - start_x) / run))
    if step <= 0:  # the ground before the first riser, z = 0 for x <= start_x
        qx = min(px, start_x)
        d = np.hypot(px - qx, pz)
        if d < best:
            best, cx, cz, fnx, fnz = d, qx, 0.0, 0.0, 1.0
    for k in range(max(min(step, count - 1) - 1, 0), min(step + 2, count)):
        xk = start_x + k * run
        qz = min(max(pz, k * rise), (k + 1) * rise)  # riser k: x = xk, z in [k, k + 1]·rise
        d = np.hypot(px - xk, pz - qz)
        if d < best:
            best, cx, cz, fnx, fnz = d, xk, qz, -1.0, 0.0
        x_end = xk + run if k < count - 1 else np.inf  # tread k (the landing for the last)
        qx = min(max(px, xk), x_end)
        d = np.hypot(px - qx, pz - (k + 1) * rise)
        if d < best:
            best, cx, cz, fnx, fnz = d, qx, (k + 1) * rise, 0.0, 1.0
    sign = 1.0 if pz >= _stairs_height(rise, run, count, start_x, px) else -1.0
    if best < 1e-12:
        return 0.0, fnx, 0.0, fnz
    return sign * best, sign * (px - cx) / best, 0.0, sign * (pz - cz) / best
