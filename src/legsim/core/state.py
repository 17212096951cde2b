"""The state the loop hands to the task and control layers: numpy arrays only."""

from dataclasses import dataclass, fields
from typing import NamedTuple

import numpy as np


@dataclass
class RobotState:
    """The robot at the start of a physics step.

    The plant refreshes one RobotState in place every step: copy what you keep.

    time_s: simulation time [s]
    q, qd: (nj,) joint angles [rad] and rates [rad/s]
    base_pos_w: (3,) trunk position, world [m]; base_quat: (4,) trunk orientation (w, x, y, z);
    base_rpy: (3,) the same as roll, pitch, yaw [rad] (ZYX) (all three stay at their initial
    values for a model without a free root joint)
    base_linvel_w: (3,) trunk linear velocity, world [m/s]; base_angvel_b: (3,) body rates [rad/s]
    mass_matrix: (nv, nv) M(q) [kg, kg·m]; bias: (nv,) C(q, q̇)q̇ + G(q) [N, N·m]
    foot_pos_w: (n, 3) foot centres, world [m]; foot_jac_w: (n, 3, nv) translational Jacobians of
    the feet's contact points, world
    foot_contact: (n,) bool, in contact during the last step; foot_force_w: (n, 3) last contact
    force on the robot, world [N]
    """

    time_s: float
    q: np.ndarray
    qd: np.ndarray
    base_pos_w: np.ndarray
    base_quat: np.ndarray
    base_rpy: np.ndarray
    base_linvel_w: np.ndarray
    base_angvel_b: np.ndarray
    mass_matrix: np.ndarray
    bias: np.ndarray
    foot_pos_w: np.ndarray
    foot_jac_w: np.ndarray
    foot_contact: np.ndarray
    foot_force_w: np.ndarray

    def arrays(self) -> "StateArrays":
        """Its arrays as one kernel argument (valid while none of them is replaced: the plant and
        the loop only ever write into them)."""
        return StateArrays(*(getattr(self, name) for name in StateArrays._fields))

    @classmethod
    def zeros(cls, n_joints: int, n_feet: int, nv: int) -> "RobotState":
        """A state of the right shapes: zeros, identity orientation."""
        z = np.zeros
        return cls(
            0.0, z(n_joints), z(n_joints), z(3), np.array([1.0, 0.0, 0.0, 0.0]), z(3), z(3), z(3), z((nv, nv)),
            z(nv), z((n_feet, 3)), z((n_feet, 3, nv)), z(n_feet, dtype=bool), z((n_feet, 3)),
        )


# The arrays of a RobotState (the same buffers, named as there), for the kernels that fill or
# read one; mass_matrix is left out (MuJoCo fills it). RobotState.arrays() builds one.
StateArrays = NamedTuple(
    "StateArrays", [(f.name, np.ndarray) for f in fields(RobotState) if f.name not in ("time_s", "mass_matrix")]
)
