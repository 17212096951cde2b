"""Translational Jacobians of points fixed on bodies, from MuJoCo's own kinematic quantities.

For a point p on body b, every dof d on the chain from b to the root (from the nearest body at
or above b that has dofs, walked through ``dof_parentid``) contributes the column

    J[:, d] = cdof_lin[d] + cdof_ang[d] × (p - subtree_com[root of b])

which is what mj_jac computes; doing it in one numba kernel for all contact points saves a
Python -> C round trip per point every physics step.
"""

from typing import NamedTuple

import numpy as np
from numba import njit


class BodyTree(NamedTuple):
    """MuJoCo's kinematic tree as the Jacobian needs it, named as in MjData / MjModel:
    subtree_com (nbody, 3) [m] and cdof (nv, 6) (data, refreshed by mj_step1), body_rootid,
    body_parentid, body_dofadr, body_dofnum (nbody,) and dof_parentid (nv,) (model, int64)."""

    subtree_com: np.ndarray
    body_rootid: np.ndarray
    body_parentid: np.ndarray
    body_dofadr: np.ndarray
    body_dofnum: np.ndarray
    dof_parentid: np.ndarray
    cdof: np.ndarray


@njit(cache=True)
def point_jacobians(points, bodies, tree, out):
    """points: (n, 3) world [m]; bodies: (n,) body ids; tree: BodyTree;
    out: (n, 3, nv) written with the translational Jacobians (columns off the chain are zero)."""
    subtree_com, body_rootid, body_parentid, body_dofadr, body_dofnum, dof_parentid, cdof = tree
    out[:] = 0.0
    for i in range(points.shape[0]):
        body = bodies[i]
        offset = points[i] - subtree_com[body_rootid[body]]
        while body > 0 and body_dofnum[body] == 0:  # a welded body moves with its parent's dofs
            body = body_parentid[body]
        dof = body_dofadr[body] + body_dofnum[body] - 1 if body_dofnum[body] > 0 else -1
        while dof >= 0:
            ang, lin = cdof[dof, 0:3], cdof[dof, 3:6]
            out[i, 0, dof] = lin[0] + ang[1] * offset[2] - ang[2] * offset[1]
            out[i, 1, dof] = lin[1] + ang[2] * offset[0] - ang[0] * offset[2]
            out[i, 2, dof] = lin[2] + ang[0] * offset[1] - ang[1] * offset[0]
            dof = dof_parentid[dof]
