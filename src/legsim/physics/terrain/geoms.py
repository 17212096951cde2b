"""The MuJoCo geometry of a terrain, for MuJoCo's own trunk/leg contacts and for display; it
matches the contact layer's ground (tests/test_terrain.py casts rays onto it):

- plane: a plane geom through the origin turned so that its +z is the normal;
- stairs: a level plane at z = 0 and one box per step, box k spanning x from its riser to
  ``LANDING_M`` past the last riser, z from k·rise to (k + 1)·rise, y over ±``STAIRS_HALF_WIDTH_M``
  (ours are unbounded in y: wider than any walk); going down, the plane at −count·rise and box k
  from ``LANDING_M`` before the first drop to drop k, z from −(k + 1)·rise to −k·rise;
- grid: an hfield with the same samples (MuJoCo stores heights normalised to [0, 1] and scales
  them by size[2] above the geom's z; it draws and collides with two triangles per cell where we
  interpolate bilinearly: the two agree at the samples and differ by O(curvature·dx²) between).
"""

import mujoco
import numpy as np

from legsim.physics.terrain.surfaces import GridTerrain, PlaneTerrain, StairsTerrain, Terrain

GROUND_RGBA = (0.55, 0.55, 0.52, 1.0)
STAIRS_HALF_WIDTH_M = 5.0
LANDING_M = 20.0
HFIELD_BASE_M = 0.1  # depth of the hfield's solid base below its lowest sample [m]


def add_ground(spec: mujoco.MjSpec, terrain: Terrain, contype: int, conaffinity: int) -> None:
    """Add the terrain's geoms (named ``ground``, ``step<k>``) to ``spec``'s world body."""
    geoms = []
    if isinstance(terrain, PlaneTerrain):
        geoms.append(_plane(spec, terrain.geom_quat()))
    elif isinstance(terrain, StairsTerrain):
        geoms.append(_plane(spec, np.array([1.0, 0.0, 0.0, 0.0])))
        if terrain.down:
            geoms[0].pos = [0.0, 0.0, -terrain.count * terrain.rise]
        geoms.extend(_steps(spec, terrain))
    elif isinstance(terrain, GridTerrain):
        geoms.append(_hfield(spec, terrain))
    else:
        raise TypeError(f"no MuJoCo geometry for {type(terrain).__name__}")
    for geom in geoms:
        geom.contype, geom.conaffinity = contype, conaffinity


def _plane(spec, quat):
    return spec.worldbody.add_geom(
        name="ground", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0.0, 0.0, 0.05], quat=quat, rgba=GROUND_RGBA
    )


def _steps(spec, t: StairsTerrain):
    far = t.start_x + (t.count - 1) * t.run + LANDING_M
    near = t.start_x - LANDING_M
    geoms = []
    for k in range(t.count):
        x_k = t.start_x + k * t.run
        low, high = (near, x_k) if t.down else (x_k, far)
        geoms.append(
            spec.worldbody.add_geom(
                name=f"step{k}",
                type=mujoco.mjtGeom.mjGEOM_BOX,
                pos=[(low + high) / 2, 0.0, -(k + 0.5) * t.rise if t.down else (k + 0.5) * t.rise],
                size=[(high - low) / 2, STAIRS_HALF_WIDTH_M, t.rise / 2],
                rgba=GROUND_RGBA,
            )
        )
    return geoms


def _hfield(spec, t: GridTerrain):
    heights = t.heights
    low, span = float(heights.min()), float(max(np.ptp(heights), 1e-6))
    ny, nx = heights.shape
    half_x, half_y = (nx - 1) * t.dx / 2, (ny - 1) * t.dy / 2
    field = spec.add_hfield(name="ground_hfield", nrow=ny, ncol=nx, size=[half_x, half_y, span, HFIELD_BASE_M])
    field.userdata = ((heights - low) / span).reshape(-1).tolist()  # row j (y) major, as ours
    return spec.worldbody.add_geom(
        name="ground",
        type=mujoco.mjtGeom.mjGEOM_HFIELD,
        hfieldname="ground_hfield",
        pos=[t.x0 + half_x, t.y0 + half_y, low],
        rgba=GROUND_RGBA,
    )
