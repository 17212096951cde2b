"""Point contacts in physical units: Kelvin-Voigt normal force and Coulomb friction with true
stiction, solved implicitly with an active set.

MuJoCo's soft contacts are mass-normalised and have one friction coefficient, so foot-ground
contact is our own layer (see DESIGN.md). Each step the plant hands over, per contact point i
(n points, local frame rows t1, t2, n with n the outward ground normal):

- ``depth`` δ_i: penetration of the foot into the ground at the start of the step [m],
- ``v_now`` and ``v_free``: contact-point velocity now and at the end of the step without any
  contact force [m/s], both (n, 3) local,
- ``W = J M⁻¹ Jᵀ`` (3n, 3n): the Delassus operator, so that v_end = v_free + h W F.

Normal force (never pulls):   F_n = k (δ + θ h δ̇') + c δ̇' ≥ 0,   δ̇' = -v_n'
Stick (anchor spring):        F_t = -k_t (e + θ h v_t') - c_t v_t',  |F_t| ≤ μs F_n
Slip:                         F_t = -μd F_n ŝ   (ŝ: unit sliding direction)

The spring is symplectic (θ = 0, no numerical loss of rebound energy) while the contact
oscillation is resolved (Ω² = h² k W_ii ≤ 2) and blends towards trapezoidal (θ → 1/2,
unconditionally stable) when it is not; the dampers are always implicit. The active set moves
contacts between separated / stick / slip until the forces satisfy their constraints.
"""

from dataclasses import dataclass

import numpy as np

NONE, STICK, SLIP = 0, 1, 2
MAX_ACTIVE_SET_ITERATIONS = 12


@dataclass(frozen=True)
class ContactParams:
    """Contact material: stiffness [N/m], damping [N·s/m], friction coefficients [-],
    stiction anchor spring [N/m] and damper [N·s/m], re-stick speed [m/s]."""

    stiffness: float
    damping: float
    mu_static: float
    mu_dynamic: float
    tangential_stiffness: float
    tangential_damping: float
    stick_speed: float


class ContactLayer:
    """State (mode and stiction anchor per point) and the implicit solve for n point contacts."""

    def __init__(self, params: ContactParams, n_points: int, dt: float):
        self.params = params
        self.dt = dt
        self.n = n_points
        self.mode = np.zeros(n_points, dtype=np.int8)  # NONE / STICK / SLIP
        self.anchor_w = np.zeros((n_points, 3))  # stiction anchors on the ground, world [m]
        self.slip_dir = np.zeros((n_points, 2))  # unit sliding direction in (t1, t2)
        self._eye = np.eye(3 * n_points)
        self._normal_rows = np.arange(n_points) * 3 + 2

    def reset(self) -> None:
        self.mode[:] = NONE

    def solve(self, depth, point_w, frames, v_now, v_free, W) -> np.ndarray:
        """Contact forces for this step.

        depth: (n,) penetration [m]; point_w: (n, 3) contact points, world [m];
        frames: (n, 3, 3) rows t1, t2, n (world); v_now, v_free: (n, 3) local [m/s];
        W: (3n, 3n) local Delassus operator [1/kg].
        Returns F: (n, 3) local forces on the robot [N] (t1, t2, n).
        """
        self._update_modes(depth, point_w, v_now)
        offset = np.einsum("nij,nj->ni", frames[:, :2, :], point_w - self.anchor_w)  # (n, 2) [m]
        gain = self._implicit_gains(W)
        force = np.zeros((self.n, 3))
        for _ in range(MAX_ACTIVE_SET_ITERATIONS):
            force = self._solve_linear(depth, offset, v_free, W, gain)
            v_end = (v_free.reshape(-1) + self.dt * W @ force.reshape(-1)).reshape(self.n, 3)
            if not self._switch_modes(force, v_end, depth, gain, point_w, offset):
                break
        return self._project(force)

    def _update_modes(self, depth, point_w, v_now) -> None:
        touching = depth > 0.0
        self.mode[~touching] = NONE
        speed = np.linalg.norm(v_now[:, :2], axis=1)
        slow = speed < self.params.stick_speed
        self._activate(touching & (self.mode == NONE), slow, point_w, v_now, speed)
        resting = (self.mode == SLIP) & slow
        self.mode[resting] = STICK
        self.anchor_w[resting] = point_w[resting]
        sliding = self.mode == SLIP
        self.slip_dir[sliding] = v_now[sliding, :2] / speed[sliding, None]

    def _activate(self, which, slow, point_w, v_tangential, speed) -> None:
        """Bring contacts into play: sticking if they barely slide, else sliding along their
        tangential velocity (a foot that lands while moving lands sliding)."""
        stick, slip = which & slow, which & ~slow
        self.mode[stick] = STICK
        self.anchor_w[stick] = point_w[stick]
        self.mode[slip] = SLIP
        self.slip_dir[slip] = v_tangential[slip, :2] / speed[slip, None]

    def _implicit_gains(self, W) -> np.ndarray:
        """(3n,) damping-like gains d = θ k h + c per row, θ from the resolved-oscillation test."""
        p, h = self.params, self.dt
        stiffness = np.tile([p.tangential_stiffness, p.tangential_stiffness, p.stiffness], self.n)
        damping = np.tile([p.tangential_damping, p.tangential_damping, p.damping], self.n)
        omega_h_sq = h * h * stiffness * np.abs(W).sum(axis=1)  # Gershgorin bound on (ω h)²
        theta = np.clip(0.5 * (1.0 - 2.0 / np.maximum(omega_h_sq, 1e-12)), 0.0, 0.5)
        return theta * stiffness * h + damping

    def _solve_linear(self, depth, offset, v_free, W, gain) -> np.ndarray:
        p, h, n = self.params, self.dt, self.n
        A = self._eye + h * gain[:, None] * W
        b = -gain * v_free.reshape(-1)
        b[self._normal_rows] += p.stiffness * depth
        b_t = b.reshape(n, 3)[:, :2]
        b_t -= p.tangential_stiffness * offset
        for i in np.flatnonzero(self.mode != STICK):
            rows = slice(3 * i, 3 * i + 2)
            A[rows] = self._eye[rows]
            b[rows] = 0.0
            if self.mode[i] == SLIP:
                A[rows, 3 * i + 2] = p.mu_dynamic * self.slip_dir[i]
            else:
                A[3 * i + 2] = self._eye[3 * i + 2]
                b[3 * i + 2] = 0.0
        return np.linalg.solve(A, b).reshape(n, 3)

    def _switch_modes(self, force, v_end, depth, gain, point_w, offset) -> bool:
        """Move contacts whose force or end velocity violates their mode; True if any changed.

        force: (n, 3) solved forces; v_end: (n, 3) end-of-step velocities that they produce.
        """
        p = self.params
        separating = (self.mode != NONE) & (force[:, 2] < 0.0)
        spring = p.stiffness * depth - gain[self._normal_rows] * v_end[:, 2]
        pressing = (self.mode == NONE) & (depth > 0.0) & (spring > 0.0)
        tangential = np.linalg.norm(force[:, :2], axis=1)
        breaking = (self.mode == STICK) & ~separating & (tangential > p.mu_static * force[:, 2])
        reversing = (self.mode == SLIP) & ~separating & (np.sum(v_end[:, :2] * self.slip_dir, axis=1) < 0.0)
        self.mode[separating] = NONE
        speed = np.linalg.norm(v_end[:, :2], axis=1)
        self._activate(pressing, speed < p.stick_speed, point_w, v_end, np.maximum(speed, 1e-12))
        self.mode[breaking] = SLIP
        self.slip_dir[breaking] = -force[breaking, :2] / tangential[breaking, None]
        self.mode[reversing] = STICK
        self.anchor_w[reversing] = point_w[reversing]
        offset[reversing | pressing] = 0.0
        return bool((separating | pressing | breaking | reversing).any())

    def _project(self, force) -> np.ndarray:
        """Safety net if the active set did not settle: no pulling, tangential force in the cone."""
        force[:, 2] = np.maximum(force[:, 2], 0.0)
        force[self.mode == NONE] = 0.0
        limit = self.params.mu_static * force[:, 2]
        tangential = np.linalg.norm(force[:, :2], axis=1)
        over = tangential > limit
        force[over, :2] *= (limit[over] / tangential[over])[:, None]
        return force
