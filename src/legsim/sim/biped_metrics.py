"""summary.json of a biped run: distance, stability (ZMP inside the support polygon), tracking,
torque and speed."""

import numpy as np

from legsim import __version__
from legsim.core.constants import GRAVITY
from legsim.sim.controllers import safety_events
from legsim.sim.metrics import wall_clock_fields

SETTLE_S = 0.1  # [s]


def biped_summary(cfg, columns: dict, loop, status: str, wall_s: float, compile_s: float = 0.0) -> dict:
    """The summary of a finished (or stopped) biped run; ``loop`` is its sim.biped_loop.BipedLoop;
    wall_s, compile_s [s]: its wall time and numba's compile time within it."""
    sim_s = loop.steps_done * loop.dt
    out = {
        "status": status, "robot": "builtin:biped", "seed": cfg.sim.seed, "controller": cfg.control.joint,
        "legsim_version": __version__, "fell": loop.fell_at_s is not None, "fell_at_s": loop.fell_at_s, "sim_time_s": sim_s,
        "commanded_speed_mps": cfg.command.vx, "energy_J": loop.rig.plant.energy_J, "foot_slip_m": loop.rig.plant.slip_m,
        **wall_clock_fields(sim_s, wall_s, compile_s),
        "total_mass_kg": loop.rig.desc.total_mass, "safety_events": safety_events(loop.controller),
    }
    if not columns:
        return out
    t = columns["time_s"]
    out.update(_torque_statistics(loop, cfg.sim.control_dt))
    out.update(_attitude_statistics(columns))
    walking = t >= SETTLE_S  # the stability state over the run once the first contact transient is over
    x0 = columns["torso_x"][0]
    out.update({
        "distance_m": float(columns["torso_x"][-1] - x0),
        "mean_speed_mps": float((columns["torso_x"][-1] - x0) / max(t[-1], 1e-9)),
        "zmp_inside_fraction": float(np.mean(columns["zmp_inside"][walking])) if walking.any() else None,
        "zmp_margin_min_m": float(np.min(columns["zmp_margin_m"][walking])) if walking.any() else None,
        "zmp_margin_mean_m": float(np.mean(np.clip(columns["zmp_margin_m"][walking], -1, 1))) if walking.any() else None,
        "zmp_tracking_rms_m": float(np.sqrt(np.nanmean(np.sum((np.stack([columns["zmp_x"], columns["zmp_y"]], 1)
                                                      - np.stack([columns["zmp_ref_x"], columns["zmp_ref_y"]], 1)) ** 2, 1)))),
        "joint_rmse_rad": float(columns["tracking_rms_rad"][-1]),
        "peak_torque_cmd_Nm": float(columns["tau_peak_nm"][-1]),
        "final_height_m": float(columns["torso_z"][-1]),
    })
    distance, weight = out["distance_m"], loop.rig.desc.total_mass * GRAVITY
    out["cost_of_transport"] = out["energy_J"] / (weight * distance) if distance > 0 else None  # E / (m g d)
    return out


def _attitude_statistics(columns: dict) -> dict:
    """Torso roll and pitch, RMS and peak over the log rows [deg]."""
    out = {}
    for name, key in (("roll", "roll_rad"), ("pitch", "pitch_rad")):
        angle_deg = np.degrees(columns[key])
        out[f"{name}_rms_deg"] = float(np.sqrt(np.mean(angle_deg**2)))
        out[f"{name}_max_deg"] = float(np.max(np.abs(angle_deg)))
    return out


def _torque_statistics(loop, control_dt_s: float) -> dict:
    """torque_saturation_frac: joint samples with the command at its limit; torque_variation_Nm_per_s:
    mean |dτ_cmd/dt| per joint at the control rate (the quadruped's summary defines both the same way)."""
    variation, _, saturated = loop.torque_totals
    samples = loop.err_n  # joint samples: 12 per control tick
    return {
        "torque_saturation_frac": saturated / samples if samples else 0.0,
        "torque_variation_Nm_per_s": variation / (samples * control_dt_s) if samples else 0.0,
    }
