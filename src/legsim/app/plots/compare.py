"""Overlay plots of a controller comparison: one colour per controller on a shared time axis."""

from functools import partial
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

DPI = 100
FIGSIZE = (11, 8)  # [in]


def write_overlay_plots(folder: Path, runs: dict[str, dict[str, np.ndarray]], joints: tuple[str, ...]) -> list[Path]:
    """runs: controller name -> recorded columns; joints: those joints.png follows (the robot's,
    app/output/tracked_joints.py). Writes motion.png and joints.png."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in (("motion", _motion), ("joints", partial(_joints, joints=joints))):
        fig = Figure(figsize=FIGSIZE)
        FigureCanvasAgg(fig)
        draw(fig, {k: v for k, v in runs.items() if v and len(v["time_s"])})
        paths.append(folder / f"{name}.png")
        fig.savefig(paths[-1], dpi=DPI)
    return paths


def _motion(fig: Figure, runs: dict) -> None:
    """Forward speed vs command, roll, pitch and trunk height."""
    axes = fig.subplots(4, 1, sharex=True)
    panels = (
        ("base_vel_w_x_mps", 1.0, "forward speed [m/s]"),
        ("base_roll_rad", np.rad2deg(1.0), "roll [deg]"),
        ("base_pitch_rad", np.rad2deg(1.0), "pitch [deg]"),
        ("base_height_m", 1.0, "trunk height [m]"),
    )
    for ax, (column, scale, label) in zip(axes, panels):
        for controller, c in runs.items():
            ax.plot(c["time_s"], scale * c[column], lw=0.8, label=controller)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    if runs:
        first = next(iter(runs.values()))
        axes[0].plot(first["time_s"], first["command_vx_mps"], "k--", lw=1, label="command")
    axes[0].legend(loc="upper left", ncols=len(runs) + 1, fontsize="small")
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("trunk motion by controller")


def _joints(fig: Figure, runs: dict, joints: tuple[str, ...]) -> None:
    """Tracking error and torque command of ``joints`` (the first leg's hip pitch and knee)."""
    axes = fig.subplots(2, len(joints), sharex=True, squeeze=False)
    for col, joint in enumerate(joints):
        for controller, c in runs.items():
            axes[0, col].plot(c["time_s"], c[f"{joint}_qref_rad"] - c[f"{joint}_q_rad"], lw=0.7, label=controller)
            axes[1, col].plot(c["time_s"], c[f"{joint}_tau_cmd_Nm"], lw=0.7, label=controller)
        axes[0, col].set_title(joint)
        axes[0, col].set_ylabel("q_ref − q [rad]")
        axes[1, col].set_ylabel("τ_cmd [N·m]")
        axes[1, col].set_xlabel("time [s]")
        for ax in axes[:, col]:
            ax.grid(alpha=0.3)
    axes[0, 0].legend(loc="upper left", fontsize="small")
    fig.suptitle("joint tracking error and torque command")
