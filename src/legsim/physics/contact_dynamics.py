"""Kernels that connect the contact layer to the multibody dynamics at one physics step.

Geometry (start of step): contact point p = c - r n of a sphere of radius r centred at c above a
plane through the origin with outward normal n, penetration δ = r - n·c, the translational
Jacobian J (world) of the body's material point at p, and J_l = R J in the contact frame (rows
t1, t2, n).

Dynamics (after the smooth forces are known): with M X = [J_lᵀ | f] solved by MuJoCo's own
factorisation (f = passive - bias + actuation), W = J_l M⁻¹ J_lᵀ, v_now = J_l q̇ and
v_free = v_now + h J_l M⁻¹ f; the contact layer then gives F and the generalized force J_lᵀ F.
"""

import numpy as np
from numba import njit

from legsim.physics.contact import solve_contacts
from legsim.physics.jacobian import point_jacobians


@njit(cache=True)
def contact_geometry(site_xpos, site_ids, radius, normal, frames, bodies, kinematics, point, depth, jac_w, jac_l):
    """site_xpos: (nsite, 3) MuJoCo site positions; site_ids: (n,) sites at the sphere centres;
    radius: (n,) [m]; normal: (3,) normal of the ground plane through the origin; frames: (n, 3, 3);
    bodies: (n,) body ids;
    kinematics: (subtree_com, body_rootid, body_parentid, body_dofadr, body_dofnum, dof_parentid, cdof).
    Writes point (n, 3), depth (n,), jac_w (n, 3, nv), jac_l (3n, nv); returns whether any point
    penetrates."""
    n = site_ids.shape[0]
    touching = False
    for i in range(n):
        center = site_xpos[site_ids[i]]
        depth[i] = radius[i] - center @ normal
        point[i] = center - radius[i] * normal
        touching |= depth[i] > 0.0
    point_jacobians(point, bodies, *kinematics, jac_w)
    nv = jac_w.shape[2]
    for i in range(n):  # jac_l block i = frames[i] @ jac_w[i], as loops (no BLAS call overhead)
        for a in range(3):
            for c in range(nv):
                jac_l[3 * i + a, c] = (
                    frames[i, a, 0] * jac_w[i, 0, c] + frames[i, a, 1] * jac_w[i, 1, c] + frames[i, a, 2] * jac_w[i, 2, c]
                )
    return touching


@njit(cache=True)
def contact_step(
    solved, jac_l, qvel, depth, frames, mode, offset, slip_dir, params, dt, force_l, force_w, qfrc, slide_speed
):
    """solved: (3n + 1, nv) rows of M⁻¹[J_lᵀ | f]ᵀ; mode, offset, slip_dir: the contact layer's
    state. Writes force_l, force_w (n, 3) [N], qfrc (nv,) = J_lᵀ F [N, N·m] and
    slide_speed (n,) tangential speed of points in contact [m/s]; returns the distance slid
    during the step, Σ slide_speed·h [m].

    Only penetrating points take part in the solve (a point above the ground cannot push this
    step), so a trot solves two contacts, not four."""
    n, nv = depth.shape[0], jac_l.shape[1]
    active = np.flatnonzero(depth > 0.0)
    m = active.shape[0]
    rows = np.empty(3 * m, dtype=np.int64)
    for k in range(m):
        rows[3 * k : 3 * k + 3] = 3 * active[k] + np.arange(3)
    delassus = np.empty((3 * m, 3 * m))
    v_now, v_free = np.empty((m, 3)), np.empty((m, 3))
    for r in range(3 * m):
        for c in range(3 * m):
            delassus[r, c] = _dot(jac_l[rows[r]], solved[rows[c]], nv)
        v_now[r // 3, r % 3] = _dot(jac_l[rows[r]], qvel, nv)
        v_free[r // 3, r % 3] = v_now[r // 3, r % 3] + dt * _dot(jac_l[rows[r]], solved[3 * n], nv)
    sub_mode, sub_offset, sub_slip = mode[active], offset[active], slip_dir[active]
    sub_force = np.zeros((m, 3))
    solve_contacts(depth[active], v_now, v_free, delassus, sub_mode, sub_offset, sub_slip, params, dt, sub_force)
    mode[:], force_l[:] = 0, 0.0
    mode[active], offset[active], slip_dir[active], force_l[active] = sub_mode, sub_offset, sub_slip, sub_force
    for c in range(nv):
        total = 0.0
        for r in range(3 * m):
            total += jac_l[rows[r], c] * sub_force[r // 3, r % 3]
        qfrc[c] = total
    slid = 0.0
    slide_speed[:] = 0.0
    for k in range(m):
        i = active[k]
        for a in range(3):
            force_w[i, a] = frames[i, 0, a] * force_l[i, 0] + frames[i, 1, a] * force_l[i, 1] + frames[i, 2, a] * force_l[i, 2]
        slide_speed[i] = np.hypot(v_now[k, 0], v_now[k, 1]) if mode[i] != 0 else 0.0
        slid += slide_speed[i] * dt
    for i in range(n):
        if depth[i] <= 0.0:
            force_w[i] = 0.0
    return slid


@njit(cache=True)
def _dot(a, b, n):
    total = 0.0
    for k in range(n):
        total += a[k] * b[k]
    return total
