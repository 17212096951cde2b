"""Kernels that connect the contact layer to the multibody dynamics at one physics step.

Geometry (start of step): for a sphere of radius r centred at c, the terrain's compiled ground
query (:mod:`legsim.physics.terrain.ground_query`) gives the signed distance d of c from the ground and
the outward normal n under it; penetration δ = r - d, contact point p = c - r n, the local
frame R (rows t1, t2, n) from n, the translational Jacobian J (world) of the body's material
point at p, and J_l = R J in the contact frame.

Dynamics (after the smooth forces f = passive - bias + actuation are known): in the metric of
MuJoCo's implicit-damping Euler step M̃ = M + h·D (:mod:`legsim.physics.contact.mass_factor`),
W = J_l M̃⁻¹ J_lᵀ, v_now = J_l q̇ and v_free = v_now + h J_l M̃⁻¹ f; the contact layer then gives
F and the generalized force J_lᵀ F.

Material zones (``terrain.patches``): a :class:`MaterialPatches` of axis-aligned world rectangles,
each with its material's law; a point whose contact point lies in a rectangle (the first that
holds it) takes that law, any other the terrain's. Without patches the law is the one
ContactParams of floats, exactly as before.
"""

from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.physics.contact.layer import ContactMemory, ContactParams, MaterialPatches, solve_contacts
from legsim.physics.terrain.ground_query import GroundQuery, ground_distance
from legsim.physics.contact.jacobian import BodyTree, point_jacobians
from legsim.physics.contact.mass_factor import MassMetric, factor_damped, solve_lt


class ContactPoints(NamedTuple):
    """The n contact spheres: site_ids (n,) MuJoCo sites at their centres, bodies (n,) the bodies
    that carry them, radius (n,) [m]."""

    site_ids: np.ndarray
    bodies: np.ndarray
    radius: np.ndarray


class ContactGeometry(NamedTuple):
    """The geometry of the n points at the start of a step, written by :func:`contact_geometry`:
    frames (n, 3, 3) rows t1, t2, n; point (n, 3) contact points, world [m]; depth (n,)
    penetration [m]; jac_w (n, 3, nv) translational Jacobians, world; jac_l (3n, nv) the same in
    the contact frames."""

    frames: np.ndarray
    point: np.ndarray
    depth: np.ndarray
    jac_w: np.ndarray
    jac_l: np.ndarray


class ContactForces(NamedTuple):
    """What a contact step writes: force_l, force_w (n, 3) on the robot, contact frames and world
    [N]; qfrc (nv,) their generalized force J_lᵀ F [N, N·m]; slide_speed (n,) tangential speed of
    the points in contact [m/s]."""

    force_l: np.ndarray
    force_w: np.ndarray
    qfrc: np.ndarray
    slide_speed: np.ndarray


class ContactStep(NamedTuple):
    """Everything :func:`contact_step` reads and writes: metric (MassMetric of M + h·D), geometry
    (ContactGeometry, this step's), smooth (nv,) f = passive − bias + actuation [N, N·m], qvel (nv,)
    MuJoCo's velocities, memory (the layer's ContactMemory), law (ContactParams, the terrain's),
    patches (MaterialPatches), dt [s] and the outputs ``forces`` (ContactForces)."""

    metric: MassMetric
    geometry: ContactGeometry
    smooth: np.ndarray
    qvel: np.ndarray
    memory: ContactMemory
    law: ContactParams
    patches: MaterialPatches
    dt: float
    forces: ContactForces


@njit(cache=True)
def contact_geometry(site_xpos, points, ground, tree, geometry):
    """site_xpos: (nsite, 3) MuJoCo site positions; points: ContactPoints; ground: the terrain's
    GroundQuery; tree: BodyTree. Writes ``geometry`` (ContactGeometry); returns whether any point
    penetrates."""
    site_ids, radius = points.site_ids, points.radius
    frames, point, depth, jac_w, jac_l = geometry
    n = site_ids.shape[0]
    touching = False
    for i in range(n):
        center = site_xpos[site_ids[i]]
        distance, nx, ny, nz = ground_distance(ground, center[0], center[1], center[2])
        depth[i] = radius[i] - distance
        point[i, 0], point[i, 1], point[i, 2] = center[0] - radius[i] * nx, center[1] - radius[i] * ny, center[2] - radius[i] * nz
        contact_frame(nx, ny, nz, frames[i])
        touching |= depth[i] > 0.0
    point_jacobians(point, points.bodies, tree, jac_w)
    nv = jac_w.shape[2]
    for i in range(n):  # jac_l block i = frames[i] @ jac_w[i], as loops (no BLAS call overhead)
        for a in range(3):
            for c in range(nv):
                jac_l[3 * i + a, c] = (
                    frames[i, a, 0] * jac_w[i, 0, c] + frames[i, a, 1] * jac_w[i, 1, c] + frames[i, a, 2] * jac_w[i, 2, c]
                )
    return touching


@njit(cache=True)
def contact_step(step):
    """One contact solve on ``step`` (ContactStep): writes step.forces and step.memory; returns
    the distance slid during the step, Σ slide_speed·h [m].

    Only penetrating points take part in the solve (a point above the ground cannot push this
    step), so a trot solves two contacts, not four. With M̃ = M + h·D = Lᵀ d L and Y = L⁻ᵀ[J_lᵀ | f]:
    W = Yᵀ d⁻¹ Y over the active rows and J_l M̃⁻¹ f = Yᵀ d⁻¹ y_f."""
    metric, dt, qvel, smooth = step.metric, step.dt, step.qvel, step.smooth
    jac_l, depth, frames = step.geometry.jac_l, step.geometry.depth, step.geometry.frames
    mode, offset, slip_dir = step.memory
    force_l, force_w, qfrc, slide_speed = step.forces
    ld, rowadr, rownnz, colind, diag_inv = metric.ld, metric.rowadr, metric.rownnz, metric.colind, metric.diag_inv
    factor_damped(metric, dt)
    n, nv = depth.shape[0], jac_l.shape[1]
    active = np.flatnonzero(depth > 0.0)
    m = active.shape[0]
    rows = np.empty(3 * m, dtype=np.int64)
    for k in range(m):
        rows[3 * k : 3 * k + 3] = 3 * active[k] + np.arange(3)
    reduced, scaled = np.empty((3 * m + 1, nv)), np.empty((3 * m + 1, nv))  # Y rows, Y rows · d⁻¹
    for r in range(3 * m + 1):
        reduced[r] = jac_l[rows[r]] if r < 3 * m else smooth
        solve_lt(ld, rowadr, rownnz, colind, reduced[r])
        for q in range(nv):
            scaled[r, q] = reduced[r, q] * diag_inv[q]
    delassus = np.empty((3 * m, 3 * m))
    v_now, v_free = np.empty((m, 3)), np.empty((m, 3))
    for r in range(3 * m):
        for c in range(r, 3 * m):
            delassus[r, c] = delassus[c, r] = _dot(reduced[r], scaled[c], nv)
        v_now[r // 3, r % 3] = _dot(jac_l[rows[r]], qvel, nv)
        v_free[r // 3, r % 3] = v_now[r // 3, r % 3] + dt * _dot(scaled[r], reduced[3 * m], nv)
    sub = ContactMemory(mode[active], offset[active], slip_dir[active])
    sub_force = np.zeros((m, 3))
    if step.patches.rects.shape[0] == 0:
        solve_contacts(depth[active], v_now, v_free, delassus, sub, step.law, dt, sub_force)
    else:
        law = _point_laws(step.geometry.point[active], step.law, step.patches)
        solve_contacts(depth[active], v_now, v_free, delassus, sub, law, dt, sub_force)
    mode[:], force_l[:] = 0, 0.0
    mode[active], offset[active], slip_dir[active], force_l[active] = sub.mode, sub.offset, sub.slip_dir, sub_force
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
def _point_laws(points, law, patches):
    """ContactParams of (m,) arrays for m contact points (m, 3) world [m]: the law of the first
    patch holding each point's xy, else the terrain's ``law``."""
    m = points.shape[0]
    table = np.empty((8, m))
    base = (law.stiffness, law.damping, law.mu_static, law.mu_dynamic, law.tangential_stiffness,
            law.tangential_damping, law.stick_speed, law.transition_depth)
    for k in range(m):
        zone = patch_of(patches.rects, points[k, 0], points[k, 1])
        for f in range(8):
            table[f, k] = base[f] if zone < 0 else patches.laws[zone, f]
    return ContactParams(table[0], table[1], table[2], table[3], table[4], table[5], table[6], table[7])


@njit(cache=True)
def patch_of(rects, x, y):
    """Index of the first rectangle (p, 4) (x_min, x_max, y_min, y_max) holding (x, y), or −1."""
    for j in range(rects.shape[0]):
        if rects[j, 0] <= x <= rects[j, 1] and rects[j, 2] <= y <= rects[j, 3]:
            return j
    return -1


@njit(cache=True, fastmath={"reassoc", "contract"})
def _dot(a, b, n):
    """Σ a_k b_k over the first n entries (reassociated: the sum vectorises)."""
    total = 0.0
    for k in range(n):
        total += a[k] * b[k]
    return total


@njit(cache=True)
def contact_frame(nx, ny, nz, frame):
    """Local frame of the unit normal n into ``frame`` (3, 3), rows t1, t2, n: t1 = h × n / ‖·‖ with
    h = ŷ (x̂ where |n_y| ≥ 0.9), so t1 lies in the x-z plane on a slope along x; t2 = n × t1."""
    hx, hy = (0.0, 1.0) if abs(ny) < 0.9 else (1.0, 0.0)
    t1x, t1y, t1z = hy * nz, -hx * nz, hx * ny - hy * nx  # h × n with h_z = 0
    norm = np.sqrt(t1x * t1x + t1y * t1y + t1z * t1z)
    t1x, t1y, t1z = t1x / norm, t1y / norm, t1z / norm
    frame[0, 0], frame[0, 1], frame[0, 2] = t1x, t1y, t1z
    frame[1, 0], frame[1, 1], frame[1, 2] = ny * t1z - nz * t1y, nz * t1x - nx * t1z, nx * t1y - ny * t1x
    frame[2, 0], frame[2, 1], frame[2, 2] = nx, ny, nz
