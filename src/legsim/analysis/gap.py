"""How far a simulated run is from a logged one (numbers only): per-joint RMSE and largest error,
the discrete Fréchet distance (similaritymeasures) and dynamic time warping (dtaidistance) of the
joint and trunk-attitude trajectories, the time offset between them by cross-correlation, the
ground-reaction-force error where forces are logged and the tip-over angle error.

Both records are given on one time grid (the caller interpolates). Angles in rad, forces in N.
"""

from dataclasses import dataclass, field

import numpy as np

FRECHET_POINTS = 300  # the Fréchet curves are thinned to at most this many points (its cost is O(n²))
TRUNK_SIGNALS = ("base_roll_rad", "base_pitch_rad")
OFFSET_UPSAMPLE = 10  # the offset's cross-correlation runs on a grid this much finer than the records'



@dataclass
class SignalGap:
    """One signal: rmse, max_abs (its unit), frechet (the (t [s], value) curves'), dtw (dtaidistance's
    sqrt of the summed squared differences along the warping path, its unit)."""

    rmse: float
    max_abs: float
    frechet: float
    dtw: float


@dataclass
class Gap:
    """joints / trunk: name -> SignalGap; joint_rmse_rad: over every joint and sample; offset_s:
    how much the simulation lags the log (cross-correlation of the joint angles); grf_error_pct:
    ‖F_sim − F_log‖ / ‖F_log‖ over every foot and sample, or None without logged forces;
    tip_over_error_deg: |largest tilt simulated − logged| or None without a logged attitude."""

    joints: dict[str, SignalGap]
    trunk: dict[str, SignalGap] = field(default_factory=dict)
    joint_rmse_rad: float = float("nan")
    offset_s: float = 0.0
    grf_error_pct: float | None = None
    tip_over_error_deg: float | None = None


def signal_gap(time_s: np.ndarray, simulated: np.ndarray, logged: np.ndarray) -> SignalGap:
    """time_s (n,) [s]; simulated, logged (n,) the same signal on it. Fréchet and DTW are NaN
    without similaritymeasures and dtaidistance (the optional extra legsim[simreal])."""
    error = simulated - logged
    return SignalGap(rmse=float(np.sqrt(np.mean(error**2))), max_abs=float(np.max(np.abs(error))),
                     frechet=frechet(time_s, simulated, logged), dtw=dtw_distance(simulated, logged))  # fmt: skip


def frechet(time_s: np.ndarray, a: np.ndarray, b: np.ndarray) -> float:
    """The discrete Fréchet distance of the (t [s], value) curves, thinned to FRECHET_POINTS."""
    try:
        import similaritymeasures
    except ImportError:
        return float("nan")
    every = max(1, len(time_s) // FRECHET_POINTS)
    return float(similaritymeasures.frechet_dist(*[np.column_stack((time_s[::every], x[::every])) for x in (a, b)]))


def dtw_distance(a: np.ndarray, b: np.ndarray) -> float:
    try:
        from dtaidistance import dtw
    except ImportError:
        return float("nan")
    return float(dtw.distance_fast(np.ascontiguousarray(a, dtype=float), np.ascontiguousarray(b, dtype=float),
                                   use_pruning=True))  # fmt: skip


def time_offset_s(reference: np.ndarray, delayed: np.ndarray, dt_s: float, max_lag_s: float = 0.1) -> float:
    """How much ``delayed`` (n, k) lags ``reference`` (n, k) [s] (negative: it leads), at sample
    period dt_s [s]: the lag within ±max_lag_s whose overlapping parts correlate best (the
    normalised cross-correlation Σ x y / √(Σ x² Σ y²) of the mean-free columns over the overlap),
    on a grid OFFSET_UPSAMPLE times finer (linear interpolation), refined between its samples by a
    parabola through the peak and its neighbours."""
    reference, delayed = _upsampled(np.atleast_2d(reference.T).T), _upsampled(np.atleast_2d(delayed.T).T)
    dt_s /= OFFSET_UPSAMPLE
    ref = reference - np.mean(reference, axis=0)
    dly = delayed - np.mean(delayed, axis=0)
    n = ref.shape[0]
    lags = np.arange(-min(n - 2, round(max_lag_s / dt_s)), min(n - 2, round(max_lag_s / dt_s)) + 1)
    values = np.array([_overlap_correlation(ref, dly, int(lag)) for lag in lags])
    peak = int(np.argmax(values))
    shift = 0.0
    if 0 < peak < len(values) - 1:
        below, at, above = values[peak - 1 : peak + 2]
        curvature = below - 2.0 * at + above
        shift = 0.5 * (below - above) / curvature if curvature < 0 else 0.0
    return float((lags[peak] + shift) * dt_s)


def _overlap_correlation(ref: np.ndarray, dly: np.ndarray, lag: int) -> float:
    """Σ x y / √(Σ x² Σ y²) of ref (n, k) and dly (n, k) moved back by lag samples, over the overlap."""
    n = ref.shape[0]
    x, y = (ref[: n - lag], dly[lag:]) if lag >= 0 else (ref[-lag:], dly[: n + lag])
    norm = float(np.sqrt(np.sum(x * x) * np.sum(y * y)))
    return float(np.sum(x * y)) / norm if norm > 0 else 0.0


def _upsampled(values: np.ndarray) -> np.ndarray:
    """(n, k) -> ((n - 1) OFFSET_UPSAMPLE + 1, k), linearly interpolated between the samples."""
    n = values.shape[0]
    fine = np.linspace(0.0, n - 1.0, (n - 1) * OFFSET_UPSAMPLE + 1)
    return np.column_stack([np.interp(fine, np.arange(n), column) for column in values.T])


def tilt_deg(roll_rad: np.ndarray, pitch_rad: np.ndarray) -> np.ndarray:
    """The trunk's tilt from upright [deg]: the angle of its z axis, acos(cos roll · cos pitch)."""
    return np.degrees(np.arccos(np.clip(np.cos(roll_rad) * np.cos(pitch_rad), -1.0, 1.0)))


def measure_gap(time_s: np.ndarray, simulated: dict[str, np.ndarray], logged: dict[str, np.ndarray],
                joint_names: tuple[str, ...], legs: tuple[str, ...]) -> Gap:
    """The gap between two records on the grid time_s (n,) [s]: column name -> (n,) in legsim's
    names (``<joint>_q_rad``, ``base_roll_rad``, ``<leg>_foot_force_n_N``); the trunk and force
    terms only where both have them."""
    q_names = [f"{j}_q_rad" for j in joint_names]
    joints = {j: signal_gap(time_s, simulated[n], logged[n]) for j, n in zip(joint_names, q_names)}
    sim_q = np.column_stack([simulated[n] for n in q_names])
    log_q = np.column_stack([logged[n] for n in q_names])
    dt_s = float(time_s[1] - time_s[0])
    gap = Gap(joints, joint_rmse_rad=float(np.sqrt(np.mean((sim_q - log_q) ** 2))),
              offset_s=time_offset_s(log_q, sim_q, dt_s))  # fmt: skip
    both = lambda name: name in simulated and name in logged  # noqa: E731
    gap.trunk = {n: signal_gap(time_s, simulated[n], logged[n]) for n in TRUNK_SIGNALS if both(n)}
    if len(gap.trunk) == len(TRUNK_SIGNALS):
        tilts = [np.max(tilt_deg(record["base_roll_rad"], record["base_pitch_rad"])) for record in (simulated, logged)]
        gap.tip_over_error_deg = float(abs(tilts[0] - tilts[1]))
    forces = [f"{leg}_foot_force_n_N" for leg in legs]
    if all(both(n) for n in forces):
        sim_f = np.column_stack([simulated[n] for n in forces])
        log_f = np.column_stack([logged[n] for n in forces])
        norm = float(np.linalg.norm(log_f))
        gap.grf_error_pct = 100.0 * float(np.linalg.norm(sim_f - log_f)) / norm if norm > 0 else None
    return gap
