"""Foothold adjustment: keep touch-down points off terrain edges (stair nosings, kerbs).

A spherical foot of radius r that lands within r of a riser either stubs the riser or rests on
the nosing and slides off it. With perception, the ground is sampled on a line along the heading
through each raw (Raibert) touch-down point, at spacing a = d/2 with d = r + ``EDGE_MARGIN_M``:

    points  p_j = p_raw + j·a·x̂_H,  j = -N_PROBE .. N_PROBE

A candidate foothold p_raw + k·a·x̂_H is *flat* when no interval of the line within ±d of it is
steeper than ``EDGE_SLOPE`` (|h_{j+1} - h_j| ≤ EDGE_SLOPE·a): a slope or rough ground up to 45°
passes, a riser between two probes does not. The first flat candidate in the order
k = 0, +1, -1, +2, -2, ... (forward first: onto the step) is taken; with none, the raw point.
"""

import numpy as np
from numba import njit

EDGE_MARGIN_M = 0.03  # [m] clearance between the foot sphere and an edge
EDGE_SLOPE = 1.0  # [-] steepest probe-to-probe slope still taken as ground, not an edge (45°)
N_SHIFT = 4  # candidates up to ±N_SHIFT·a from the raw point
N_PROBE = N_SHIFT + 2  # probes reach ±d beyond the outermost candidate
SHIFT_ORDER = np.array([0] + [s * k for k in range(1, N_SHIFT + 1) for s in (1, -1)])  # in units of a


class FootholdSelector:
    """Chooses per-leg foothold shifts along the heading from a line of ground-height probes."""

    def __init__(self, foot_radius_m: float):
        self.spacing_m = 0.5 * (foot_radius_m + EDGE_MARGIN_M)  # a [m]
        self._offsets = np.arange(-N_PROBE, N_PROBE + 1) * self.spacing_m  # (2 N_PROBE + 1,) [m]
        self._points = np.empty((4 * len(self._offsets), 2))
        self._shift, self._ground = np.zeros(4), np.zeros(4)

    def probe_points(self, raw_xy_w: np.ndarray, yaw: float) -> np.ndarray:
        """raw_xy_w (4, 2) world xy of the raw touch-downs [m], heading yaw [rad] -> probe points
        (4·(2 N_PROBE + 1), 2) [m], leg-major (this selector's buffer, overwritten next call)."""
        _line_points(raw_xy_w, np.cos(yaw), np.sin(yaw), self._offsets, self._points)
        return self._points

    def choose(self, heights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """heights (4·(2 N_PROBE + 1),) ground under the probes [m] -> (shift (4,) along the
        heading [m], ground height (4,) at the chosen foothold [m]) (buffers of this selector)."""
        _choose(heights.reshape(4, -1), self.spacing_m, EDGE_SLOPE * self.spacing_m, SHIFT_ORDER, N_PROBE,
                self._shift, self._ground)
        return self._shift, self._ground


@njit(cache=True)
def _line_points(raw_xy_w, cos_yaw, sin_yaw, offsets, out):
    """out (4·m, 2): raw_xy_w (4, 2) + offsets (m,)·(cos, sin) yaw, leg-major [m]."""
    m = offsets.shape[0]
    for leg in range(4):
        for j in range(m):
            out[leg * m + j, 0] = raw_xy_w[leg, 0] + offsets[j] * cos_yaw
            out[leg * m + j, 1] = raw_xy_w[leg, 1] + offsets[j] * sin_yaw


@njit(cache=True)
def _choose(h, spacing, max_rise, order, centre0, shift, ground):
    """Per leg, the first candidate k of ``order`` whose probe intervals within ±2 of centre0 + k
    rise at most max_rise [m]: shift = k·spacing [m], ground = h at it; none: 0 and h at centre0."""
    for leg in range(4):
        shift[leg], ground[leg] = 0.0, h[leg, centre0]
        for k in order:
            centre = centre0 + k
            flat = True
            for j in range(centre - 2, centre + 2):  # intervals j..j+1 within ±d = ±2a
                if abs(h[leg, j + 1] - h[leg, j]) > max_rise:
                    flat = False
                    break
            if flat:
                shift[leg], ground[leg] = k * spacing, h[leg, centre]
                break
