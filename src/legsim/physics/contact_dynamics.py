"""Kernels that connect the contact layer to the multibody dynamics at one physics step.

Geometry (start of step): contact point p = c - r n of a sphere of radius r centred at c above a
plane with outward normal n, penetration δ = r - (n·c - d₀), translational Jacobian J (world)
and J_l = R J in the contact frame (rows t1, t2, n).

Dynamics (after the smooth forces are known): with M X = [J_lᵀ | f] solved by MuJoCo's own
factorisation (f = passive - bias + actuation), W = J_l M⁻¹ J_lᵀ, v_now = J_l q̇ and
v_free = v_now + h J_l M⁻¹ f; the contact layer then gives F and the generalized force J_lᵀ F.
"""

import numpy as np
from numba import njit

from legsim.physics.contact import solve_contacts
from legsim.physics.jacobian import point_jacobians


@njit(cache=True)
def contact_geometry(
    site_xpos, site_ids, radius, normal, plane_offset, frames, bodies, kinematics, point, depth, jac_w, jac_l
):
    """site_xpos: (nsite, 3) MuJoCo site positions; site_ids: (n,) sites at the sphere centres;
    radius: (n,) [m]; normal: (3,) plane normal;
    plane_offset: n·x of points on the plane [m]; frames: (n, 3, 3); bodies: (n,) body ids;
    kinematics: (subtree_com, body_rootid, body_dofadr, body_dofnum, dof_parentid, cdof).
    Writes point (n, 3), depth (n,), jac_w (n, 3, nv), jac_l (3n, nv)."""
    n = site_ids.shape[0]
    for i in range(n):
        center = site_xpos[site_ids[i]]
        depth[i] = radius[i] - (center @ normal - plane_offset)
        point[i] = center - radius[i] * normal
    subtree_com, rootid, dofadr, dofnum, parentid, cdof = kinematics
    point_jacobians(point, bodies, subtree_com, rootid, dofadr, dofnum, parentid, cdof, jac_w)
    for i in range(n):
        jac_l[3 * i : 3 * i + 3] = frames[i] @ jac_w[i]


@njit(cache=True)
def contact_step(solved, jac_l, qvel, depth, point, frames, state, params, dt, force_l, force_w, qfrc, slide_speed):
    """solved: (3n + 1, nv) rows of M⁻¹[J_lᵀ | f]ᵀ; state: (mode, anchor_w, slip_dir) of the
    contact layer. Writes force_l, force_w (n, 3) [N], qfrc (nv,) = J_lᵀ F [N, N·m] and
    slide_speed (n,) tangential speed of points in contact [m/s]; returns the distance slid
    during the step, Σ slide_speed·h [m]."""
    n = depth.shape[0]
    rows = 3 * n
    delassus = jac_l @ solved[:rows].T
    v_now = (jac_l @ qvel).reshape(n, 3)
    v_free = v_now + dt * (jac_l @ solved[rows]).reshape(n, 3)
    mode, anchor_w, slip_dir = state
    solve_contacts(depth, point, frames, v_now, v_free, delassus, mode, anchor_w, slip_dir, params, dt, force_l)
    qfrc[:] = jac_l.T @ force_l.ravel()
    slid = 0.0
    for i in range(n):
        force_w[i] = frames[i].T @ force_l[i]
        slide_speed[i] = np.hypot(v_now[i, 0], v_now[i, 1]) if mode[i] != 0 else 0.0
        slid += slide_speed[i] * dt
    return slid
