"""Poses of a logged run, recomputed by MuJoCo: the robot's geoms and joint anchors and the
whole-robot centre of mass at each logged row, for the replay, the plots and the video.

The model is rebuilt from the run's config (the same MjSpec as the run); qpos is the logged base
position and quaternion followed by the 12 joint angles, and ``mj_kinematics`` + ``mj_comPos``
give geom_xpos / geom_xmat, the bodies' joint anchors and subtree_com of the trunk (the COM of the
whole robot)."""

from dataclasses import dataclass

import mujoco
import numpy as np

from legsim.core.layout import JOINT_NAMES
from legsim.physics.build import build_quadruped_spec
from legsim.physics.terrain import Terrain

GEOM_KINDS = {
    int(mujoco.mjtGeom.mjGEOM_BOX): "box",
    int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
    int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
    int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere",
}


@dataclass(frozen=True)
class GeomShape:
    """One robot geom: ``kind`` box | capsule | cylinder | sphere, MuJoCo ``size`` (3,) [m]
    (box half-extents; radius and half-length for capsule/cylinder along local z; sphere radius),
    ``rgba`` (4,)."""

    name: str
    kind: str
    size: np.ndarray
    rgba: np.ndarray


@dataclass(frozen=True)
class RunPoses:
    """Per logged row n: ``geom_pos_w`` (n, g, 3) [m], ``geom_rot_w`` (n, g, 3, 3) local→world,
    ``joint_pos_w`` (n, 12, 3) [m] joint anchors, ``com_w`` (n, 3) [m] robot COM."""

    shapes: list[GeomShape]
    geom_pos_w: np.ndarray
    geom_rot_w: np.ndarray
    joint_pos_w: np.ndarray
    com_w: np.ndarray


def run_poses(desc, physics_dt: float, terrain: Terrain, qpos: np.ndarray) -> RunPoses:
    """Kinematics of the robot ``desc`` (a QuadrupedDescription) at each row of ``qpos``
    (n, 7 + 12): base position [m], quaternion (w, x, y, z), joint angles [rad] in JOINT_NAMES
    order. Only the robot's geoms are returned (not the ground's)."""
    model = build_quadruped_spec(desc, physics_dt, terrain).compile()
    data = mujoco.MjData(model)
    robot = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0 and int(model.geom_type[g]) in GEOM_KINDS]
    shapes = [
        GeomShape(model.geom(g).name or f"geom{g}", GEOM_KINDS[int(model.geom_type[g])], model.geom_size[g].copy(),
                  model.geom_rgba[g].copy())
        for g in robot
    ]  # fmt: skip
    joint_ids = [model.joint(name).id for name in JOINT_NAMES]
    qpos_adr = np.concatenate([np.arange(7), model.jnt_qposadr[joint_ids]])
    trunk = model.body("trunk").id
    n = len(qpos)
    geom_pos, geom_rot = np.empty((n, len(robot), 3)), np.empty((n, len(robot), 3, 3))
    joint_pos, com = np.empty((n, len(joint_ids), 3)), np.empty((n, 3))
    for i, row in enumerate(qpos):
        data.qpos[qpos_adr] = row
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        geom_pos[i] = data.geom_xpos[robot]
        geom_rot[i] = data.geom_xmat[robot].reshape(-1, 3, 3)
        joint_pos[i] = data.xanchor[joint_ids]
        com[i] = data.subtree_com[trunk]
    return RunPoses(shapes, geom_pos, geom_rot, joint_pos, com)
