"""A run folder as an MCAP file with Foxglove schemas (``legsim export mcap RUN``), through the
foxglove-sdk: it opens in Foxglove with docs/foxglove-layout.json.

Channels, one message per logged row (200 Hz) unless said, log time = simulated time [ns]:

| topic | schema | content |
| --- | --- | --- |
| ``/tf`` | foxglove.FrameTransforms | world → trunk (the logged pose), then each body from its parent (MuJoCo's kinematics at the logged joint angles) |
| ``/joint_states`` | foxglove.JointStates | per joint: q [rad], q̇ [rad/s], τ [N·m] (the joint torque) |
| ``/imu`` | JSON ``legsim.Imu`` | gyro [rad/s] and specific force [m/s²] as the IMU bus delivered them, trunk frame |
| ``/scene`` | foxglove.SceneUpdate | first message: the terrain (triangles, frame ``world``) and the robot's geoms (locked to their body frames); then the foot forces as arrows (``FORCE_ARROW_M_PER_N``), one per foot in contact |

Metadata records: ``summary`` (every summary.json key, its value as JSON text) and ``config``
(config.toml's text)."""

import json
from pathlib import Path

import mujoco
import numpy as np

from legsim.app.output.geometry import AXES, geometry_columns, qpos_rows, robot_model
from legsim.app.output.run_folder import run_config
from legsim.app.output.views import read_run
from legsim.app.views.replay import TERRAIN_MARGIN_M, terrain_grid
from legsim.core.errors import LegsimInputError
from legsim.core.layout import layout_of
from legsim.core.optional import require
from legsim.physics.render.poses import root_body

FORCE_ARROW_M_PER_N = 0.005  # [m/N] arrow length per newton of contact force
IMU_COLUMNS = [f"imu_{kind}_b_{a}_{unit}" for kind, unit in (("gyro", "radps"), ("accel", "mps2")) for a in AXES]
IMU_SCHEMA = {"type": "object", "title": "legsim.Imu", "properties": {
    "timestamp": {"type": "object", "properties": {"sec": {"type": "integer"}, "nsec": {"type": "integer"}}},
    "frame_id": {"type": "string"},
    "angular_velocity_radps": {"type": "object", "properties": {a: {"type": "number"} for a in AXES}},
    "specific_force_mps2": {"type": "object", "properties": {a: {"type": "number"} for a in AXES}}}}  # fmt: skip
TOPICS = ("/tf", "/joint_states", "/imu", "/scene")
WORLD = "world"


def export_mcap(run: Path, out: Path) -> Path:
    """Write ``run`` as the MCAP file ``out`` (through a temporary file: nothing half-written);
    returns ``out``. A LegsimInputError when ``run`` is not a run folder or ``out`` cannot be written."""
    foxglove = require("foxglove", "foxglove-sdk", "foxglove", "legsim export mcap")
    cfg = run_config(run)
    layout = layout_of(cfg.robot.source)
    columns, summary = read_run(run, [*geometry_columns(layout), *IMU_COLUMNS])
    keep, qpos = qpos_rows(columns, layout.joint_names)
    if not keep.any():
        raise LegsimInputError(f"RUN {str(run)!r}: the time series has no finite rows to export")
    if out.exists() and out.is_dir():
        raise LegsimInputError(f"--out {str(out)!r}: is a folder, expected a .mcap file path")
    robot, terrain, model = robot_model(cfg)
    tmp = out.with_name(f".{out.name}.tmp")
    tmp.unlink(missing_ok=True)
    try:
        context = foxglove.Context()
        with foxglove.open_mcap(tmp, context=context) as writer:
            _write(foxglove, context, model, layout, terrain, columns, keep, qpos)
            writer.write_metadata("summary", {k: json.dumps(v) for k, v in summary.items()})
            writer.write_metadata("config", {"config.toml": (run / "config.toml").read_text(encoding="utf-8")})
        return tmp.replace(out)
    except OSError as err:
        raise LegsimInputError(f"--out {str(out)!r}: cannot write ({err.strerror or err})") from None
    finally:
        tmp.unlink(missing_ok=True)


def _write(foxglove, context, model, layout, terrain, columns, keep, qpos) -> None:
    """Every message, row by row (finite rows only)."""
    from foxglove import channels, messages

    tf = channels.FrameTransformsChannel("/tf", context=context)
    joints = channels.JointStatesChannel("/joint_states", context=context)
    scene = channels.SceneUpdateChannel("/scene", context=context)
    imu = foxglove.Channel("/imu", schema=IMU_SCHEMA, message_encoding="json", context=context)
    t_ns = np.round(np.asarray(columns["time_s"])[keep] * 1e9).astype(np.int64)
    names = [model.body(b).name for b in range(model.nbody)]
    data = mujoco.MjData(model)
    joint_ids = [model.joint(name).id for name in layout.joint_names]
    qpos_adr = np.concatenate([np.arange(7), model.jnt_qposadr[joint_ids]])
    rows = {name: np.asarray(columns[name])[keep] for name in columns}
    scene.log(messages.SceneUpdate(entities=[_terrain_entity(messages, terrain, qpos[:, :2]),
                                             *_robot_entities(messages, model, names)]), log_time=int(t_ns[0]))
    for i, stamp_ns in enumerate(t_ns):
        stamp = messages.Timestamp(sec=int(stamp_ns // 10**9), nsec=int(stamp_ns % 10**9))
        data.qpos[qpos_adr] = qpos[i]
        mujoco.mj_kinematics(model, data)
        tf.log(messages.FrameTransforms(transforms=_transforms(messages, model, data, names, stamp)), log_time=int(stamp_ns))
        joints.log(messages.JointStates(timestamp=stamp, joints=[
            messages.JointState(name=j, position=float(rows[f"{j}_q_rad"][i]), velocity=float(rows[f"{j}_qd_radps"][i]),
                                effort=float(rows[f"{j}_tau_Nm"][i])) for j in layout.joint_names]),
                   log_time=int(stamp_ns))  # fmt: skip
        gyro, accel = ({a: float(rows[f"imu_{k}_b_{a}_{u}"][i]) for a in AXES} for k, u in (("gyro", "radps"), ("accel", "mps2")))
        imu.log({"timestamp": {"sec": stamp.sec, "nsec": stamp.nsec}, "frame_id": names[root_body(model)],
                 "angular_velocity_radps": gyro, "specific_force_mps2": accel}, log_time=int(stamp_ns))
        scene.log(messages.SceneUpdate(entities=[_force_entity(messages, layout, rows, i, stamp)]), log_time=int(stamp_ns))


def _transforms(messages, model, data, names, stamp) -> list:
    """world → trunk, then parent → child for every other body of the robot (MuJoCo's
    positions and orientations made relative to the parent's)."""
    out = []
    for b in range(1, model.nbody):
        parent = int(model.body_parentid[b])
        pos, quat = data.xpos[b], data.xquat[b]
        if parent != 0:
            parent_rot = data.xmat[parent].reshape(3, 3)
            pos = parent_rot.T @ (data.xpos[b] - data.xpos[parent])
            inverse, quat = np.empty(4), np.empty(4)
            mujoco.mju_negQuat(inverse, data.xquat[parent])
            mujoco.mju_mulQuat(quat, inverse, data.xquat[b])
        out.append(messages.FrameTransform(
            timestamp=stamp, parent_frame_id=WORLD if parent == 0 else names[parent], child_frame_id=names[b],
            translation=messages.Vector3(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
            rotation=messages.Quaternion(w=float(quat[0]), x=float(quat[1]), y=float(quat[2]), z=float(quat[3]))))
    return out


def _pose(messages, pos, quat_wxyz):
    return messages.Pose(position=messages.Vector3(x=float(pos[0]), y=float(pos[1]), z=float(pos[2])),
                         orientation=messages.Quaternion(w=float(quat_wxyz[0]), x=float(quat_wxyz[1]),
                                                         y=float(quat_wxyz[2]), z=float(quat_wxyz[3])))  # fmt: skip


def _terrain_entity(messages, terrain, track_xy: np.ndarray):
    """The ground around the trunk's track (the replay's grid) as a triangle list, frame world."""
    x, y, z = terrain_grid(terrain, track_xy.min(axis=0) - TERRAIN_MARGIN_M, track_xy.max(axis=0) + TERRAIN_MARGIN_M)
    nx = len(x)
    points = [messages.Point3(x=float(xi), y=float(yj), z=float(z[j, i])) for j, yj in enumerate(y) for i, xi in enumerate(x)]
    indices = []
    for j in range(len(y) - 1):
        for i in range(nx - 1):
            a, b, c, d = j * nx + i, j * nx + i + 1, (j + 1) * nx + i, (j + 1) * nx + i + 1
            indices += [a, b, d, a, d, c]
    grey = messages.Color(r=0.55, g=0.55, b=0.5, a=1.0)
    return messages.SceneEntity(frame_id=WORLD, id="terrain", triangles=[messages.TriangleListPrimitive(
        pose=_pose(messages, (0, 0, 0), (1, 0, 0, 0)), points=points, color=grey, indices=indices)])


def _robot_entities(messages, model, names) -> list:
    """One entity per robot geom (boxes, spheres, capsules and cylinders as cylinders), locked to
    its body's frame."""
    entities = []
    for g in range(model.ngeom):
        body, kind = int(model.geom_bodyid[g]), int(model.geom_type[g])
        if body == 0:
            continue
        size, rgba = model.geom_size[g], model.geom_rgba[g]
        pose = _pose(messages, model.geom_pos[g], model.geom_quat[g])
        color = messages.Color(r=float(rgba[0]), g=float(rgba[1]), b=float(rgba[2]), a=float(rgba[3]))
        shapes = {}
        if kind == int(mujoco.mjtGeom.mjGEOM_BOX):
            shapes["cubes"] = [messages.CubePrimitive(pose=pose, size=messages.Vector3(
                x=2 * float(size[0]), y=2 * float(size[1]), z=2 * float(size[2])), color=color)]
        elif kind == int(mujoco.mjtGeom.mjGEOM_SPHERE):
            d = 2 * float(size[0])
            shapes["spheres"] = [messages.SpherePrimitive(pose=pose, size=messages.Vector3(x=d, y=d, z=d), color=color)]
        elif kind in (int(mujoco.mjtGeom.mjGEOM_CAPSULE), int(mujoco.mjtGeom.mjGEOM_CYLINDER)):
            d, length = 2 * float(size[0]), 2 * float(size[1]) + (2 * float(size[0]) if kind == int(mujoco.mjtGeom.mjGEOM_CAPSULE) else 0.0)
            shapes["cylinders"] = [messages.CylinderPrimitive(pose=pose, size=messages.Vector3(x=d, y=d, z=length),
                                                              bottom_scale=1.0, top_scale=1.0, color=color)]
        else:
            continue
        entities.append(messages.SceneEntity(frame_id=names[body], id=f"geom{g}", frame_locked=True, **shapes))
    return entities


def _force_entity(messages, layout, rows, i: int, stamp):
    """The contact force on each loaded foot as an arrow from the foot centre, world frame."""
    arrows = []
    for leg in layout.legs:
        force = np.array([rows[f"{leg}_foot_force_w_{a}_N"][i] for a in AXES])
        magnitude = float(np.linalg.norm(force))
        if not (rows[f"{leg}_contact"][i] > 0 and np.isfinite(magnitude) and magnitude > 0):
            continue
        foot = [rows[f"{leg}_foot_pos_w_{a}_m"][i] for a in AXES]
        quat = _x_to(force / magnitude)
        arrows.append(messages.ArrowPrimitive(pose=_pose(messages, foot, quat), shaft_length=FORCE_ARROW_M_PER_N * magnitude,
                                              shaft_diameter=0.01, head_length=0.03, head_diameter=0.025,
                                              color=messages.Color(r=0.9, g=0.3, b=0.1, a=1.0)))  # fmt: skip
    return messages.SceneEntity(timestamp=stamp, frame_id=WORLD, id="foot_forces", arrows=arrows)


def _x_to(direction: np.ndarray) -> np.ndarray:
    """(4,) w, x, y, z: the shortest rotation taking the x axis onto the unit ``direction``."""
    x = np.array([1.0, 0.0, 0.0])
    axis = np.cross(x, direction)
    quat = np.array([1.0 + float(x @ direction), *axis])
    if quat[0] < 1e-9:  # opposite: half a turn about z
        return np.array([0.0, 0.0, 0.0, 1.0])
    return quat / np.linalg.norm(quat)
