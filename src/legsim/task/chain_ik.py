"""Numeric IK of a serial 3-joint leg of any layout: damped least squares (Levenberg-Marquardt,
seed 000 §3.3.3), warm-started from the last solution, with the joint ranges enforced.

The leg is described at q = 0 in the trunk frame (product of exponentials): joint anchors c_i
(3,), unit axes a_i (3,), foot centre p0 (3,). With R_i = Rot(a_i, q_i) (Rodrigues),

    p(q) = c_1 + R_1 (c_2 − c_1 + R_2 (c_3 − c_2 + R_3 (p0 − c_3)))

and the Jacobian column i is ω_i × (p − c_i(q)), ω_i and c_i(q) the axis and anchor of joint i
after the joints above it have turned. One LM step solves (Jᵀ J + λ² I) Δq = Jᵀ e for the error
e = p_target − p(q), then clips q to its range. It stops when |e| < ``tol_m`` (converged) or
after ``max_iter`` steps (λ adapts, see chain_ik); a target that does not converge (outside the workspace, or against a
joint limit) is reported as unreachable, the best q found kept, as leg_ik's workspace check does.
"""

from dataclasses import dataclass

import numpy as np

TOL_M = 1e-9  # [m] foot position error that counts as converged
DAMPING_M = 1e-3  # λ [m]: the step stays bounded near singular (straight) legs
MAX_ITER = 100
MAX_STEP_RAD = 0.3  # largest joint change per step: a far Gauss-Newton jump can land on a limit and stall


@dataclass(frozen=True)
class LegChain:
    """anchor_b, axis_b: (3, 3) joint anchors [m] and unit axes at q = 0, trunk frame, abad
    first; foot_b: (3,) foot centre at q = 0 [m]; q_lower, q_upper: (3,) ranges [rad]."""

    anchor_b: np.ndarray
    axis_b: np.ndarray
    foot_b: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray


def rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rodrigues: R = I + sin θ K + (1 − cos θ) K², K the cross-product matrix of the unit axis."""
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def chain_fk(chain: LegChain, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """q: (3,) [rad] -> foot centre (3,) [m] and Jacobian (3, 3) [m/rad], trunk frame."""
    rot = np.eye(3)
    anchors, axes = np.empty((3, 3)), np.empty((3, 3))
    origin = chain.anchor_b[0]
    for i in range(3):
        if i > 0:
            origin = origin + rot @ (chain.anchor_b[i] - chain.anchor_b[i - 1])
        anchors[i], axes[i] = origin, rot @ chain.axis_b[i]
        rot = rot @ rotation(chain.axis_b[i], q[i])
    foot = origin + rot @ (chain.foot_b - chain.anchor_b[2])
    jac = np.cross(axes, foot - anchors).T
    return foot, jac


def chain_ik(chain: LegChain, target_b: np.ndarray, q_start: np.ndarray, tol_m: float = TOL_M,
             max_iter: int = MAX_ITER, damping_m: float = DAMPING_M) -> tuple[np.ndarray, bool, int]:
    """Solve p(q) = target_b (3,) [m] from q_start (3,) [rad] (the last solution). Returns q (3,)
    [rad], reachable (converged to tol_m inside the ranges) and the number of LM steps taken.

    λ adapts as in Levenberg-Marquardt: a step that lowers |e| is taken and λ² quartered
    (towards Gauss-Newton, quadratic convergence near the solution); one that does not is refused
    and λ² multiplied by 16 (towards a short gradient step). Steps are capped at MAX_STEP_RAD."""
    q = np.clip(np.asarray(q_start, dtype=float), chain.q_lower, chain.q_upper)
    lam_sq = damping_m * damping_m
    foot, jac = chain_fk(chain, q)
    error = target_b - foot
    cost = float(error @ error)
    for step in range(max_iter):
        if cost < tol_m * tol_m:
            return q, True, step
        dq = np.linalg.solve(jac.T @ jac + lam_sq * np.eye(3), jac.T @ error)
        dq *= min(1.0, MAX_STEP_RAD / max(float(np.abs(dq).max()), 1e-300))
        q_new = np.clip(q + dq, chain.q_lower, chain.q_upper)
        foot_new, jac_new = chain_fk(chain, q_new)
        error_new = target_b - foot_new
        cost_new = float(error_new @ error_new)
        if cost_new < cost:
            q, jac, error, cost = q_new, jac_new, error_new, cost_new
            lam_sq = max(lam_sq * 0.25, 1e-12)
        else:
            lam_sq *= 16.0
    return q, cost < tol_m * tol_m, max_iter
