"""Poses of a logged run, recomputed by MuJoCo: the robot's geoms and joint anchors and the
whole-robot centre of mass at each logged row, for the replay, the plots and the video.

The model is the run's own, rebuilt from its config (app/output/geometry.robot_model: the same
MjSpec as the run, built-in or imported); qpos is the logged base position and quaternion followed
by the joint angles in the robot layout's order (core/layout.py), and ``mj_kinematics`` +
``mj_comPos`` give geom_xpos / geom_xmat, the bodies' joint anchors, the contact points' sites and
subtree_com of the trunk (the COM of the whole robot)."""

from dataclasses import dataclass

import mujoco
import numpy as np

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
    ``joint_pos_w`` (n, n_joints, 3) [m] joint anchors, ``point_pos_w`` (n, n_sites, 3) [m] the
    asked sites (the contact points' sphere centres), ``com_w`` (n, 3) [m] robot COM,
    ``trunk_pos_w`` (n, 3) [m] the trunk frame's origin (a robot drawn only with meshes has g = 0
    geoms)."""

    shapes: list[GeomShape]
    geom_pos_w: np.ndarray
    geom_rot_w: np.ndarray
    joint_pos_w: np.ndarray
    point_pos_w: np.ndarray
    com_w: np.ndarray
    trunk_pos_w: np.ndarray


class PoseProbe:
    """The robot's kinematics at given poses: ``shapes`` (its geoms, not the ground's) and
    ``at(qpos)``; qpos (7 + n_joints,): base position [m], quaternion (w, x, y, z), joint angles
    [rad] in ``joint_names`` order (the robot's layout), of the compiled ``model`` of a run;
    ``site_names``: the sites whose positions ``site_pos_w`` gives (the contact points')."""

    def __init__(self, model: mujoco.MjModel, joint_names: tuple[str, ...], site_names: tuple[str, ...] = ()):
        self.model = model
        self.data = mujoco.MjData(model)
        self.geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0 and int(model.geom_type[g]) in GEOM_KINDS]
        self.shapes = [
            GeomShape(model.geom(g).name or f"geom{g}", GEOM_KINDS[int(model.geom_type[g])], model.geom_size[g].copy(),
                      model.geom_rgba[g].copy())
            for g in self.geoms
        ]  # fmt: skip
        self.joint_ids = [model.joint(name).id for name in joint_names]
        self.site_ids = [model.site(name).id for name in site_names]
        self.qpos_adr = np.concatenate([np.arange(7), model.jnt_qposadr[self.joint_ids]])
        self.trunk = root_body(model)

    def at(self, qpos: np.ndarray) -> "PoseProbe":
        """Set the pose and run mj_kinematics + mj_comPos; read geom_pos_w (g, 3), geom_rot_w (g, 3, 3),
        joint_pos_w (n_joints, 3), site_pos_w (n_sites, 3), com_w (3,) [m] from the properties.
        Returns self."""
        self.data.qpos[self.qpos_adr] = qpos
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        return self

    @property
    def geom_pos_w(self) -> np.ndarray:
        """(g, 3) geom centres, world [m]."""
        return self.data.geom_xpos[self.geoms]

    @property
    def geom_rot_w(self) -> np.ndarray:
        """(g, 3, 3) geom orientations, local → world."""
        return self.data.geom_xmat[self.geoms].reshape(-1, 3, 3)

    @property
    def geom_quat_w(self) -> np.ndarray:
        """(g, 4) geom orientations (w, x, y, z)."""
        quats = np.empty((len(self.geoms), 4))
        for out, mat in zip(quats, self.data.geom_xmat[self.geoms]):
            mujoco.mju_mat2Quat(out, mat)
        return quats

    @property
    def joint_pos_w(self) -> np.ndarray:
        """(n_joints, 3) joint anchors, world [m]."""
        return self.data.xanchor[self.joint_ids]

    @property
    def site_pos_w(self) -> np.ndarray:
        """(n_sites, 3) the sites' positions, world [m]."""
        return self.data.site_xpos[self.site_ids]

    @property
    def trunk_pos_w(self) -> np.ndarray:
        """(3,) origin of the trunk frame, world [m]."""
        return self.data.xpos[self.trunk]

    @property
    def com_w(self) -> np.ndarray:
        """(3,) centre of mass of the whole robot, world [m]."""
        return self.data.subtree_com[self.trunk]


def root_body(model: mujoco.MjModel) -> int:
    """Id of the body on the free joint (the trunk, whatever its name in an imported file)."""
    free = np.flatnonzero(model.jnt_type == int(mujoco.mjtJoint.mjJNT_FREE))
    return int(model.jnt_bodyid[free[0]])


def run_poses(model: mujoco.MjModel, qpos: np.ndarray, joint_names: tuple[str, ...],
              site_names: tuple[str, ...] = ()) -> RunPoses:
    """Kinematics of the run's compiled ``model`` at each row of ``qpos`` (n, 7 + n_joints): base
    position [m], quaternion (w, x, y, z), joint angles [rad] in ``joint_names`` order; with the
    positions of the sites ``site_names``. Only the robot's geoms are returned (not the ground's)."""
    probe = PoseProbe(model, joint_names, site_names)
    n, g = len(qpos), len(probe.geoms)
    geom_pos, geom_rot = np.empty((n, g, 3)), np.empty((n, g, 3, 3))
    joint_pos, point_pos = np.empty((n, len(joint_names), 3)), np.empty((n, len(site_names), 3))
    com, trunk = np.empty((n, 3)), np.empty((n, 3))
    for i, row in enumerate(qpos):
        probe.at(row)
        geom_pos[i], geom_rot[i], joint_pos[i] = probe.geom_pos_w, probe.geom_rot_w, probe.joint_pos_w
        point_pos[i], com[i], trunk[i] = probe.site_pos_w, probe.com_w, probe.trunk_pos_w
    return RunPoses(probe.shapes, geom_pos, geom_rot, joint_pos, point_pos, com, trunk)
