"""docs/gaits.md's tables: each gait of core/gaits.py on a robot, flat ground, at the gait's
default speed (command.vx = its speed_mps, times the robot's own command over the trot's 0.5
m/s for the zoo packs and files): status, mean forward speed against the command
after SETTLE_S,
footfall phase offsets from the contact columns against the gait's, feet down, the stability
margin, peak |τ| against the limit and the real-time factor.

    .venv/bin/python benchmarks/gaits_table.py [--duration 10] [--robot builtin:quadruped ...]
        [--gaits trot pace ...] [--stance-control joint_pd|qp_balance] [--set KEY=VALUE ...]

Prints a markdown table (about 10 s of wall time per 10 s run on one core). ROBOT: builtin:NAME or
a robot file's path (the Unitree A1: pybullet_data's a1/a1.urdf, `--robot a1`).
"""

import argparse
import json

import numpy as np

from legsim.analysis.gait_pattern import feet_down_fraction, footfall_phase_offsets, phase_offset_error
from legsim.app.scenarios import load_config
from legsim.core.gaits import GAIT_PATTERNS, WALKING_GAITS, footfall_offsets
from legsim.core.layout import LEGS
from legsim.sim.loop import run

SETTLE_S = 3.0  # [s] footfalls and margins counted from here (calibration, command ramp, first steps)


def forward_speed(t: np.ndarray, x: np.ndarray, window: np.ndarray) -> float:
    """Mean forward speed over the window [m/s]: the x displacement over its time (path length
    would count the crawl's sway and every gait's wobble as speed)."""
    rows = np.flatnonzero(window)
    if len(rows) < 2:
        return np.nan
    first, last = rows[[0, -1]]
    return float((x[last] - x[first]) / (t[last] - t[first]))


def measure(gait: str, robot: str, duration_s: float, sets: list[str]) -> dict:
    """One run's figures (the table's columns)."""
    _, own = load_config("default", [f"robot.source={json.dumps(robot)}"], 0, duration_s)
    vx = own.command.vx * GAIT_PATTERNS[gait].speed_mps / GAIT_PATTERNS["trot"].speed_mps
    _, cfg = load_config("default", [f"gait.kind=\"{gait}\"", f"command.vx={vx:.4g}",
                                     f"robot.source={json.dumps(robot)}", *sets], 0, duration_s)
    outcome = run(cfg, np.random.default_rng(cfg.sim.seed))
    c, s = outcome.columns, outcome.summary
    t = np.asarray(c["time_s"])
    contact = np.column_stack([np.asarray(c[f"{leg}_contact"]) > 0 for leg in LEGS])
    late = t >= SETTLE_S
    freq = cfg.gait.pattern().step_frequency_hz
    offsets = footfall_phase_offsets(t, contact, freq, SETTLE_S)
    error = phase_offset_error(offsets, footfall_offsets(cfg.gait.pattern().offsets()))
    tau = np.column_stack([np.asarray(c[k]) for k in c if k.endswith("_tau_cmd_Nm")])
    margin = np.clip(np.nan_to_num(np.asarray(c["stability_margin_m"])[late], nan=-1.0), -1.0, 1.0)
    return {
        "status": outcome.status, "speed": forward_speed(t, np.asarray(c["base_pos_w_x_m"]), late),
        "command": float(np.mean(np.asarray(c["command_vx_mps"])[late])) if late.any() else np.nan,
        "offsets": offsets, "offset_error": float(np.nanmax(error)) if np.isfinite(error).any() else np.nan,
        "three_down": feet_down_fraction(contact[late], 3) if late.any() else np.nan,
        "margin_p05": float(np.percentile(margin, 5)) if late.any() else np.nan,
        "margin_ok": float(np.mean(margin >= cfg.gait.stability_margin_m)) if late.any() else np.nan,
        "peak_tau": float(np.abs(tau).max()), "rtf": s.get("realtime_factor") or np.nan,
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--robot", nargs="*", default=["builtin:quadruped"])
    parser.add_argument("--gaits", nargs="*", default=list(WALKING_GAITS))
    parser.add_argument("--stance-control", choices=["joint_pd", "qp_balance"], default="joint_pd",
                        help="gait.stance_control of every run")
    parser.add_argument("--set", nargs="*", default=[], dest="sets")
    args = parser.parse_args()
    args.sets = [f'gait.stance_control="{args.stance_control}"', *args.sets]
    print(f"{args.duration:g} s runs, flat ground, seed 0, gait.stance_control = {args.stance_control}")
    print("| robot | gait | status | speed / command [m/s] | footfall offsets FL FR RL RR [cycles] | max offset "
          "error | ≥3 feet down | margin 5th pct [m] | margin ≥ target | peak τ [N·m] | RTF |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for robot in args.robot:
        if robot == "a1":
            import pybullet_data

            robot = f"{pybullet_data.getDataPath()}/a1/a1.urdf"  # printed as its full path
        for gait in args.gaits:
            m = measure(gait, robot, args.duration, args.sets)
            offsets = " ".join(f"{o:.2f}" for o in m["offsets"])
            print(f"| {robot} | {gait} | {m['status']} | {m['speed']:.3f} / {m['command']:.3f} | {offsets} | "
                  f"{m['offset_error']:.3f} | {m['three_down']:.0%} | {m['margin_p05']:.3f} | {m['margin_ok']:.0%} | "
                  f"{m['peak_tau']:.1f} | {m['rtf']:.2f} |", flush=True)


if __name__ == "__main__":
    main()
