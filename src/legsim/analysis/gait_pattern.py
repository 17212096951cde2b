"""A run's gait as its contact columns show it: footfalls, their phase offsets relative to FL, and
how many feet are down.

Footfalls: the rising edges of a foot's contact (contact mode > 0) that follow at least
DEBOUNCE_S without contact and are followed by at least DEBOUNCE_S of contact (a touch-down
chattering for a few milliseconds counts once), and of those only the first within half a cycle
(a foot that bounces once on landing still lands once per cycle). Phase offset of foot i: for each footfall of FL
at t0, ((t_i − t0)·f) mod 1 with t_i foot i's first footfall at or after t0 − 1/(2f) (so a foot
landing just before FL reads near 1, i.e. just below the cycle, not negative); the circular mean
over FL's footfalls, in [0, 1) of a cycle at step frequency f.
"""

import numpy as np

DEBOUNCE_S = 0.04  # [s] minimum time off before and on after a touch-down that counts


def footfalls(time_s: np.ndarray, in_contact: np.ndarray, min_gap_s: float = 0.0) -> list[np.ndarray]:
    """time_s (n,) [s], in_contact (n, k) bool -> per foot the footfall times (m_i,) [s], each at
    least min_gap_s after the one before."""
    dt = float(np.median(np.diff(time_s)))
    width = max(1, int(round(DEBOUNCE_S / dt)))
    out = []
    for foot in range(in_contact.shape[1]):
        c = in_contact[:, foot].astype(bool)
        rises = np.flatnonzero(~c[:-1] & c[1:]) + 1
        keep = [r for r in rises if r >= width and not c[r - width:r].any() and c[r:r + width].all()]
        times: list[float] = []
        for t in time_s[np.array(keep, dtype=int)]:
            if not times or t - times[-1] >= min_gap_s:
                times.append(float(t))
        out.append(np.array(times))
    return out


def footfall_phase_offsets(time_s: np.ndarray, in_contact: np.ndarray, frequency_hz: float,
                           from_s: float = 0.0) -> np.ndarray:
    """(k,) each foot's footfall phase after foot 0's [cycles, 0..1) (module docstring), from the
    footfalls after from_s [s]; NaN for a foot (or all) without footfalls."""
    period = 1.0 / frequency_hz
    falls = [t[t >= from_s] for t in footfalls(time_s, in_contact, period / 2)]
    out = np.full(len(falls), np.nan)
    if len(falls[0]) == 0:
        return out
    for foot, times in enumerate(falls):
        phases = []
        for t0 in falls[0]:
            later = times[times >= t0 - period / 2]
            if len(later):
                phases.append(((later[0] - t0) * frequency_hz) % 1.0)
        if phases:
            angle = np.angle(np.mean(np.exp(2j * np.pi * np.array(phases))))
            out[foot] = (angle / (2 * np.pi)) % 1.0
    return out


def phase_offset_error(measured: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """(k,) |measured − expected| wrapped to [0, 1/2] [cycles]."""
    return np.abs((np.asarray(measured) - np.asarray(expected) + 0.5) % 1.0 - 0.5)


def feet_down_fraction(in_contact: np.ndarray, at_least: int) -> float:
    """The fraction of samples with at least ``at_least`` feet in contact, in_contact (n, k) bool."""
    return float(np.mean(in_contact.sum(axis=1) >= at_least))
