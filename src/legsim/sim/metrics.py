"""Summary metrics of a run, from the recorded time series and the per-step accumulators."""

from dataclasses import dataclass

import numpy as np

from legsim import __version__
from legsim.core.constants import GRAVITY
from legsim.task.support import STABLE_TOLERANCE_M

MIN_DISTANCE_FOR_COT = 0.05  # [m]; below this (or without a speed command) the cost of transport is null
MIN_COMMAND_FOR_COT = 0.01  # [m/s]
INSIDE_MARGIN_M = 0.002  # [m] the ZMP counts as inside the support polygon when at least this far from its edge
SETTLE_S = 0.1  # [s] the balance statistics start after the first contact transient


@dataclass
class Accumulators:
    """Quantities summed at the physics rate: electrical energy drawn [J] (positive power only,
    no regeneration credited), voltage-saturated samples and all samples [count], sliding distance
    of feet in contact [m], squared joint tracking error [rad²] and its sample count, and the
    commanded planar speed summed over planner ticks [m/s] with its tick count; at the control
    rate: the total variation Σ_k Σ_j |τ_cmd,j(k) − τ_cmd,j(k−1)| of the torque command [N·m]
    (a chattering measure; reported as mean |dτ/dt| per joint with control_dt_s), its peak |τ_cmd| [N·m], and joint samples at the torque limit."""

    energy_J: float = 0.0
    saturated_samples: int = 0
    voltage_samples: int = 0
    foot_slip_m: float = 0.0
    tracking_sq_sum: float = 0.0
    tracking_samples: int = 0
    commanded_speed_sum: float = 0.0
    command_samples: int = 0
    torque_variation_Nm: float = 0.0
    peak_torque_cmd_Nm: float = 0.0
    torque_saturated_samples: int = 0
    control_dt_s: float = 0.0


def summarize(columns, acc: Accumulators, *, total_mass, status, fell_at_s, seed, wall_s, compile_s=0.0):
    """summary.json content. columns: recorded signals (see recorder.column_names).

    distance_m is the path length of the trunk's horizontal track over the logged samples,
    displacement_m the straight line from start to end; mean_speed_mps = distance / time and
    commanded_speed_mps is the time average of the (ramped) commanded planar speed; wall_s [s]
    the loop's wall time, compile_s [s] numba's compile time within it (wall_clock_fields)."""
    t = columns["time_s"]
    sim_time = float(t[-1]) if len(t) else 0.0
    x, y = columns["base_pos_w_x_m"], columns["base_pos_w_y_m"]
    distance = float(np.hypot(np.diff(x), np.diff(y)).sum())
    displacement = float(np.hypot(x[-1] - x[0], y[-1] - y[0])) if len(t) else 0.0
    commanded = acc.commanded_speed_sum / max(acc.command_samples, 1)
    roll = np.rad2deg(columns["base_roll_rad"])
    pitch = np.rad2deg(columns["base_pitch_rad"])
    moving = distance >= MIN_DISTANCE_FOR_COT and commanded >= MIN_COMMAND_FOR_COT
    cot = acc.energy_J / (total_mass * GRAVITY * distance) if moving else None
    return {
        "status": status,
        "sim_time_s": sim_time,
        "distance_m": distance,
        "displacement_m": displacement,
        "mean_speed_mps": distance / sim_time if sim_time > 0 else 0.0,
        "commanded_speed_mps": commanded,
        "roll_rms_deg": _rms(roll),
        "pitch_rms_deg": _rms(pitch),
        "roll_max_deg": _max_abs(roll),
        "pitch_max_deg": _max_abs(pitch),
        "fell": fell_at_s is not None,
        "fell_at_s": fell_at_s,
        "energy_J": acc.energy_J,
        "cost_of_transport": cot,
        "joint_rmse_rad": float(np.sqrt(acc.tracking_sq_sum / max(acc.tracking_samples, 1))),
        "voltage_saturation_frac": acc.saturated_samples / max(acc.voltage_samples, 1),
        "torque_saturation_frac": acc.torque_saturated_samples / max(acc.tracking_samples, 1),
        "peak_torque_cmd_Nm": acc.peak_torque_cmd_Nm,
        "torque_variation_Nm_per_s": _mean_rate(acc.torque_variation_Nm, acc.tracking_samples, acc.control_dt_s),
        "foot_slip_m": acc.foot_slip_m,
        "total_mass_kg": float(total_mass),
        **wall_clock_fields(sim_time, wall_s, compile_s),
        "seed": seed,
        "legsim_version": __version__,
        **(balance_statistics(columns) or gait_stability_statistics(columns)),
    }


def gait_stability_statistics(columns: dict[str, np.ndarray]) -> dict:
    """For a run without a ZMP plan (the quadruped's gaits): after SETTLE_S, the share of samples
    whose gait-fitting margin (``stability_margin_m``: the COM projection's for static gaits, the
    capture point's for dynamic ones, sim/recorder.py) is at least −STABLE_TOLERANCE_M (the
    replay's "stable"), its 5th percentile (each sample clipped to ±1 m) and the share of samples
    judged dynamically; nothing without the column."""
    if "stability_margin_m" not in columns:
        return {}
    settled = columns["time_s"] >= SETTLE_S
    if not settled.any():
        return {}
    margin = np.clip(np.nan_to_num(columns["stability_margin_m"][settled], nan=-1.0), -1.0, 1.0)
    return {"stable_fraction": float(np.mean(margin >= -STABLE_TOLERANCE_M)),
            "stability_margin_p05_m": float(np.percentile(margin, 5)),
            "dynamic_indicator_fraction": float(np.mean(columns["stability_dynamic"][settled] > 0))}


def balance_statistics(columns: dict[str, np.ndarray]) -> dict:
    """For a run whose planner plans a ZMP (the biped's): the share of samples with the measured
    ZMP at least INSIDE_MARGIN_M inside the support polygon, its margin's minimum and mean (each
    sample clipped to ±1 m) after SETTLE_S, the RMS distance of the measured ZMP from its
    reference, and the trunk's final height above the ground [m]; nothing otherwise."""
    t, reference = columns["time_s"], np.stack([columns["zmp_ref_w_x_m"], columns["zmp_ref_w_y_m"]], axis=1)
    if not np.isfinite(reference).any():
        return {}
    margin, settled = columns["support_margin_m"], t >= SETTLE_S
    measured = np.stack([columns["zmp_w_x_m"], columns["zmp_w_y_m"]], axis=1)
    error_sq = np.sum((measured - reference) ** 2, axis=1)
    out = {"zmp_tracking_rms_m": float(np.sqrt(np.nanmean(error_sq))), "final_height_m": float(columns["base_height_m"][-1])}
    if settled.any():
        out |= {"zmp_inside_fraction": float(np.mean(margin[settled] >= INSIDE_MARGIN_M)),
                "zmp_margin_min_m": float(np.min(margin[settled])),
                "zmp_margin_mean_m": float(np.mean(np.clip(margin[settled], -1, 1)))}
    return out


WALL_CLOCK_FIELDS = ("wall_time_s", "compile_s", "realtime_factor")


def wall_clock_fields(sim_time_s: float, wall_s: float, compile_s: float) -> dict:
    """wall_time_s: the loop's wall time [s], compilation included; compile_s: numba's compile
    time within it [s] (0 once the kernels are cached); realtime_factor: simulated time per
    wall second of simulating, sim_time_s / (wall_s − compile_s) (None without wall time)."""
    simulating_s = wall_s - compile_s
    return {"wall_time_s": wall_s, "compile_s": compile_s,
            "realtime_factor": sim_time_s / simulating_s if simulating_s > 0 else None}


def _mean_rate(total: float, joint_samples: int, control_dt_s: float) -> float:
    """Total variation over joint samples and the control period: mean |dτ/dt| [N·m/s]."""
    return total / (joint_samples * control_dt_s) if joint_samples and control_dt_s > 0 else 0.0


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x))) if len(x) else 0.0


def _max_abs(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if len(x) else 0.0
