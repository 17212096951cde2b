"""The ground plane under the feet, estimated from the stance feet, and the frame the quadruped
plans in on it (terrain-aware posture, seed 002 §5 / seed 003 §4: attitude-relative foot
trajectories).

Estimate. Each foot's centre in the estimate's world frame, p_w = x̂ + R̂ p_b (p_b from the leg
FK of the encoder angles, R̂, x̂ the estimated trunk attitude and position), is remembered while
that foot is in stance; a plane z = z0 + a·x + b·y is fitted through the four remembered points
(least squares, so a trot's two swing feet count with their last stance position) and its
gradient, turned into the heading frame (x along the trunk's heading, z up), is low-passed with
time constant ``filter_s``. A constant offset (the foot radius) does not change a, b.

Hysteresis. Below ``LEVEL_BELOW_RAD`` the ground is taken as level (the estimate's spread while
trotting on flat ground is a fraction of a degree; an IMU failure tilts it by up to 4°), and it
stays taken as sloped down to
``RELEASE_BELOW_RAD``; the gradient used moves towards its target at no more than
``GRADIENT_RATE`` per second. So flat ground plans exactly as before and the change to a slope is
a ramp, not a step.

The planning frame P. With the gradient (a, b) in the heading frame, the plane's axes in the
gravity-aligned heading frame are R_p = R_y(θ) R_x(φ) with θ = −atan a, sin φ = b/√(1+a²+b²)
(x̂_p along the slope in the heading direction, ẑ_p the plane's normal). The planners plan in P as
on flat ground: the ground at −body_height, stance feet sliding back along x̂_p, swings lifted
along ẑ_p. :meth:`GroundPlane.to_trunk` maps those targets into the trunk frame:

- the COM over the support polygon in the gravity direction: the footprint is shifted by
  o = h (ĝ_p + ẑ) (h = body_height, ĝ_p = R_pᵀ(0, 0, −1)), so its centre lies h straight below
  the trunk centre along gravity (o = 0 on level ground);
- ``attitude`` "terrain": the trunk parallel to the plane, p_b = p_p + o (the legs stand along
  gravity, all the same length h); "level": the trunk level, p_b = R_p (p_p + o) (the legs
  differ in length by the slope over the footprint).
"""

from typing import Literal, NamedTuple

import numpy as np
from numba import njit

from legsim.core.linalg3 import inverse3
from legsim.core.rotations import quat_matrix

LEVEL_BELOW_RAD = np.deg2rad(5.0)  # [rad] estimated slopes below this are taken as level
RELEASE_BELOW_RAD = np.deg2rad(2.5)  # [rad] a slope taken as sloped stays so down to this
GRADIENT_RATE = np.tan(np.deg2rad(20.0))  # [1/s] fastest change of the gradient used (≈ 20°/s)

Attitude = Literal["level", "terrain"]


def plane_axes(gradient: np.ndarray) -> np.ndarray:
    """(3, 3) R_p: the axes of the plane z = a x + b y (gradient (2,) = (a, b) [-]) as columns in
    the heading frame: x̂_p along the plane above x̂, ẑ_p its upward unit normal."""
    a, b = float(gradient[0]), float(gradient[1])
    theta, phi = -np.arctan(a), np.arcsin(b / np.sqrt(1.0 + a * a + b * b))
    ct, st, cp, sp = np.cos(theta), np.sin(theta), np.cos(phi), np.sin(phi)
    ry = np.array([[ct, 0.0, st], [0.0, 1.0, 0.0], [-st, 0.0, ct]])
    rx = np.array([[1.0, 0.0, 0.0], [0.0, cp, -sp], [0.0, sp, cp]])
    return ry @ rx


@njit(cache=True)
def slope_of(gradient: np.ndarray) -> float:
    """The steepest inclination of the plane with gradient (2,) [-]: atan |∇z| [rad]."""
    return np.arctan(np.hypot(gradient[0], gradient[1]))


class PlaneTrack(NamedTuple):
    """The estimate's state, updated in place by :func:`_observe`: feet_w (4, 3) each foot's last
    stance position [m]; estimate, used (2,) the filtered gradient and the one planned with [-];
    sloped (1,) bool; blend: the low-pass's weight per update [-]; max_change: the largest change
    of ``used`` per update [-]."""

    feet_w: np.ndarray
    estimate: np.ndarray
    used: np.ndarray
    sloped: np.ndarray
    blend: float
    max_change: float


@njit(cache=True)
def _observe(track, feet_b, stance, base_pos_w, quat, yaw):
    """One update of ``track`` (PlaneTrack) from feet_b (4, 3) trunk frame [m], stance (4,), the
    trunk's position (3,) [m], quaternion (4,) (w, x, y, z) and yaw [rad]; returns whether the
    gradient used changed. The plane fit is the least squares of z = z0 + a x + b y by its normal
    equations."""
    rot = quat_matrix(quat)
    feet_w = track.feet_w
    normal, rhs = np.zeros((3, 3)), np.zeros(3)
    for i in range(4):
        if stance[i] or np.isnan(feet_w[i, 0]):  # a foot not seen in stance yet: where it is (the start pose stands)
            for a in range(3):
                feet_w[i, a] = base_pos_w[a] + rot[a, 0] * feet_b[i, 0] + rot[a, 1] * feet_b[i, 1] + rot[a, 2] * feet_b[i, 2]
        row = (1.0, feet_w[i, 0], feet_w[i, 1])
        for r in range(3):
            rhs[r] += row[r] * feet_w[i, 2]
            for c in range(3):
                normal[r, c] += row[r] * row[c]
    inverse = np.empty((3, 3))
    inverse3(normal, inverse)
    a_w = inverse[1, 0] * rhs[0] + inverse[1, 1] * rhs[1] + inverse[1, 2] * rhs[2]
    b_w = inverse[2, 0] * rhs[0] + inverse[2, 1] * rhs[1] + inverse[2, 2] * rhs[2]
    c, s = np.cos(yaw), np.sin(yaw)
    estimate, used = track.estimate, track.used
    estimate[0] += track.blend * (c * a_w + s * b_w - estimate[0])
    estimate[1] += track.blend * (-s * a_w + c * b_w - estimate[1])
    track.sloped[0] = slope_of(estimate) >= (RELEASE_BELOW_RAD if track.sloped[0] else LEVEL_BELOW_RAD)
    dx = (estimate[0] if track.sloped[0] else 0.0) - used[0]
    dy = (estimate[1] if track.sloped[0] else 0.0) - used[1]
    size = np.hypot(dx, dy)
    if size == 0.0:
        return False
    scale = min(1.0, track.max_change / size)
    used[0] += scale * dx
    used[1] += scale * dy
    return True


class GroundPlane:
    """The filtered ground-plane estimate and the planning frame P it defines (module doc).

    attitude: "terrain" or "level"; body_height: trunk centre above the ground along gravity [m];
    filter_s: time constant of the gradient's low-pass [s]; dt: update period [s]."""

    def __init__(self, attitude: Attitude, body_height: float, filter_s: float, dt: float):
        self.attitude, self.body_height = attitude, float(body_height)
        self.track = PlaneTrack(np.full((4, 3), np.nan), np.zeros(2), np.zeros(2), np.zeros(1, dtype=np.bool_),
                                min(1.0, dt / filter_s) if filter_s > 0 else 1.0, GRADIENT_RATE * dt)
        self.estimate = self.track.estimate  # filtered gradient (a, b), heading frame [-]
        self.used = self.track.used  # the gradient the planning frame uses [-]
        self.max_change = self.track.max_change
        self._axes, self._offset = np.eye(3), np.zeros(3)

    @property
    def active(self) -> bool:
        """Whether P differs from the level heading frame (False: the planners' targets are used as
        they are, bit for bit)."""
        return bool(self.used[0] != 0.0 or self.used[1] != 0.0)

    def start(self, gradient_h: np.ndarray) -> None:
        """Begin on a known plane (the start pose on the terrain): gradient (2,) heading frame [-]
        (the feet are remembered from the first update on, when all four stand)."""
        self.estimate[:] = gradient_h
        self.track.sloped[0] = slope_of(self.estimate) >= LEVEL_BELOW_RAD
        self.used[:] = self.estimate if self.track.sloped[0] else 0.0
        self._refresh()

    def observe(self, feet_b: np.ndarray, stance: np.ndarray, base_pos_w: np.ndarray, base_quat: np.ndarray,
                yaw: float) -> None:
        """One update: feet_b (4, 3) foot centres relative to the trunk centre, trunk frame [m];
        stance (4,) bool the feet on the ground; the estimated trunk position (3,) [m], attitude
        quaternion (4,) and yaw [rad]."""
        if _observe(self.track, feet_b, stance, base_pos_w, base_quat, yaw):
            self._refresh()

    def to_trunk(self, feet_p: np.ndarray) -> np.ndarray:
        """Foot targets (k, 3) in P [m] -> (k, 3) in the trunk frame [m] (module doc)."""
        shifted = feet_p + self._offset
        return shifted @ self._axes.T if self.attitude == "level" else shifted

    def normal_w(self, yaw: float) -> np.ndarray:
        """(3,) the upward unit normal of the plane used, world, for a trunk heading yaw [rad]."""
        c, s = np.cos(yaw), np.sin(yaw)
        normal_h = self._axes[:, 2]
        return np.array([c * normal_h[0] - s * normal_h[1], s * normal_h[0] + c * normal_h[1], normal_h[2]])

    def trunk_axes(self) -> np.ndarray:
        """(3, 3) the trunk's target attitude in the heading frame (columns: its axes)."""
        return self._axes if self.attitude == "terrain" else np.eye(3)

    def world_height(self, xy_w: np.ndarray, yaw: float) -> np.ndarray:
        """Height [m] of the plane used (through the world origin) at world points xy (k, 2) [m]
        for a trunk heading ``yaw`` [rad] (the gradient turned from the heading into the world)."""
        c, s = np.cos(yaw), np.sin(yaw)
        a, b = self.used
        return xy_w @ np.array([c * a - s * b, s * a + c * b])

    def _refresh(self) -> None:
        self._axes = plane_axes(self.used)
        gravity_p = -self._axes[2, :]  # R_pᵀ (0, 0, −1)
        self._offset = self.body_height * (gravity_p + np.array([0.0, 0.0, 1.0]))
