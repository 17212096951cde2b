"""PNG plots of a biped run (sim/recorder.py's columns of the biped's layout): the ZMP and COM
against their references, the stability state (the measured ZMP's margin inside the support
polygon) with the feet's vertical loads, and the torso's motion and attitude.

Single support (one foot carrying less than LOADED_FOOT_N) is shaded on every time axis."""

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from legsim.app.plots.run import MARGINS, Signals, save_figures
from legsim.core.config import Config
from legsim.core.constants import GRAVITY
from legsim.sim.metrics import INSIDE_MARGIN_M
from legsim.sim.recorder import LOADED_FOOT_N
from legsim.sim.robots.biped import walk_params

SINGLE_SHADE = dict(color="0.85", lw=0)  # single-support intervals


def write_biped_plots(folder: Path, columns: dict[str, np.ndarray], cfg: Config) -> list[Path]:
    """Write plots/{zmp,stability,torso}.png into ``folder`` (created); returns the paths."""
    return save_figures(folder, {"zmp": _zmp, "stability": _stability, "torso": _torso}, Signals(columns), cfg)


def _single_support(s: Signals) -> np.ndarray:
    """(T,) bool: exactly one foot loaded above LOADED_FOOT_N."""
    return (s["L_foot_force_w_z_N"] > LOADED_FOOT_N) != (s["R_foot_force_w_z_N"] > LOADED_FOOT_N)


def _shade(ax, s: Signals, where: np.ndarray) -> None:
    ax.fill_between(s.t, 0, 1, where=where, transform=ax.get_xaxis_transform(), **SINGLE_SHADE)


def _zmp(fig: Figure, s: Signals, cfg: Config) -> None:
    axes = fig.subplots(2, 1, sharex=True, gridspec_kw=MARGINS)
    single = _single_support(s)
    for ax, axis in zip(axes, "xy"):
        _shade(ax, s, single)
        ax.plot(s.t, s[f"zmp_w_{axis}_m"], lw=0.8, label="ZMP measured (COP)")
        ax.plot(s.t, s[f"zmp_ref_w_{axis}_m"], "k--", lw=1, label="ZMP reference")
        ax.plot(s.t, s[f"com_w_{axis}_m"], lw=1.2, label="COM")
        ax.plot(s.t, s[f"com_ref_w_{axis}_m"], ":", lw=1.2, label="COM reference (preview control)")
        ax.set_ylabel(f"{axis} [m]")
        ax.grid(alpha=0.3)
    axes[0].set_title("ZMP and COM against their references (grey: single support)")
    axes[0].legend(loc="upper left", fontsize=8)
    axes[-1].set_xlabel("time [s]")


def _stability(fig: Figure, s: Signals, cfg: Config) -> None:
    margin_ax, load_ax = fig.subplots(2, 1, sharex=True, gridspec_kw=MARGINS)
    single = _single_support(s)
    margin_mm = 1000.0 * np.clip(s["support_margin_m"], -0.1, 0.1)  # −inf (no polygon) drawn at −100 mm
    _shade(margin_ax, s, single)
    margin_ax.plot(s.t, margin_mm, lw=0.8, label="ZMP margin inside the support polygon")
    inside_mm = 1000.0 * INSIDE_MARGIN_M
    margin_ax.axhline(inside_mm, color="r", ls="--", lw=1, label=f"inside: ≥ {inside_mm:g} mm")
    outside = ~(s["support_margin_m"] >= INSIDE_MARGIN_M)
    margin_ax.fill_between(s.t, 0, 1, where=outside, transform=margin_ax.get_xaxis_transform(), color="r", alpha=0.3,
                           lw=0, label=f"outside ({100 * np.mean(outside):.2f} % of the time)")
    margin_ax.set_ylabel("margin [mm]")
    margin_ax.set_title("Stability state (grey: single support)")
    margin_ax.legend(loc="lower left", fontsize=8)
    _shade(load_ax, s, single)
    left, right = s["L_foot_force_w_z_N"], s["R_foot_force_w_z_N"]
    load_ax.plot(s.t, left, lw=0.8, label="left foot")
    load_ax.plot(s.t, right, lw=0.8, label="right foot")
    weight = np.nanmedian(left + right)
    load_ax.axhline(weight, color="k", ls=":", lw=1,
                    label=f"median total {weight:.1f} N (= {weight / GRAVITY:.2f} kg · g)")
    load_ax.set_ylabel("vertical load [N]")
    load_ax.set_xlabel("time [s]")
    load_ax.legend(loc="upper left", fontsize=8)
    for ax in (margin_ax, load_ax):
        ax.grid(alpha=0.3)


def _torso(fig: Figure, s: Signals, cfg: Config) -> None:
    position_ax, height_ax, attitude_ax = fig.subplots(3, 1, sharex=True, gridspec_kw=MARGINS)
    x0 = s["base_pos_w_x_m"][0]
    position_ax.plot(s.t, s["base_pos_w_x_m"] - x0, label="x − x(0)")
    walk = walk_params(cfg)  # the footstep plan's span: command from start_s, no step ends after end_s
    position_ax.plot(s.t, walk.speed * (np.clip(s.t, walk.start_s, walk.end_s) - walk.start_s), "k--", lw=1,
                     label=f"command {walk.speed:g} m/s, {walk.start_s:g}–{walk.end_s:g} s")
    position_ax.plot(s.t, s["base_pos_w_y_m"], label="y")
    position_ax.set_ylabel("torso position [m]")
    position_ax.legend(loc="upper left", fontsize=8)
    height_ax.plot(s.t, s["base_height_m"], label="torso origin above the ground")
    height_ax.axhline(cfg.fall.min_height, color="r", ls="--", lw=1, label=f"fall below {cfg.fall.min_height:g} m")
    height_ax.set_ylabel("height [m]")
    height_ax.legend(loc="lower left", fontsize=8)
    attitude_ax.plot(s.t, np.degrees(s["base_roll_rad"]), label="roll")
    attitude_ax.plot(s.t, np.degrees(s["base_pitch_rad"]), label="pitch")
    attitude_ax.set_ylabel("attitude [deg]")
    attitude_ax.set_xlabel("time [s]")
    attitude_ax.legend(loc="upper left", fontsize=8)
    for ax in (position_ax, height_ax, attitude_ax):
        ax.grid(alpha=0.3)
