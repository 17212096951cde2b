"""Stance-force balance controller (``gait.stance_control = "qp_balance"``): the single-rigid-body
balance QP the field uses for dynamic gaits (MIT Cheetah 3's balance controller; Focchi et al.,
"High-slope terrain locomotion for torque-controlled quadruped robots", 2017).

The trunk and legs are one rigid body of mass m and inertia I (world frame) at the COM c; the
stance feet at p_i push with forces f_i (the ground's force on the robot, world). Newton-Euler
with q̈ of the legs neglected:

    A f = b,   A = [ I₃ … I₃ ; [p_1 − c]× … [p_n − c]× ]  (6 × 3n),
    b = [ m (a_des + g ẑ) ; I ω̇_des ]

with the desired accelerations from PD laws toward the plan (heading frame turned to world):
a_des,xy = K_v (v_cmd − v) (the velocity toward the command), a_des,z = K_pz (z_des − z) − K_dz ż
(trunk height above the stance feet), ω̇_des = K_pR (θ_des − θ) + K_dR (ω_des − ω) for roll and
pitch (θ_des: the gait's attitude target, level by default) and K_dR (ψ̇_cmd − ψ̇) for yaw. The
forces minimise

    ‖A f − b‖²_S + α ‖f‖²

subject to the friction pyramid of every stance foot, |f_x|, |f_y| ≤ μ' f_z with μ' = μ_s ·
FRICTION_SAFETY (the pyramid inscribed in the cone: μ'/√2 would be the exact inscription, the
safety factor covers it and the slip the foot must not start), and FZ_MIN ≤ f_z ≤ FZ_MAX. Swing
feet carry nothing (their variables are left out). A dense QP of at most 12 variables: DAQP
through qpsolvers (as the crawl's COM plan, task/quadruped/com_plan.py).

Numpy only (no MuJoCo): the loop maps the forces to joint torques τ = b_j − Σ J_iᵀ f_i through the
feet's Jacobians (control/feedforward.py) as the feed-forward on top of the joint controller.
"""

from dataclasses import dataclass

import numpy as np

from legsim.core.constants import GRAVITY

FRICTION_SAFETY = 0.6  # μ' = μ_s · this
FZ_MIN, FZ_MAX = 5.0, 250.0  # [N] normal-force bounds of a stance foot
ALPHA = 1e-3  # force regularisation α [1/N² relative to S]
PACE_SWAY_M = 0.01  # [m] amplitude of the pace's lateral sway toward its support pair
S_DIAG = np.array([1.0, 1.0, 1.0, 20.0, 20.0, 10.0])  # wrench weights: forces [1/N²], moments [1/(N·m)²]


@dataclass(frozen=True)
class BalanceGains:
    """PD gains of the desired trunk motion: velocity [1/s], height [1/s², 1/s], attitude
    [1/s², 1/s]."""

    velocity: float = 6.0
    height_p: float = 50.0
    height_d: float = 5.0
    attitude_p: float = 250.0
    attitude_d: float = 30.0


def skew(v: np.ndarray) -> np.ndarray:
    """[v]× (3, 3): [v]× w = v × w."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def wrench_matrix(feet_from_com_w: np.ndarray) -> np.ndarray:
    """A (6, 3n) of the n stance feet's positions relative to the COM (n, 3) [m], world."""
    n = feet_from_com_w.shape[0]
    a = np.zeros((6, 3 * n))
    for i in range(n):
        a[:3, 3 * i:3 * i + 3] = np.eye(3)
        a[3:, 3 * i:3 * i + 3] = skew(feet_from_com_w[i])
    return a


def solve_forces(feet_from_com_w: np.ndarray, wrench_w: np.ndarray, mu: float,
                 alpha: float = ALPHA, s_diag: np.ndarray = S_DIAG,
                 fz_bounds: tuple[float, float] = (FZ_MIN, FZ_MAX)) -> np.ndarray:
    """The forces (n, 3) [N, world] of the n stance feet (feet_from_com_w (n, 3) [m]) that best
    give the wrench b = wrench_w (6,) [N, N·m] (force, moment about the COM) within the friction
    pyramid μ (already with its safety factor) and the normal-force bounds [N]."""
    from qpsolvers import solve_qp

    n = feet_from_com_w.shape[0]
    if n == 0:
        return np.zeros((0, 3))
    a = wrench_matrix(feet_from_com_w)
    weighted = a.T * s_diag  # Aᵀ S
    p = 2.0 * (weighted @ a + alpha * np.eye(3 * n))
    q = -2.0 * weighted @ wrench_w
    g = np.zeros((4 * n, 3 * n))
    for i in range(n):  # ±f_x − μ f_z ≤ 0, ±f_y − μ f_z ≤ 0
        for row, (axis, sign) in enumerate(((0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0))):
            g[4 * i + row, 3 * i + axis] = sign
            g[4 * i + row, 3 * i + 2] = -mu
    lower = np.tile([-np.inf, -np.inf, fz_bounds[0]], n)
    upper = np.tile([np.inf, np.inf, fz_bounds[1]], n)
    x = solve_qp(p, q, g, np.zeros(4 * n), lb=lower, ub=upper, solver="daqp")
    if x is None:  # infeasible bounds cannot happen (f = (0, 0, FZ_MIN) is feasible); numerical failure
        x = np.tile([0.0, 0.0, max(fz_bounds[0], wrench_w[2] / n)], n)
    return x.reshape(n, 3)


def sway_velocity(phase: float, left_offset: float, duty: float, frequency_hz: float,
                  amplitude_m: float = PACE_SWAY_M) -> float:
    """The pace's lateral sway as a velocity [m/s] (heading frame, +y left): the trunk at
    y = A cos(2π(φ − φ_L)), over the left pair at the middle of its stance φ_L = duty/2 − offset_L
    [cycles] and over the right pair half a cycle later, so v_y = −2π f A sin(2π(φ − φ_L))."""
    mid_left = duty / 2.0 - left_offset
    return float(-2.0 * np.pi * frequency_hz * amplitude_m * np.sin(2.0 * np.pi * (phase - mid_left)))


class BalanceController:
    """mass [kg], inertia_b (3, 3) [kg·m²] about the COM in the trunk frame; mu_static: the ground's
    μ_s; height_m: the trunk centre's target above the stance feet's centres [m]."""

    def __init__(self, mass: float, inertia_b: np.ndarray, mu_static: float, height_m: float,
                 gains: BalanceGains = BalanceGains()):
        self.mass, self.inertia_b = float(mass), np.asarray(inertia_b, dtype=float)
        self.mu = float(mu_static) * FRICTION_SAFETY
        self.height, self.gains = float(height_m), gains
        self.attitude_target = np.zeros(2)  # roll, pitch [rad] (the gait's body motion)
        self.lateral_velocity_offset = 0.0  # [m/s] heading frame, added to the command (the pace's sway)

    def desired_wrench(self, rot_wb: np.ndarray, rpy: np.ndarray, angvel_b: np.ndarray, base_z: float,
                       linvel_w: np.ndarray, feet_z: float, command: np.ndarray) -> np.ndarray:
        """b (6,) [N, N·m] world: rot_wb (3, 3) the trunk's orientation, rpy (3,) [rad], angvel_b
        (3,) [rad/s] body rates, base_z [m], linvel_w (3,) [m/s], feet_z: the stance feet's mean
        height [m], command (3,) vx, vy [m/s] heading frame, yaw rate [rad/s]."""
        k = self.gains
        c, s = np.cos(rpy[2]), np.sin(rpy[2])
        vx, vy = command[0], command[1] + self.lateral_velocity_offset
        v_cmd_w = np.array([c * vx - s * vy, s * vx + c * vy])
        acc = np.empty(3)
        acc[:2] = k.velocity * (v_cmd_w - linvel_w[:2])
        acc[2] = k.height_p * (feet_z + self.height - base_z) - k.height_d * linvel_w[2]
        omega_w = rot_wb @ angvel_b
        # roll and pitch errors turned from the heading frame to the world (small angles)
        err_h = self.attitude_target - rpy[:2]
        rate_h = np.array([c * omega_w[0] + s * omega_w[1], -s * omega_w[0] + c * omega_w[1]])
        alpha_h = k.attitude_p * err_h - k.attitude_d * rate_h
        alpha_w = np.array([c * alpha_h[0] - s * alpha_h[1], s * alpha_h[0] + c * alpha_h[1],
                            k.attitude_d * (command[2] - omega_w[2])])
        inertia_w = rot_wb @ self.inertia_b @ rot_wb.T
        return np.concatenate([self.mass * (acc + [0.0, 0.0, GRAVITY]), inertia_w @ alpha_w])

    def forces(self, stance: np.ndarray, feet_w: np.ndarray, com_w: np.ndarray, wrench_w: np.ndarray) -> np.ndarray:
        """(4, 3) foot forces [N] world (zero rows for swing feet): stance (4,) bool, feet_w (4, 3)
        foot positions [m], com_w (3,) [m], wrench_w (6,) the desired wrench."""
        out = np.zeros((len(stance), 3))
        out[stance] = solve_forces(feet_w[stance] - com_w, wrench_w, self.mu)
        return out
