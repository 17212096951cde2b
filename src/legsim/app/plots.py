"""PNG plots of a run: trunk motion vs command, attitude, joint tracking, foot forces with contact
state, motor voltage and current against their limits.

Figures are drawn on matplotlib's Agg canvas directly (no pyplot, no interactive backend).
Non-finite samples (a diverged run) are drawn as gaps."""

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from legsim.core.config import Config
from legsim.core.layout import JOINT_KINDS, JOINT_NAMES, LEGS
from legsim.physics.terrain import make_terrain

DPI = 100
STICK, SLIP = 1, 2  # contact modes recorded in <leg>_contact (0 = no contact)
MODE_SHADES = ((STICK, "tab:green", "stick"), (SLIP, "tab:orange", "slip"))  # (mode, colour, label)


def write_plots(folder: Path, columns: dict[str, np.ndarray], cfg: Config) -> list[Path]:
    """Write every figure as ``folder/<name>.png`` (folder created); returns the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    figures = {
        "trunk": _trunk,
        "attitude": _attitude,
        "joints": _joints,
        "feet": _feet,
        "motors": _motors,
    }
    paths = []
    for name, draw in figures.items():
        fig = Figure(figsize=(11, 8))
        FigureCanvasAgg(fig)
        draw(fig, _Signals(columns), cfg)
        fig.subplots_adjust(left=0.08, right=0.98, bottom=0.07, top=0.95, hspace=0.3)
        paths.append(folder / f"{name}.png")
        fig.savefig(paths[-1], dpi=DPI)
    return paths


class _Signals:
    """Column access with non-finite values replaced by NaN; ``t`` is time [s]."""

    def __init__(self, columns: dict[str, np.ndarray]):
        self.columns = columns
        self.t = self["time_s"]

    def __getitem__(self, name: str) -> np.ndarray:
        values = np.asarray(self.columns[name], dtype=float)
        return np.where(np.isfinite(values), values, np.nan)


def _trunk(fig: Figure, s: _Signals, cfg: Config) -> None:
    pos, vel, yaw_rate = fig.subplots(3, 1, sharex=True)
    for axis in "xyz":
        pos.plot(s.t, s[f"base_pos_{axis}_m"], label=axis)
    _label(pos, "trunk position, world [m]")
    yaw = s["base_yaw_rad"]
    vx_w, vy_w = s["base_vel_x_mps"], s["base_vel_y_mps"]
    heading = {"vx": np.cos(yaw) * vx_w + np.sin(yaw) * vy_w, "vy": -np.sin(yaw) * vx_w + np.cos(yaw) * vy_w}
    for name, values in heading.items():
        line = vel.plot(s.t, values, label=name)[0]
        vel.plot(s.t, s[f"command_{name}_mps"], "--", color=line.get_color(), label=f"{name} command")
    _label(vel, "trunk velocity, heading frame [m/s]")
    yaw_rate.plot(s.t, s["base_angvel_z_radps"], label="yaw rate (body z)")
    yaw_rate.plot(s.t, s["command_yaw_rate_radps"], "--", label="command")
    _label(yaw_rate, "yaw rate [rad/s]", xlabel=True)


def _attitude(fig: Figure, s: _Signals, cfg: Config) -> None:
    tilt, yaw = fig.subplots(2, 1, sharex=True)
    for name in ("roll", "pitch"):
        tilt.plot(s.t, np.rad2deg(s[f"base_{name}_rad"]), label=name)
    _label(tilt, "roll, pitch [deg]")
    yaw.plot(s.t, np.rad2deg(s["base_yaw_rad"]), label="yaw")
    _label(yaw, "yaw [deg]", xlabel=True)


def _joints(fig: Figure, s: _Signals, cfg: Config) -> None:
    axes = fig.subplots(len(LEGS), len(JOINT_KINDS), sharex=True)
    for ax, joint in zip(axes.flat, JOINT_NAMES):
        ax.plot(s.t, s[f"{joint}_q_rad"], label="q")
        ax.plot(s.t, s[f"{joint}_qref_rad"], "--", label="q_ref")
        ax.set_title(joint, fontsize="small")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    for ax in axes[:, 0]:
        ax.set_ylabel("[rad]")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")


def _feet(fig: Figure, s: _Signals, cfg: Config) -> None:
    terrain = make_terrain(cfg.terrain.kind, cfg.terrain.slope_deg)
    for ax, leg in zip(fig.subplots(len(LEGS), 1, sharex=True), LEGS):
        force = np.stack([s[f"{leg}_foot_force_{a}_N"] for a in "xyz"], axis=1)
        xy = np.stack([s[f"{leg}_foot_pos_{a}_m"] for a in "xy"], axis=1)
        ax.plot(s.t, np.einsum("ij,ij->i", force, terrain.normal(xy)), color="k", lw=1, label="normal force")
        mode = s[f"{leg}_contact"]
        top = max(float(np.nanmax(np.abs(force), initial=0.0)), 1.0)
        for value, color, label in MODE_SHADES:
            ax.fill_between(s.t, 0, top, where=mode == value, color=color, alpha=0.25, step="post", label=label)
        _label(ax, f"{leg} normal force [N]", xlabel=leg == LEGS[-1], legend=leg == LEGS[0])


def _motors(fig: Figure, s: _Signals, cfg: Config) -> None:
    volts, amps = fig.subplots(2, 1, sharex=True)
    for signal, ax, limit, unit in (
        ("voltage_V", volts, cfg.motor.supply_voltage, "V"),
        ("current_A", amps, cfg.motor.current_limit, "A"),
    ):
        for joint in JOINT_NAMES:
            ax.plot(s.t, s[f"{joint}_{signal}"], lw=0.7)
        for bound in (limit, -limit):
            ax.axhline(bound, color="r", ls="--", lw=1)
        ax.set_ylabel(f"{signal.split('_')[0]} [{unit}]")
        ax.set_title(f"12 motors, limits ±{limit:g} {unit} dashed", fontsize="small")
        ax.grid(alpha=0.3)
    amps.set_xlabel("time [s]")


def _label(ax, ylabel: str, xlabel: bool = False, legend: bool = True) -> None:
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    if legend:
        ax.legend(fontsize="small", loc="upper left", ncols=3)
    if xlabel:
        ax.set_xlabel("time [s]")
