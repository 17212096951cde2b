"""What the plant senses at the start of a step, in one compiled call: the contact geometry (per
point: the terrain's height and normal under it, penetration, local frame, Jacobian) and a
copy of the state into the RobotState arrays, with a check that the state is still sane.

MuJoCo's automatic reset on bad states is switched off (see physics/model/build.py), so a blow-up shows
here as a non-finite or huge (> MAX_STATE) position or velocity."""

from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.core.rotations import quat_to_rpy
from legsim.core.state import StateArrays
from legsim.physics.contact.jacobian import BodyTree
from legsim.physics.contact.solve import ContactGeometry, ContactPoints, contact_geometry
from legsim.physics.terrain.ground_query import GroundQuery

MAX_STATE = 1e8  # |qpos| [m, rad] or |qvel| [m/s, rad/s] beyond this is a divergence


class Sensing(NamedTuple):
    """What :func:`sense` reads and writes. MuJoCo's data (after mj_step1): qpos (nq,), qvel (nv,),
    qfrc_bias (nv,), site_xpos (nsite, 3); floating: the model's first joint is a free root
    joint; qpos_idx, dof_idx (nj,): the joints' addresses in qpos and qvel; points, ground, tree:
    the contact spheres, the terrain's ground query and MuJoCo's kinematic tree; geometry: the
    contact geometry it writes; contact_mode (n,) and contact_force_w (n, 3) [N]: the contact
    layer's modes and world forces of the last step; state: the RobotState it fills."""

    qpos: np.ndarray
    qvel: np.ndarray
    qfrc_bias: np.ndarray
    site_xpos: np.ndarray
    floating: bool
    qpos_idx: np.ndarray
    dof_idx: np.ndarray
    points: ContactPoints
    ground: GroundQuery
    tree: BodyTree
    geometry: ContactGeometry
    contact_mode: np.ndarray
    contact_force_w: np.ndarray
    state: StateArrays


@njit(cache=True)
def sense(s):
    """Contact geometry and the state copy on ``s`` (Sensing); returns (any point touching, index
    of the first bad qvel entry or -1, index of the first bad qpos entry or -1)."""
    qpos, qvel, state = s.qpos, s.qvel, s.state
    touching = contact_geometry(s.site_xpos, s.points, s.ground, s.tree, s.geometry)
    q, qd, qpos_idx, dof_idx = state.q, state.qd, s.qpos_idx, s.dof_idx
    for j in range(q.shape[0]):
        q[j], qd[j] = qpos[qpos_idx[j]], qvel[dof_idx[j]]
    if s.floating:
        state.base_pos_w[:], state.base_quat[:] = qpos[0:3], qpos[3:7]
        state.base_linvel_w[:], state.base_angvel_b[:] = qvel[0:3], qvel[3:6]
        state.base_rpy[:] = quat_to_rpy(state.base_quat)
    state.bias[:] = s.qfrc_bias
    site_ids, mode, force_w = s.points.site_ids, s.contact_mode, s.contact_force_w
    for i in range(site_ids.shape[0]):
        state.foot_pos_w[i] = s.site_xpos[site_ids[i]]
        state.foot_contact[i] = mode[i] != 0
        state.foot_force_w[i] = force_w[i]
    return touching, _first_bad(qvel), _first_bad(qpos)


@njit(cache=True)
def _first_bad(values):
    for i in range(values.shape[0]):
        if not abs(values[i]) < MAX_STATE:  # also catches NaN
            return i
    return -1
