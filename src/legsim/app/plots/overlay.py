"""Logged against simulated (legsim replay-log, legsim calibrate): per joint angle, the trunk
attitude, the foot normal forces where logged. Each record: column name -> (n,) on its own time
``time_s`` [s]."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from legsim.app.plots.run import MARGINS, save_figures
from legsim.core.layout import RobotLayout

LOGGED = dict(color="k", lw=1.0, label="logged")
SIMULATED = dict(color="tab:red", lw=1.0, ls="--", label="simulated")


def write_overlays(folder: Path, simulated: dict[str, np.ndarray], logged: dict[str, np.ndarray],
                   layout: RobotLayout) -> list[Path]:
    """overlay_joints.png, overlay_attitude.png and (forces logged) overlay_feet.png in ``folder``."""
    figures = {"overlay_joints": _joints}
    if all(n in logged for n in ("base_roll_rad", "base_pitch_rad")):
        figures["overlay_attitude"] = _attitude
    if all(f"{leg}_foot_force_n_N" in logged for leg in layout.legs):
        figures["overlay_feet"] = _feet
    return save_figures(folder, figures, simulated, logged, layout)


def _pair(ax, simulated, logged, name: str, scale: float = 1.0) -> None:
    ax.plot(logged["time_s"], scale * logged[name], **LOGGED)
    ax.plot(simulated["time_s"], scale * simulated[name], **SIMULATED)
    ax.grid(alpha=0.3)


def _joints(fig: Figure, simulated, logged, layout: RobotLayout) -> None:
    kinds, legs = layout.joint_kinds, layout.legs
    axes = fig.subplots(len(kinds), len(legs), sharex=True, squeeze=False)
    fig.subplots_adjust(**MARGINS)
    for i, kind in enumerate(kinds):
        for k, leg in enumerate(legs):
            ax = axes[i][k]
            _pair(ax, simulated, logged, f"{leg}_{kind}_q_rad")
            ax.set_title(f"{leg}_{kind} [rad]", fontsize=8)
            ax.tick_params(labelsize=7)
    axes[0][0].legend(fontsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("time [s]", fontsize=8)
    fig.suptitle("joint angles: logged vs simulated")


def _attitude(fig: Figure, simulated, logged, layout: RobotLayout) -> None:
    axes = fig.subplots(2, 1, sharex=True)
    fig.subplots_adjust(**MARGINS)
    for ax, name in zip(axes, ("base_roll_rad", "base_pitch_rad")):
        _pair(ax, simulated, logged, name, np.degrees(1.0))
        ax.set_ylabel(name.split("_")[1] + " [deg]")
    axes[0].legend()
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("trunk attitude: logged vs simulated")


def _feet(fig: Figure, simulated, logged, layout: RobotLayout) -> None:
    axes = fig.subplots(len(layout.legs), 1, sharex=True)
    fig.subplots_adjust(**MARGINS)
    for ax, leg in zip(axes, layout.legs):
        _pair(ax, simulated, logged, f"{leg}_foot_force_n_N")
        ax.set_ylabel(f"{leg} F_n [N]")
    axes[0].legend()
    axes[-1].set_xlabel("time [s]")
    fig.suptitle("foot normal forces: logged vs simulated")
