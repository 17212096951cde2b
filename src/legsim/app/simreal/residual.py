"""The residual of a calibration: the twin with candidate config values replayed on every log
(app/simreal/replay.py), minus the log, signal by signal, each group divided by its scale.

It is also the task function the campaign backends run (app/campaign/backend.py ``work``):
``residual_task(base, task, time_limit_s)`` with base = {"raw": the scenario's raw table, "logs":
[RobotLog], "drive", "fit": [signal], "scales": {signal: scale}, "segment_s": window length or
None} and task = {"index", "values":
{key: value}} gives {"index", "residual" (m,), "status": [per log]}. A run that ends early (a
fall, a divergence) leaves its missing samples at MISSING_RESIDUAL each.

With ``segment_s`` every log is cut into windows of that length, each replayed from the log's
state at its start (angles and, where logged, joint speeds): multiple shooting. An open-loop
(torque-driven) replay drifts away from the log within a second or so once a parameter is off,
and the residual of a long drift is far from linear in the parameters; short windows keep it
near its linearisation.
"""

import copy

import numpy as np

from legsim.app.simreal.log import RobotLog
from legsim.core.config.io import apply_override
from legsim.core.layout import RobotLayout
from legsim.physics.model.cache import ModelCache

FIT_SIGNALS = ("q_rad", "tau_Nm", "current_A", "voltage_V", "foot_force_n_N", "base_roll_rad", "base_pitch_rad")
MISSING_RESIDUAL = 10.0  # per sample of a run that ended early (in units of its signal's scale)
MIN_SCALE = {"q_rad": 1e-3, "tau_Nm": 1e-2, "current_A": 1e-2, "voltage_V": 1e-2, "foot_force_n_N": 1.0,
             "base_roll_rad": 1e-3, "base_pitch_rad": 1e-3}  # fmt: skip
LOWPASS_HZ, LOWPASS_ORDER = 10.0, 2  # the residual compares the signals below this frequency
FILTER_PADDING = 3 * (2 * LOWPASS_ORDER + 1)  # sosfiltfilt's default padding needs more samples than this
MODELS = ModelCache()  # this process's compiled models


def signal_columns(signal: str, layout: RobotLayout) -> list[str]:
    """The columns of a fit signal: per joint, per foot, or the trunk's own."""
    if signal.startswith("base_"):
        return [signal]
    if signal == "foot_force_n_N":
        return [f"{leg}_foot_force_n_N" for leg in layout.legs]
    return [f"{j}_{signal}" for j in layout.joint_names]


def available_signals(logs: list[RobotLog], layout: RobotLayout, wanted: tuple[str, ...] = FIT_SIGNALS) -> list[str]:
    """The fit signals every log holds."""
    return [s for s in wanted if all(log.has(*signal_columns(s, layout)) for log in logs)]


def signal_scales(logs: list[RobotLog], layout: RobotLayout, signals: list[str]) -> dict[str, float]:
    """Each signal's scale: the standard deviation of its logged columns pooled (at least MIN_SCALE)."""
    scales = {}
    for signal in signals:
        values = np.concatenate([np.concatenate([log.columns[c] - np.mean(log.columns[c])
                                                 for c in signal_columns(signal, layout)]) for log in logs])  # fmt: skip
        scales[signal] = max(float(np.std(values)), MIN_SCALE[signal])
    return scales


def log_grid(log: RobotLog, log_dt_s: float) -> np.ndarray:
    """The times [s] a replay of ``log`` records its rows at (sim.log_dt), the end included."""
    return np.arange(round(log.duration_s / log_dt_s) + 1) * log_dt_s


def replay_residual(columns: dict[str, np.ndarray], log: RobotLog, layout: RobotLayout, signals: list[str],
                    scales: dict[str, float], log_dt_s: float) -> np.ndarray:
    """The residual block (m,) of one replay's columns against its log."""
    grid = log_grid(log, log_dt_s)
    recorded = len(columns.get("time_s", ()))
    blocks = []
    for signal in signals:
        for name in signal_columns(signal, layout):
            block = np.full(len(grid), MISSING_RESIDUAL)
            n = min(recorded, len(grid))
            if n:
                simulated = np.asarray(columns[name][:n], dtype=float)
                logged = np.interp(grid[:n], log.time_s, log.columns[name])
                block[:n] = (smooth(simulated, log_dt_s) - smooth(logged, log_dt_s)) / scales[signal]
            blocks.append(np.where(np.isfinite(block), block, MISSING_RESIDUAL))
    return np.concatenate(blocks)


def smooth(values: np.ndarray, dt_s: float) -> np.ndarray:
    """values (n,) at dt_s [s] low-passed without lag (Butterworth, LOWPASS_HZ, forward and back):
    the sample-to-sample chatter of noisy feedback and stiction is not what a parameter explains."""
    from scipy.signal import butter, sosfiltfilt

    if len(values) <= FILTER_PADDING or not np.all(np.isfinite(values)):
        return values
    sos = butter(LOWPASS_ORDER, LOWPASS_HZ, fs=1.0 / dt_s, output="sos")
    return sosfiltfilt(sos, values)


def windows(log: RobotLog, segment_s: float | None) -> list[RobotLog]:
    """``log`` cut into consecutive windows of segment_s [s] (neighbours share their boundary
    sample; a remainder shorter than half a window joins the last one); [log] without segment_s."""
    n = len(log.time_s)
    if not segment_s:
        return [log]
    step = max(2, int(round(segment_s / float(log.time_s[1] - log.time_s[0]))))
    starts = list(range(0, n - 1, step))
    if len(starts) > 1 and n - 1 - starts[-1] < step / 2:
        starts.pop()
    stops = starts[1:] + [n - 1]
    return [log.window(a, b) for a, b in zip(starts, stops)]


def candidate_raw(raw: dict, values: dict[str, float]) -> dict:
    """The scenario's raw table with the candidate values set."""
    out = copy.deepcopy(raw)
    for key, value in values.items():
        apply_override(out, key, float(value))
    return out


def residual_task(base: dict, task: dict, time_limit_s: float | None = None) -> dict:
    """One candidate's residual over every log (see the module docstring)."""
    from legsim.app.scenarios import build_robot_config
    from legsim.app.simreal.replay import replay_log
    from legsim.core.layout import layout_of

    raw = candidate_raw(base["raw"], task["values"])
    blocks, statuses, configs = [], [], {}
    for whole in base["logs"]:
        parts = windows(whole, base.get("segment_s"))
        for log in parts:
            if log.duration_s not in configs:
                apply_override(raw, "sim.duration_s", log.duration_s)
                configs[log.duration_s] = build_robot_config(raw)
            cfg = configs[log.duration_s]
            layout = layout_of(cfg.robot.source)
            outcome = replay_log(cfg, log, base["drive"], MODELS, moving_start=len(parts) > 1)
            statuses.append(outcome.status)
            blocks.append(replay_residual(outcome.columns, log, layout, base["fit"], base["scales"], cfg.sim.log_dt))
    return {"index": task["index"], "residual": np.concatenate(blocks), "status": statuses}
