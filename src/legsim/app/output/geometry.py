"""What the replay, the stability plots and the report derive from a run's time series: the robot's
poses (recomputed by MuJoCo from the logged base pose and joint angles), the whole-robot COM, the
support polygon of the feet in contact, the COM projection's margin against it and the ZMP."""

from dataclasses import dataclass

import numpy as np

from legsim.core.config import Config
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.render.poses import RunPoses, run_poses
from legsim.physics.terrain.surfaces import Terrain, make_terrain
from legsim.robots.quadruped import QuadrupedDescription
from legsim.sim.robots.registry import build_robot
from legsim.task.support import is_stable, support_series

AXES = "xyz"


@dataclass(frozen=True)
class RunGeometry:
    """Per logged row n (finite rows only): ``t`` (n,) [s], ``poses`` (RunPoses), ``foot_pos_w``
    (n, 4, 3) [m], ``foot_force_w`` (n, 4, 3) [N], ``in_contact`` (n, 4) bool, ``hulls`` support
    polygon per row (h, 2) [m], ``margin_m`` (n,), ``stable`` (n,) bool, ``zmp_xy`` (n, 2) [m],
    ``joint_power_W`` (n, 12) τ·q̇ (> 0: the motor drives the joint, < 0: it brakes/regenerates)."""

    t: np.ndarray
    poses: RunPoses
    foot_pos_w: np.ndarray
    foot_force_w: np.ndarray
    in_contact: np.ndarray
    hulls: list[np.ndarray]
    margin_m: np.ndarray
    stable: np.ndarray
    zmp_xy: np.ndarray
    joint_power_W: np.ndarray
    terrain: Terrain
    desc: QuadrupedDescription


def geometry_columns() -> list[str]:
    """The time-series columns that run_geometry, the replay (app/views/replay.py) and the video
    (app/views/video.py) read from a quadruped run's timeseries.parquet."""
    per_joint = [f"{j}_{signal}" for j in JOINT_NAMES for signal in ("q_rad", "qd_radps", "tau_Nm", "qref_rad")]
    per_leg = [f"{leg}_{signal}" for leg in LEGS for signal in ("contact", "foot_force_n_N", *(
        f"foot_{kind}_w_{a}_{unit}" for kind, unit in (("pos", "m"), ("force", "N")) for a in AXES))]
    return ["time_s", *(f"base_pos_w_{a}_m" for a in AXES), *(f"base_quat_q{c}" for c in "wxyz"),
            "base_roll_rad", "base_pitch_rad", *per_joint, *per_leg]


def run_geometry(columns: dict[str, np.ndarray], cfg: Config) -> RunGeometry:
    """Derive the RunGeometry of a run's columns (as in timeseries.parquet) under its config.
    Rows whose base pose or joint angles are not finite (a diverged run's tail) are left out."""
    keep, qpos = qpos_rows(columns)
    desc, terrain, model = robot_model(cfg)
    poses = run_poses(model, qpos)
    feet = np.stack([np.column_stack([columns[f"{leg}_foot_pos_w_{a}_m"] for a in AXES]) for leg in LEGS], 1)[keep]
    forces = np.stack([np.column_stack([columns[f"{leg}_foot_force_w_{a}_N"] for a in AXES]) for leg in LEGS], 1)
    forces = np.nan_to_num(forces[keep])
    contact = np.column_stack([columns[f"{leg}_contact"] for leg in LEGS])[keep] > 0
    hulls, margins, zmp = support_series(feet[..., :2], contact, forces[..., 2], poses.com_w[:, :2])
    power = np.column_stack([columns[f"{j}_tau_Nm"] * columns[f"{j}_qd_radps"] for j in JOINT_NAMES])[keep]
    return RunGeometry(
        np.asarray(columns["time_s"])[keep], poses, feet, forces, contact, hulls, margins, is_stable(margins), zmp,
        np.nan_to_num(power), terrain, desc,
    )  # fmt: skip


def robot_model(cfg: Config):
    """(description, terrain, compiled MjModel) of the run's robot on its terrain: the same model
    the run stepped (robot.source: built-in or imported, sim/robots/registry.py)."""
    terrain = make_terrain(cfg.terrain)
    desc, spec = build_robot(cfg, terrain)
    return desc, terrain, spec.compile()


def qpos_rows(columns: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(keep (rows,) bool: rows with a finite pose, qpos (kept, 19): base position [m], unit
    quaternion (w, x, y, z), joint angles [rad] in JOINT_NAMES order) of a run's columns."""
    qpos = np.column_stack(
        [columns[f"base_pos_w_{a}_m"] for a in AXES]
        + [columns[f"base_quat_q{c}"] for c in "wxyz"]
        + [columns[f"{j}_q_rad"] for j in JOINT_NAMES]
    )
    keep = np.all(np.isfinite(qpos), axis=1)
    qpos = qpos[keep]
    qpos[:, 3:7] /= np.linalg.norm(qpos[:, 3:7], axis=1, keepdims=True)
    return keep, qpos
