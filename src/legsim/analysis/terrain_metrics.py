"""Numbers of a run's time series for terrain locomotion: how far the feet crept while standing,
and how soon the slip flags followed the contact layer's own slip mode.

Columns are a run's (sim/recorder.py): ``<leg>_foot_pos_w_{x,y}_m``, ``<leg>_contact`` (0 none,
1 stick, 2 slip), ``<leg>_foot_force_n_N``, ``<leg>_slip_flag``, ``time_s``.
"""

import numpy as np

SLIP = 2  # <leg>_contact of a sliding foot (physics/contact/layer.py SLIP)


def foot_creep_m(columns: dict[str, np.ndarray], legs: tuple[str, ...], from_s: float = 0.0) -> float:
    """Σ over the feet of the horizontal distance each foot centre ended from where it was at
    ``from_s`` [m]: the net slip of feet that stay down (a standing robot)."""
    at = int(np.searchsorted(columns["time_s"], from_s))
    total = 0.0
    for leg in legs:
        x, y = columns[f"{leg}_foot_pos_w_x_m"], columns[f"{leg}_foot_pos_w_y_m"]
        total += float(np.hypot(x[-1] - x[at], y[-1] - y[at]))
    return total


def slip_onsets(columns: dict[str, np.ndarray], leg: str, x_range: tuple[float, float], min_load_n: float,
                min_duration_s: float) -> list[tuple[int, int]]:
    """(start, end) sample indices of leg's slip episodes whose foot lies in x_range [m]: samples
    in the slip mode carrying more than min_load_n [N], lasting at least min_duration_s [s]."""
    t = columns["time_s"]
    x = columns[f"{leg}_foot_pos_w_x_m"]
    sliding = (columns[f"{leg}_contact"] == SLIP) & (columns[f"{leg}_foot_force_n_N"] > min_load_n)
    edges = np.diff(np.concatenate([[0], sliding.astype(np.int8), [0]]))
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
    return [(s, e) for s, e in zip(starts, ends)
            if x_range[0] <= x[s] <= x_range[1] and t[e - 1] - t[s] >= min_duration_s]


def detection_latencies_s(columns: dict[str, np.ndarray], legs: tuple[str, ...], x_range: tuple[float, float],
                          min_load_n: float = 5.0, min_duration_s: float = 0.02) -> np.ndarray:
    """For each slip episode (:func:`slip_onsets`) of every leg: the time from its first sliding
    sample to the leg's first raised ``<leg>_slip_flag`` within it [s] (inf: never flagged)."""
    t = columns["time_s"]
    out = []
    for leg in legs:
        flag = columns[f"{leg}_slip_flag"] > 0
        for start, end in slip_onsets(columns, leg, x_range, min_load_n, min_duration_s):
            raised = np.flatnonzero(flag[start:end])
            out.append(t[start + raised[0]] - t[start] if raised.size else np.inf)
    return np.array(out)
