"""Feed-forward torques from the model quantities the loop hands over.

The joint rows of the floating-base dynamics M q̈ + C q̇ + G = S τ + Σ Jᵢᵀ Fᵢ with q̈ = 0 give the
joint torques that hold the legs against gravity and Coriolis while the stance feet push with
forces F_i:

    τ_ff = b_j - Σ_(i in stance) J_(i,j)ᵀ F_i,    F_i = m g / n_stance · ẑ

where b_j are the joint rows of the bias C q̇ + G and J_(i,j) the joint columns of foot i's
contact-point Jacobian. The equal split carries the weight (Σ F_z = m g) but balances the trunk's
moments only when the centre of mass is above the stance feet's centroid; the remainder (e.g.
2.6 N·m of pitch on the default robot, whose COM is 2.2 cm behind the feet) is left to the
feedback controller.
"""

import numpy as np
from numba import njit

from legsim.core.constants import GRAVITY


def gravity_feedforward(bias, foot_jac_w, stance, total_mass, joint_dofs, out=None) -> np.ndarray:
    """bias: (nv,) C q̇ + G [N, N·m]; foot_jac_w: (4, 3, nv) world contact Jacobians;
    stance: (4,) bool support legs; total_mass [kg]; joint_dofs: (12,) dof indices of the joints.
    Returns (12,) feed-forward joint torques [N·m], written into ``out`` when given."""
    torque = np.empty(len(joint_dofs)) if out is None else out
    gravity_feedforward_into(bias, foot_jac_w, stance, total_mass * GRAVITY, joint_dofs, torque)
    return torque


@njit(cache=True)
def gravity_feedforward_into(bias, foot_jac_w, stance, weight, joint_dofs, torque):
    """The kernel of :func:`gravity_feedforward` for compiled callers: weight m g [N], torque (12,)
    written."""
    n_stance = np.count_nonzero(stance)
    support = weight / n_stance if n_stance else 0.0
    for j in range(joint_dofs.shape[0]):
        dof = joint_dofs[j]
        torque[j] = bias[dof]
        for i in range(stance.shape[0]):
            if stance[i]:
                torque[j] -= support * foot_jac_w[i, 2, dof]


@njit(cache=True)
def force_feedforward_into(bias, foot_jac_w, forces_w, joint_dofs, torque):
    """τ_ff = b_j − Σ_i J_(i,j)ᵀ F_i for given contact forces forces_w (n, 3) [N] on the robot,
    world (zero rows: swing feet), e.g. a balance QP's (task/quadruped/balance_qp.py); foot_jac_w
    (n, 3, nv); torque (12,) written [N·m]."""
    for j in range(joint_dofs.shape[0]):
        dof = joint_dofs[j]
        torque[j] = bias[dof]
        for i in range(forces_w.shape[0]):
            for a in range(3):
                torque[j] -= foot_jac_w[i, a, dof] * forces_w[i, a]
