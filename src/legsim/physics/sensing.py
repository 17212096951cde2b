"""What the plant senses at the start of a step, in one compiled call: the contact geometry (per
point: the terrain's height and normal under it, penetration, local frame, Jacobian) and a
copy of the state into the RobotState arrays, with a check that the state is still sane.

MuJoCo's automatic reset on bad states is switched off (see physics/model/build.py), so a blow-up shows
here as a non-finite or huge (> MAX_STATE) position or velocity."""

from numba import njit

from legsim.core.rotations import quat_to_rpy
from legsim.physics.contact.solve import contact_geometry

MAX_STATE = 1e8  # |qpos| [m, rad] or |qvel| [m/s, rad/s] beyond this is a divergence


@njit(cache=True)
def sense(
    floating, qpos, qvel, qfrc_bias, site_xpos, qpos_idx, dof_idx, site_ids, radius, ground_kind, ground_geom,
    ground_grid, frames, site_body, kinematics, mode, force_w, point, depth, jac_l, q, qd, base_pos, base_quat, base_rpy, base_linvel, base_angvel,
    bias, foot_pos, foot_jac, foot_contact, foot_force,
):
    """Contact geometry and the state copy; returns (any point touching, index of the first bad
    qvel entry or -1, index of the first bad qpos entry or -1)."""
    touching = contact_geometry(
        site_xpos, site_ids, radius, ground_kind, ground_geom, ground_grid, frames, site_body, kinematics, point, depth,
        foot_jac, jac_l,
    )
    for j in range(q.shape[0]):
        q[j], qd[j] = qpos[qpos_idx[j]], qvel[dof_idx[j]]
    if floating:
        base_pos[:], base_quat[:] = qpos[0:3], qpos[3:7]
        base_linvel[:], base_angvel[:] = qvel[0:3], qvel[3:6]
        base_rpy[:] = quat_to_rpy(base_quat)
    bias[:] = qfrc_bias
    for i in range(site_ids.shape[0]):
        foot_pos[i] = site_xpos[site_ids[i]]
        foot_contact[i] = mode[i] != 0
        foot_force[i] = force_w[i]
    return touching, _first_bad(qvel), _first_bad(qpos)


@njit(cache=True)
def _first_bad(values):
    for i in range(values.shape[0]):
        if not abs(values[i]) < MAX_STATE:  # also catches NaN
            return i
    return -1
