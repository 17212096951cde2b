"""A robot file measured as written, before legsim changes anything in it.

The file's spec is compiled with its trunk welded at the origin and every joint at its
reference value (the pose the file draws: q = 0 in a URDF, ``ref`` in an MJCF), and what the
import decides from (robots/imported/leg_mapping.py, robots/imported/leg_convention.py) is read in the file's own
trunk frame: every revolute joint's anchor and unit axis, every link's frame, and the points
that bound each link's collision geometry (where a leg without a foot sphere ends).
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from legsim.physics.model.geom_bounds import SPHERE, geom_points
from legsim.physics.model.import_file import JointTree, compile_spec


@dataclass(frozen=True)
class FileKinematics:
    """The file at its written pose, in the file's trunk frame [m]. Per revolute joint (name):
    ``anchor`` (3,), ``axis`` (3,) unit, ``written_q`` the joint value of that pose [rad] (0 in a
    URDF), ``range`` (lower, upper) [rad] or None when unlimited. Per link (name): ``link_pos``
    (3,), ``link_rot`` (3, 3) link → trunk, ``spheres`` [(centre (3,), radius)] of its collision
    spheres, ``hull`` (k, 3) points bounding its collision geoms (k = 0 when it has none)."""

    anchor: dict[str, np.ndarray]
    axis: dict[str, np.ndarray]
    written_q: dict[str, float]
    range: dict[str, tuple[float, float] | None]
    link_pos: dict[str, np.ndarray]
    link_rot: dict[str, np.ndarray]
    spheres: dict[str, list[tuple[np.ndarray, float]]]
    hull: dict[str, np.ndarray]


def measure_file(spec: mujoco.MjSpec, tree: JointTree, label: str) -> FileKinematics:
    """Compile ``spec`` (load_spec's, not yet built: the trunk is welded) and measure it."""
    model = compile_spec(spec, label)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)  # qpos = qpos0: every joint at its reference value
    trunk = model.body(tree.trunk).id
    origin, rot = data.xpos[trunk].copy(), data.xmat[trunk].reshape(3, 3).copy()

    def local(points: np.ndarray) -> np.ndarray:
        return (points - origin) @ rot

    anchor, axis, written, ranges = {}, {}, {}, {}
    for name in tree.parents:
        j = model.joint(name).id
        anchor[name], axis[name] = local(data.xanchor[j]), data.xaxis[j] @ rot
        written[name] = float(model.qpos0[model.jnt_qposadr[j]])
        ranges[name] = tuple(float(v) for v in model.jnt_range[j]) if model.jnt_limited[j] else None
    links = [model.body(b).name for b in range(1, model.nbody)]
    link_pos = {name: local(data.xpos[model.body(name).id]) for name in links}
    link_rot = {name: rot.T @ data.xmat[model.body(name).id].reshape(3, 3) for name in links}
    spheres: dict[str, list] = {name: [] for name in links}
    hulls: dict[str, list] = {name: [] for name in links}
    for g in range(model.ngeom):
        body = int(model.geom_bodyid[g])
        if body == 0 or not (model.geom_contype[g] or model.geom_conaffinity[g]):
            continue
        name = model.body(body).name
        centre, frame = local(data.geom_xpos[g]), rot.T @ data.geom_xmat[g].reshape(3, 3)
        if int(model.geom_type[g]) == SPHERE:
            spheres[name].append((centre, float(model.geom_size[g, 0])))
        hulls[name].append(centre + geom_points(model, g) @ frame.T)
    hull = {name: np.concatenate(p) if p else np.zeros((0, 3)) for name, p in hulls.items()}
    return FileKinematics(anchor, axis, written, ranges, link_pos, link_rot, spheres, hull)


def foot_point(kin: FileKinematics, link: str, knee_anchor: np.ndarray,
               default_radius: float) -> tuple[np.ndarray, float, str]:
    """Where the leg ends on its foot link, file trunk frame: (foot centre (3,) [m], radius [m],
    where it came from). The link's collision sphere farthest from the knee (its centre and
    radius); else a sphere of ``default_radius`` inside the end of its collision geometry: its
    centre a foot radius short of the farthest point from the knee, in the direction of the tip
    (the points within a foot radius of that farthest reach, averaged: one stray vertex does not
    pull the foot sideways); else the link's origin."""
    spheres, hull = kin.spheres[link], kin.hull[link]
    if spheres:
        centre, radius = max(spheres, key=lambda s: np.linalg.norm(s[0] - knee_anchor))
        return centre, radius, f"the collision sphere of link {link!r}"
    if len(hull):
        reach = np.linalg.norm(hull - knee_anchor, axis=1)
        cap = hull[reach >= reach.max() - default_radius]  # the tip: within a foot radius of the end
        towards = cap.mean(axis=0) - knee_anchor
        centre = knee_anchor + (reach.max() - default_radius) * towards / max(np.linalg.norm(towards), 1e-12)
        return centre, default_radius, f"the end of link {link!r}'s collision geometry"
    return kin.link_pos[link].copy(), default_radius, f"the origin of link {link!r}, which has no collision geometry"
