"""Excitation signals for bench identification (numbers only): a logarithmic chirp, a
Schroeder-phased multisine and a pseudo-random binary sequence, each of unit amplitude, faded in
and out over FADE_S so that a joint starts and ends at rest on its offset.

The amplitude that keeps a joint within its range and its torque limit: the reference stays
RANGE_MARGIN inside the range, and the inertial torque of a sine at the top frequency,
J (2π f)² A, stays below TORQUE_SHARE of the limit (the rest is left to friction, gravity and the
tracking error).
"""

import numpy as np
from scipy.signal import chirp, max_len_seq

SIGNALS = ("chirp", "multisine", "prbs")
FADE_S = 0.5  # [s] cosine fade at each end
RANGE_MARGIN = 0.05  # [rad] kept from each end of the joint's range
TORQUE_SHARE = 0.5  # of the torque limit the inertial torque may use
MULTISINE_TONES = 12
PRBS_ORDER = 10  # 2^10 - 1 bits, repeated as the duration needs


def unit_signal(kind: str, time_s: np.ndarray, f0_hz: float, f1_hz: float, seed: int = 0) -> np.ndarray:
    """(n,) the excitation of ``kind`` on time_s (n,) [s] from f0_hz to f1_hz, peak |x| <= 1."""
    duration = float(time_s[-1] - time_s[0])
    t = time_s - time_s[0]
    if kind == "chirp":
        x = chirp(t, f0_hz, duration, f1_hz, method="logarithmic", phi=-90.0)  # a sine: starts at 0
    elif kind == "multisine":
        freqs = np.geomspace(f0_hz, f1_hz, MULTISINE_TONES)
        k = np.arange(1, MULTISINE_TONES + 1)
        phases = -np.pi * k * (k - 1) / MULTISINE_TONES  # Schroeder: a low crest factor
        x = np.sum(np.sin(2 * np.pi * freqs[:, None] * t + phases[:, None]), axis=0)
    elif kind == "prbs":
        bits = max_len_seq(PRBS_ORDER, state=_prbs_state(seed))[0] * 2.0 - 1.0
        bit_s = 1.0 / (2.0 * f1_hz)  # a bit lasts half the top frequency's period
        x = bits[(t / bit_s).astype(int) % len(bits)]
    else:
        raise ValueError(f"signal {kind!r}; allowed: {', '.join(SIGNALS)}")
    x = x / np.max(np.abs(x))
    return x * fade(t, duration)


def fade(t: np.ndarray, duration_s: float) -> np.ndarray:
    """(n,) a window rising from 0 to 1 over FADE_S (cosine) and back at the end."""
    ramp = min(FADE_S, duration_s / 4)
    up = np.clip(t / ramp, 0.0, 1.0)
    down = np.clip((duration_s - t) / ramp, 0.0, 1.0)
    return 0.25 * (1 - np.cos(np.pi * up)) * (1 - np.cos(np.pi * down))


def safe_amplitude(wanted_rad: float, centre_rad: float, q_lower: float, q_upper: float, inertia: float,
                   torque_limit: float, f1_hz: float) -> float:
    """The largest amplitude [rad] up to wanted_rad that keeps centre ± A RANGE_MARGIN inside
    [q_lower, q_upper] [rad] and J (2π f1)² A <= TORQUE_SHARE torque_limit (inertia J [kg·m²])."""
    room = min(centre_rad - q_lower, q_upper - centre_rad) - RANGE_MARGIN
    torque_bound = TORQUE_SHARE * torque_limit / (inertia * (2 * np.pi * f1_hz) ** 2)
    return float(max(0.0, min(wanted_rad, room, torque_bound)))


def _prbs_state(seed: int) -> np.ndarray:
    state = np.random.default_rng(seed).integers(0, 2, PRBS_ORDER)
    state[0] = 1  # never all zeros
    return state
