"""Offscreen frames of a logged run with MuJoCo's renderer: the run's model (rebuilt from its config), set
to each logged pose, the foot contact forces drawn as arrows (length ∝ force), a camera that
follows the trunk.

The GL backend is chosen by MUJOCO_GL when mujoco is first imported: run this in a process whose
environment names it (app/views/video.py starts one per backend)."""

from typing import Iterator

import mujoco
import numpy as np

ARROW_RGBA = np.array([0.9, 0.15, 0.1, 1.0], dtype=np.float32)
ARROW_WIDTH_M = 0.025  # wider than a shank: a standing leg's arrow runs up along it
MIN_ARROW_N = 1.0  # [N] smaller forces get no arrow
HEADLIGHT = dict(ambient=(0.35, 0.35, 0.35), diffuse=(0.6, 0.6, 0.6))
CAMERA = dict(distance=1.6, azimuth=135.0, elevation=-20.0)  # [m], [deg], [deg]


def render_frames(
    model: mujoco.MjModel, joint_names: tuple[str, ...], qpos: np.ndarray, feet_w: np.ndarray, forces_w: np.ndarray,
    arrow_m_per_N: float, width: int, height: int,
) -> Iterator[np.ndarray]:
    """Yield one (height, width, 3) uint8 image of the run's compiled ``model`` (its offscreen
    buffer is resized) per row of qpos (n, 7 + n_joints): base position [m], quaternion (w, x, y,
    z), joint angles [rad] in ``joint_names`` order (the robot's layout); feet_w (n, n_feet, 3) [m]
    and forces_w (n, n_feet, 3) [N] are drawn as arrows from each foot. Raises mujoco.FatalError
    (or the GL backend's error) when no offscreen context can be made."""  # fmt: skip
    model.vis.global_.offwidth, model.vis.global_.offheight = max(width, 640), max(height, 480)
    model.vis.headlight.ambient[:] = HEADLIGHT["ambient"]
    model.vis.headlight.diffuse[:] = HEADLIGHT["diffuse"]
    data = mujoco.MjData(model)
    joints = model.jnt_qposadr[[model.joint(j).id for j in joint_names]]
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.distance, camera.azimuth, camera.elevation = CAMERA["distance"], CAMERA["azimuth"], CAMERA["elevation"]
    with mujoco.Renderer(model, height, width) as renderer:
        for row, feet, forces in zip(qpos, feet_w, forces_w):
            data.qpos[:7], data.qpos[joints] = row[:7], row[7:]
            mujoco.mj_kinematics(model, data)
            camera.lookat[:] = row[:3]  # follow the trunk
            renderer.update_scene(data, camera)
            _add_arrows(renderer.scene, feet, forces, arrow_m_per_N)
            yield renderer.render()


def _add_arrows(scene: mujoco.MjvScene, feet: np.ndarray, forces: np.ndarray, m_per_N: float) -> None:
    """An arrow geom from each foot along its force, into the scene's free geom slots."""
    for start, force in zip(feet, forces):
        if np.linalg.norm(force) < MIN_ARROW_N or scene.ngeom >= scene.maxgeom:
            continue
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(), ARROW_RGBA)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_ARROW, ARROW_WIDTH_M, start, start + m_per_N * force)
        scene.ngeom += 1
