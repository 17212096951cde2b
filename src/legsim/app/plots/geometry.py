"""The run plots that need the recomputed geometry (app/output/geometry.py), for any robot layout:
3D foot trajectories, COM and ZMP against the support polygon with the stability indicator's
margin (the COM projection's for the quadruped, the ZMP's for the biped), and joint tracking
error. Drawn like app/plots/run.py: matplotlib's Agg canvas, no pyplot."""

from pathlib import Path
from textwrap import fill

import numpy as np
from matplotlib.figure import Figure

from legsim.app.plots.run import MARGINS, joint_grid, save_figures
from legsim.app.output.geometry import RunGeometry

LEG_COLOURS = ("tab:blue", "tab:orange", "tab:green", "tab:red")  # by leg, in the layout's order
LEGEND_WIDTH = 30  # [characters] longer legend labels are wrapped
POLYGON_EVERY_S = 0.5  # [s] between the support polygons drawn in the top view


def write_geometry_plots(folder: Path, geo: RunGeometry, columns: dict[str, np.ndarray]) -> list[Path]:
    """Write feet_3d.png, support.png and joint_error.png into ``folder``; returns the paths."""
    return save_figures(folder, {"feet_3d": _feet_3d, "support": _support, "joint_error": _joint_error}, geo, columns)


def _feet_3d(fig: Figure, geo: RunGeometry, columns) -> None:
    """Each foot's path in the world, dots where it is in contact; the trunk frame's track (not a
    geom's: a robot drawn only with meshes has none)."""
    ax = fig.add_subplot(projection="3d")
    for leg_index, (leg, colour) in enumerate(zip(geo.layout.legs, LEG_COLOURS)):
        p = geo.foot_pos_w[:, leg_index]
        ax.plot(p[:, 0], p[:, 1], p[:, 2], color=colour, lw=0.8, label=f"{leg} foot")
        on = geo.in_contact[:, leg_index]
        ax.plot(p[on, 0], p[on, 1], p[on, 2], ".", ms=2, color=colour)
    base = geo.poses.trunk_pos_w
    ax.plot(base[:, 0], base[:, 1], base[:, 2], color="k", lw=1, ls="--", label="trunk origin")
    ax.set_xlabel("x, world [m]")
    ax.set_ylabel("y, world [m]")
    ax.set_zlabel("z, world [m]")
    ax.set_title("foot trajectories (dots: in contact)", fontsize="small")
    ax.legend(fontsize="small", loc="upper left")


def _support(fig: Figure, geo: RunGeometry, columns) -> None:
    """Top view: COM ground projection and ZMP paths over support polygons; below, the stability
    indicator's margin against the polygon (the COM's or the ZMP's) with its threshold and the
    unstable intervals shaded."""
    top, bottom = fig.subplots(2, 1, gridspec_kw=MARGINS | dict(height_ratios=(1.6, 1), hspace=0.3, right=0.76))
    dt = float(np.median(np.diff(geo.t))) if len(geo.t) > 1 else 1.0
    every = max(1, round(POLYGON_EVERY_S / dt))
    for i in range(0, len(geo.t), every):
        hull = geo.hulls[i]
        if len(hull) >= 2:
            closed = np.vstack([hull, hull[:1]])
            top.fill(closed[:, 0], closed[:, 1], color="tab:green", alpha=0.15, lw=0)
            top.plot(closed[:, 0], closed[:, 1], color="tab:green", lw=0.6)
    com = geo.poses.com_w
    top.plot(com[:, 0], com[:, 1], color="k", lw=1, label="COM ground projection")
    top.plot(geo.zmp_xy[:, 0], geo.zmp_xy[:, 1], color="m", lw=0.5, alpha=0.7, label="ZMP (centre of pressure)")
    unstable, judged = ~geo.stable, geo.indicator.point.upper()
    point = com if geo.indicator.point == "com" else geo.zmp_xy
    top.plot(point[unstable, 0], point[unstable, 1], "o", ms=2, color="r", label=fill(f"{judged} {geo.indicator.off} the polygon", LEGEND_WIDTH))
    top.plot([], [], color="tab:green", lw=4, alpha=0.3, label=f"support polygon every {POLYGON_EVERY_S:g} s")
    top.set_aspect("equal", adjustable="datalim")
    top.set_xlabel("x, world [m]")
    top.set_ylabel("y, world [m]")
    top.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    top.grid(alpha=0.3)
    margin_cm = 100 * np.where(np.isfinite(geo.margin_m), geo.margin_m, np.nan)
    threshold_cm = 100 * geo.indicator.stable_from_m
    bottom.plot(geo.t, margin_cm, color="k", lw=0.8, label=f"{judged} margin (> 0 inside)")
    bottom.axhline(threshold_cm, color="r", ls="--", lw=1, label=f"stable above {threshold_cm:g} cm".replace("-", "−"))
    bottom.fill_between(geo.t, 0, 1, where=unstable, color="r", alpha=0.2, lw=0, transform=bottom.get_xaxis_transform())
    bottom.set_xlabel("time [s]")
    bottom.set_ylabel(f"{judged} margin [cm]")
    bottom.legend(fontsize="small", loc="upper left", bbox_to_anchor=(1.01, 1.0))
    bottom.grid(alpha=0.3)


def _joint_error(fig: Figure, geo: RunGeometry, columns) -> None:
    """Tracking error q_ref − q of each joint [rad] with its RMSE."""
    axes, joints = joint_grid(fig, geo.layout, hspace=0.4)
    t = np.asarray(columns["time_s"], dtype=float)
    for ax, joint in zip(axes.flat, joints):
        error = np.asarray(columns[f"{joint}_qref_rad"], dtype=float) - np.asarray(columns[f"{joint}_q_rad"], dtype=float)
        rmse = float(np.sqrt(np.nanmean(error**2))) if np.isfinite(error).any() else float("nan")
        ax.plot(t, error, lw=0.7, color="tab:red")
        ax.axhline(0.0, color="k", lw=0.5)
        ax.set_title(f"{joint}: RMSE {rmse:.4f} rad", fontsize="small")
        ax.grid(alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("q_ref − q [rad]")
    for ax in axes[-1]:
        ax.set_xlabel("time [s]")
