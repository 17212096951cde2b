"""PNG plots of a run of any robot (its layout, core/layout.py, gives the joints and feet): trunk
height and motion vs command, attitude, joint tracking, foot forces with contact state and
friction use, motor voltage, current and torque against their limits.

Figures are drawn on matplotlib's Agg canvas directly (no pyplot, no interactive backend).
Non-finite samples (a diverged run) are drawn as gaps."""

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch

from legsim.app.output.geometry import run_robot
from legsim.core.config import Config
from legsim.core.layout import QUADRUPED, RobotLayout, layout_of
from legsim.physics.contact.layer import SLIP, STICK

DPI = 100
FIGSIZE = (11, 8)  # [in]
SLIP_COLOUR = "tab:orange"
MODE_SHADES = ((STICK, "tab:green", "stick"), (SLIP, SLIP_COLOUR, "slip"))  # (mode, colour, label)
KIND_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red", "tab:purple", "tab:brown")  # by joint kind, in order
VOLTAGE_LIMIT = dict(color="r", ls="--", lw=1)  # line styles of the motor limits
CURRENT_LIMIT = dict(color="m", ls=":", lw=1.3)
PID_LIMIT = dict(color="k", ls="-.", lw=1)
MIN_NORMAL_FOR_FRICTION_N = 5.0  # [N] friction utilisation is drawn only where F_n exceeds this
SHADE_TOP = 0.86  # contact-mode shading fills the axes up to here; the planned-stance bar above it
STANCE_BAR = (0.90, 0.98)  # [axes fraction] planned-stance bar
MARGINS = dict(left=0.08, right=0.98, bottom=0.07, top=0.95, hspace=0.25)  # [figure fraction]
LEGEND_ROW_KINDS = 3  # motors.png: up to this many joint kinds share the legend's row with the limits
LEGEND_RIGHT = 0.83  # right edge of the axes where legends sit outside, on the right


def write_plots(folder: Path, columns: dict[str, np.ndarray], cfg: Config) -> list[Path]:
    """Write every figure as ``folder/<name>.png`` (folder created); returns the paths."""
    figures = {
        "trunk": _trunk,
        "attitude": _attitude,
        "joints": _joints,
        "feet": _feet,
        "motors": _motors,
    }
    return save_figures(folder, figures, Signals(columns), cfg)


def save_figures(folder: Path, figures: dict, *data) -> list[Path]:
    """Draw each figure, ``draw(fig, *data)`` for name -> draw in ``figures``, on its own Agg
    canvas into ``folder/<name>.png`` (folder created); returns the paths."""
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name, draw in figures.items():
        fig = Figure(figsize=FIGSIZE)  # margins set per figure: constrained layout doubles the time
        FigureCanvasAgg(fig)
        draw(fig, *data)
        paths.append(folder / f"{name}.png")
        fig.savefig(paths[-1], dpi=DPI)
    return paths


class Signals:
    """Column access with non-finite values replaced by NaN; ``t`` is time [s]."""

    def __init__(self, columns: dict[str, np.ndarray]):
        self.columns = columns
        self.t = self["time_s"]

    def __getitem__(self, name: str) -> np.ndarray:
        values = np.asarray(self.columns[name], dtype=float)
        return np.where(np.isfinite(values), values, np.nan)


def _trunk(fig: Figure, s: Signals, cfg: Config) -> None:
    margins = MARGINS | dict(left=0.09, right=LEGEND_RIGHT, hspace=0.35)
    grid = fig.add_gridspec(4, 1, height_ratios=(1, 1, 1, 1.1), **margins)
    height = fig.add_subplot(grid[0])
    vel = fig.add_subplot(grid[1], sharex=height)
    yaw_rate = fig.add_subplot(grid[2], sharex=height)
    track = fig.add_subplot(grid[3])
    x, y = s["base_pos_w_x_m"], s["base_pos_w_y_m"]
    height.plot(s.t, s["base_height_m"], label="trunk centre")
    if layout_of(cfg.robot.source) is QUADRUPED:  # the biped's walker commands its COM height, not the trunk's
        body_height = cfg.gait.body_height
        height.axhline(body_height, color="k", ls="--", lw=1, label=f"command {body_height:g} m")
    _label(height, "height above ground [m]")
    yaw = s["base_yaw_rad"]
    vx_w, vy_w = s["base_vel_w_x_mps"], s["base_vel_w_y_mps"]
    heading = {"vx": np.cos(yaw) * vx_w + np.sin(yaw) * vy_w, "vy": -np.sin(yaw) * vx_w + np.cos(yaw) * vy_w}
    for name, values in heading.items():
        line = vel.plot(s.t, values, lw=1, label=name)[0]
        vel.plot(s.t, s[f"command_{name}_mps"], "--", color=line.get_color(), label=f"{name} command")
    _label(vel, "velocity [m/s]\n(heading frame)")
    yaw_rate.plot(s.t, s["base_angvel_b_z_radps"], lw=1, label="yaw rate (body z)")
    yaw_rate.plot(s.t, s["command_yaw_rate_radps"], "--", label="command")
    _label(yaw_rate, "yaw rate [rad/s]", xlabel=True)
    track.plot(x, y, color="tab:purple", lw=1, label="ground track\n(trunk centre)")
    finite = np.flatnonzero(np.isfinite(x) & np.isfinite(y))
    if finite.size:
        track.plot(x[finite[0]], y[finite[0]], "o", color="k", ms=5, label="start")
        end = finite[-1]
        track.plot(x[end], y[end], "s", color="k", ms=5, label=f"end (t = {s.t[end]:.2f} s)")
    _label(track, "y, world [m]")
    track.set_xlabel("x, world [m]   (ground track: x and y not to the same scale)")


def _attitude(fig: Figure, s: Signals, cfg: Config) -> None:
    tilt, yaw = fig.subplots(2, 1, sharex=True, gridspec_kw=MARGINS | dict(right=LEGEND_RIGHT))
    for name in ("roll", "pitch"):
        tilt.plot(s.t, np.rad2deg(s[f"base_{name}_rad"]), label=name)
    _label(tilt, "roll, pitch [deg]")
    yaw.plot(s.t, np.rad2deg(s["base_yaw_rad"]), label="yaw")
    _label(yaw, "yaw [deg]", xlabel=True)


def joint_grid(fig: Figure, layout: RobotLayout, hspace: float) -> tuple[np.ndarray, list[str]]:
    """One axes per joint: (axes (rows, columns), the joint of each in axes.flat order). A row per
    leg and a column per joint kind, or a row per kind and a column per leg when the legs are
    fewer than the kinds (the biped's two legs of six joints: left and right side by side)."""
    legs, kinds = layout.legs, layout.joint_kinds
    by_kind = len(legs) < len(kinds)
    shape = (len(kinds), len(legs)) if by_kind else (len(legs), len(kinds))
    joints = [f"{leg}_{kind}" for kind in kinds for leg in legs] if by_kind else list(layout.joint_names)
    margins = MARGINS | (dict(hspace=hspace + 0.25, left=0.1) if by_kind else dict(hspace=hspace))
    return fig.subplots(*shape, sharex=True, gridspec_kw=margins), joints


def _joints(fig: Figure, s: Signals, cfg: Config) -> None:
    axes, joints = joint_grid(fig, layout_of(cfg.robot.source), hspace=0.35)
    for ax, joint in zip(axes.flat, joints):
        ax.plot(s.t, s[f"{joint}_q_rad"], label="q")
        ax.plot(s.t, s[f"{joint}_qref_rad"], "--", label="q_ref")
        ax.set_title(joint, fontsize="small")
        ax.grid(alpha=0.3)
    axes[0, 0].legend(fontsize="small")
    for ax in axes[:, 0]:
        ax.set_ylabel("[rad]")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")


def _feet(fig: Figure, s: Signals, cfg: Config) -> None:
    """Per foot: normal force with contact mode and planned stance; friction utilisation |F_t|/F_n."""
    legs = layout_of(cfg.robot.source).legs
    axes = fig.subplots(len(legs), 2, sharex=True, gridspec_kw=MARGINS | dict(top=0.92, wspace=0.2))
    mu_s, mu_d = cfg.contact.mu_static, cfg.contact.mu_dynamic
    for (force_ax, friction_ax), leg in zip(axes, legs):
        normal = s[f"{leg}_foot_force_n_N"]
        force_sq = sum(s[f"{leg}_foot_force_w_{a}_N"] ** 2 for a in "xyz")
        mode = s[f"{leg}_contact"]
        planned = s[f"{leg}_stance_planned"] > 0.5
        for ax in (force_ax, friction_ax):
            _shade_modes(ax, s.t, mode)
        force_ax.plot(s.t, normal, color="k", lw=1)
        slip = mode == SLIP  # often single samples, too short to see as shading: marked as dots
        force_ax.plot(s.t[slip], normal[slip], "o", ms=3, color=SLIP_COLOUR)
        force_ax.fill_between(
            s.t, *STANCE_BAR, where=_during(planned), step="post", color="tab:blue", lw=0,
            transform=force_ax.get_xaxis_transform(),
        )  # fmt: skip
        top = float(np.nanmax(normal, initial=0.0))
        force_ax.set_ylim(min(0.0, float(np.nanmin(normal, initial=0.0))), max(top, 1.0) / (SHADE_TOP - 0.02))
        force_ax.set_ylabel(f"{leg} F_n [N]")
        force_ax.grid(alpha=0.3)

        loaded = normal > MIN_NORMAL_FOR_FRICTION_N
        tangential = np.sqrt(np.maximum(force_sq - normal**2, 0.0))
        ratio = np.where(loaded, tangential / np.where(loaded, normal, 1.0), np.nan)
        friction_ax.plot(s.t, ratio, color="k", lw=1)
        friction_ax.plot(s.t[slip], ratio[slip], "o", ms=3, color=SLIP_COLOUR)
        friction_ax.axhline(mu_s, color="r", ls="--", lw=1)
        friction_ax.axhline(mu_d, color="r", ls=":", lw=1)
        friction_ax.set_ylim(0.0, 1.15 * max(mu_s, float(np.nanmax(ratio, initial=0.0)), 1e-3) / SHADE_TOP)
        friction_ax.set_ylabel(f"{leg} |F_t|/F_n [-]")
        friction_ax.grid(alpha=0.3)
    axes[0, 0].set_title("normal force; bar on top: planned stance", fontsize="small")
    axes[0, 1].set_title(
        f"friction utilisation |F_t|/F_n where F_n > {MIN_NORMAL_FOR_FRICTION_N:g} N", fontsize="small"
    )
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
    handles = [Line2D([], [], color="k", lw=1, label="F_n, |F_t|/F_n")]
    handles += [Patch(color="tab:blue", label="planned stance")]
    handles += [Patch(color=color, alpha=0.25, label=f"contact: {label}") for _, color, label in MODE_SHADES]
    handles += [Line2D([], [], color=SLIP_COLOUR, ls="", marker="o", ms=3, label="slip sample")]
    handles += [Line2D([], [], color="r", ls="--", lw=1, label=f"μs = {mu_s:g}")]
    handles += [Line2D([], [], color="r", ls=":", lw=1, label=f"μd = {mu_d:g}")]
    fig.legend(handles=handles, loc="upper center", ncols=len(handles), fontsize="small")


def _shade_modes(ax, t: np.ndarray, mode: np.ndarray) -> None:
    """Stick / slip intervals as background shading (bottom SHADE_TOP of the axes)."""
    for value, color, _ in MODE_SHADES:
        ax.fill_between(
            t, 0, SHADE_TOP, where=_during(mode == value), step="post", color=color, alpha=0.25, lw=0,
            transform=ax.get_xaxis_transform(),
        )  # fmt: skip


def _motors(fig: Figure, s: Signals, cfg: Config) -> None:
    """Voltage, current and delivered torque of every motor over time (coloured by joint kind)
    against their limits, and every joint's operating points in the torque-speed plane with the
    motor's voltage- and current-limited boundary (the robot's own motor, sim/robots/). Line styles:
    VOLTAGE_LIMIT for the supply, CURRENT_LIMIT for ±I_max and the peak torque Kt·N·I_max, PID_LIMIT
    for a set PID torque limit."""
    layout = layout_of(cfg.robot.source)
    m = run_robot(cfg)[0].motor(cfg)
    gear, colours = m.gear_ratio, dict(zip(layout.joint_kinds, KIND_COLOURS))
    kind_of = dict(zip(layout.joint_names, layout.joint_kinds * len(layout.legs)))
    peak_torque = m.kt * gear * m.current_limit
    pid_limit = cfg.control.torque_limit
    one_row = len(colours) <= LEGEND_ROW_KINDS  # the legend: kinds and limits in one row, else a row each
    margins = MARGINS | dict(top=0.92 if one_row else 0.88, wspace=0.22, hspace=0.3)
    grid = fig.add_gridspec(3, 2, width_ratios=(1.6, 1), **margins)
    volts = fig.add_subplot(grid[0, 0])
    amps = fig.add_subplot(grid[1, 0], sharex=volts)
    torque = fig.add_subplot(grid[2, 0], sharex=volts)
    plane = fig.add_subplot(grid[:, 1])
    torque_limit, torque_style = (peak_torque, CURRENT_LIMIT) if pid_limit is None else (pid_limit, PID_LIMIT)
    for signal, ax, limit, style, ylabel in (
        ("voltage_V", volts, m.supply_voltage, VOLTAGE_LIMIT, "voltage [V]"),
        ("current_A", amps, m.current_limit, CURRENT_LIMIT, "current [A]"),
        ("tau_Nm", torque, torque_limit, torque_style, "delivered torque [N·m]"),
    ):
        for joint in layout.joint_names:
            ax.plot(s.t, s[f"{joint}_{signal}"], lw=0.6, alpha=0.8, color=colours[kind_of[joint]])
        for bound in (limit, -limit):
            ax.axhline(bound, **style)
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    torque.set_xlabel("time [s]")

    speeds, torques = [], []
    for kind, colour in colours.items():
        joints = [f"{leg}_{kind}" for leg in layout.legs]
        speeds.append(np.concatenate([s[f"{j}_qd_radps"] for j in joints]))
        torques.append(np.concatenate([s[f"{j}_tau_Nm"] for j in joints]))
        plane.plot(speeds[-1], torques[-1], ".", ms=1.5, alpha=0.5, color=colour)
    w_max = 1.1 * max(float(np.nanmax(np.abs(np.concatenate(speeds)), initial=0.0)), 1.0)
    tau_max = 1.1 * max(float(np.nanmax(np.abs(np.concatenate(torques)), initial=0.0)), peak_torque)
    omega = np.array([-w_max, w_max])
    for sign in (1.0, -1.0):  # τ = Kt·N·(±V − Ke·N·ω)/R: straight lines in ω, clipped by the axes
        voltage_limited = m.kt * gear * (sign * m.supply_voltage - m.ke * gear * omega) / m.resistance
        plane.plot(omega, voltage_limited, **VOLTAGE_LIMIT)
        plane.axhline(sign * peak_torque, **CURRENT_LIMIT)
        if pid_limit is not None:
            plane.axhline(sign * pid_limit, **PID_LIMIT)
    plane.set_xlim(-w_max, w_max)
    plane.set_ylim(-tau_max, tau_max)
    plane.set_xlabel("joint speed q̇ [rad/s]")
    plane.set_ylabel("delivered joint torque [N·m]")
    plane.set_title("torque–speed operating points, all joints", fontsize="small")
    plane.grid(alpha=0.3)

    handles = [Line2D([], [], color=c, lw=2, label=kind) for kind, c in colours.items()]
    voltage_label = f"supply ±{m.supply_voltage:g} V; τ = Kt·N·(±V − Ke·N·q̇)/R"
    current_label = f"±{m.current_limit:g} A; ±Kt·N·I_max = ±{peak_torque:.3g} N·m"
    handles += [Line2D([], [], label=voltage_label, **VOLTAGE_LIMIT)]
    handles += [Line2D([], [], label=current_label, **CURRENT_LIMIT)]
    if pid_limit is not None:
        handles += [Line2D([], [], label=f"control.torque_limit ±{pid_limit:g} N·m", **PID_LIMIT)]
    fig.legend(handles=handles, loc="upper center", ncols=len(handles) if one_row else len(colours), fontsize="small")


def _label(ax, ylabel: str, xlabel: bool = False) -> None:
    """y label, grid and a legend outside the axes on the right (never over the traces)."""
    ax.set_ylabel(ylabel)
    ax.grid(alpha=0.3)
    ax.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if xlabel:
        ax.set_xlabel("time [s]")


def _during(mask: np.ndarray) -> np.ndarray:
    """``where`` for ``fill_between(step="post")``: a sample true at t_i fills [t_i, t_i+1], so a
    one-sample interval shows too."""
    mask = np.asarray(mask, dtype=bool)
    return mask | np.concatenate(([False], mask[:-1]))
