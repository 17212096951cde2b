"""The points that bound a compiled geom's shape, and the box they span in a body's frame: where
an imported leg ends (physics/model/measure.py) and how big a link is whose file gives it no
inertia (physics/model/import_file.py)."""

import mujoco
import numpy as np

SPHERE = int(mujoco.mjtGeom.mjGEOM_SPHERE)
CAPSULE = int(mujoco.mjtGeom.mjGEOM_CAPSULE)
CYLINDER = int(mujoco.mjtGeom.mjGEOM_CYLINDER)
BOX = int(mujoco.mjtGeom.mjGEOM_BOX)
ELLIPSOID = int(mujoco.mjtGeom.mjGEOM_ELLIPSOID)
MESH = int(mujoco.mjtGeom.mjGEOM_MESH)
CORNERS = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)


def geom_points(model: mujoco.MjModel, g: int) -> np.ndarray:
    """(k, 3) points in geom g's frame that bound its shape: mesh vertices, box corners, the
    extremes of spheres, ellipsoids, capsules and cylinders."""
    kind, size = int(model.geom_type[g]), model.geom_size[g]
    if kind == MESH:
        mesh = int(model.geom_dataid[g])
        start = model.mesh_vertadr[mesh]
        return model.mesh_vert[start:start + model.mesh_vertnum[mesh]].astype(float)
    if kind == BOX:
        return CORNERS * size
    if kind in (CAPSULE, CYLINDER):
        radius, half = size[0], size[1]
        ends = CORNERS * [radius, radius, half]
        if kind == CAPSULE:
            ends = np.vstack([ends, [[0.0, 0.0, half + radius], [0.0, 0.0, -half - radius]]])
        return ends
    if kind == ELLIPSOID:
        return np.vstack([np.diag(size), -np.diag(size)])
    if kind == SPHERE:
        return np.vstack([np.eye(3), -np.eye(3)]) * size[0]
    return np.zeros((1, 3))  # planes, height fields: their origin


def body_boxes(model: mujoco.MjModel) -> dict[str, np.ndarray]:
    """Body name -> (3,) extents [m] along the body's axes of the box around its collision
    geoms (bodies without collision geoms are left out)."""
    points: dict[int, list[np.ndarray]] = {}
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if body == 0 or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        rot = np.empty(9)
        mujoco.mju_quat2Mat(rot, model.geom_quat[g])
        points.setdefault(body, []).append(model.geom_pos[g] + geom_points(model, g) @ rot.reshape(3, 3).T)
    return {model.body(b).name: np.ptp(np.concatenate(p), axis=0) for b, p in points.items()}
