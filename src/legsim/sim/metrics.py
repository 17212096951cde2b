"""Summary metrics of a run, from the recorded time series and the per-step accumulators."""

from dataclasses import dataclass

import numpy as np

from legsim import __version__

from legsim.core.constants import GRAVITY
MIN_DISTANCE_FOR_COT = 1e-3  # [m]; below this the cost of transport is undefined (null)


@dataclass
class Accumulators:
    """Quantities summed at the physics rate: electrical energy drawn [J] (positive power only,
    no regeneration credited), voltage-saturated samples and all samples [count], sliding distance
    of feet in contact [m], squared joint tracking error [rad²] and its sample count."""

    energy_J: float = 0.0
    saturated_samples: int = 0
    voltage_samples: int = 0
    foot_slip_m: float = 0.0
    tracking_sq_sum: float = 0.0
    tracking_samples: int = 0


def summarize(columns, acc: Accumulators, *, total_mass, commanded_speed, status, fell_at_s, seed, wall_s):
    """summary.json content. columns: recorded signals (see recorder.column_names)."""
    t = columns["time_s"]
    sim_time = float(t[-1]) if len(t) else 0.0
    dx = columns["base_pos_x_m"][-1] - columns["base_pos_x_m"][0] if len(t) else 0.0
    dy = columns["base_pos_y_m"][-1] - columns["base_pos_y_m"][0] if len(t) else 0.0
    distance = float(np.hypot(dx, dy))
    roll = np.rad2deg(columns["base_roll_rad"])
    pitch = np.rad2deg(columns["base_pitch_rad"])
    cot = acc.energy_J / (total_mass * GRAVITY * distance) if distance > MIN_DISTANCE_FOR_COT else None
    return {
        "status": status,
        "sim_time_s": sim_time,
        "distance_m": distance,
        "mean_speed_mps": distance / sim_time if sim_time > 0 else 0.0,
        "commanded_speed_mps": float(commanded_speed),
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
        "foot_slip_m": acc.foot_slip_m,
        "total_mass_kg": float(total_mass),
        "wall_time_s": wall_s,
        "realtime_factor": sim_time / wall_s if wall_s > 0 else None,
        "seed": seed,
        "legsim_version": __version__,
    }


WALL_CLOCK_FIELDS = ("wall_time_s", "realtime_factor")


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x * x))) if len(x) else 0.0


def _max_abs(x: np.ndarray) -> float:
    return float(np.max(np.abs(x))) if len(x) else 0.0
