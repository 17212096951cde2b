"""Point contacts in physical units: Kelvin-Voigt normal force and Coulomb friction with true
stiction, solved implicitly with an active set.

MuJoCo's soft contacts are mass-normalised and have one friction coefficient, so foot-ground
contact is our own layer (docs/architecture.md). Each step the plant hands over, per contact point i
(n points, local frame rows t1, t2, n with n the outward ground normal):

- ``depth`` δ_i: penetration of the foot into the ground at the start of the step [m],
- ``v_now`` and ``v_free``: contact-point velocity now and at the end of the step without any
  contact force [m/s], both (n, 3) local,
- ``W = J M⁻¹ Jᵀ`` (3n, 3n): the Delassus operator, so that v_end = v_free + h W F.

Normal force (never pulls):   F_n = k (δ + θ h δ̇') + c δ̇' ≥ 0,   δ̇' = -v_n'
Stick (anchor spring):        F_t = -k_t (e + θ h v_t') - c_t v_t',  |F_t| ≤ μs F_n
Slip:                         F_t = -μd F_n ŝ   (ŝ: unit sliding direction)

v is the velocity of the body's material point at the contact, and e the tangential offset
that point has slid since the contact stuck: e starts at zero and integrates e += h v_t' while
sticking, so a foot that rolls (material point at rest) feels no spring force, one that slides
does. With a ``transition_depth`` δt > 0 (soft ground, seed 001 §5.2) the normal stiffness
ramps in over the first δt of penetration instead of jumping to k at first contact:

    F_s(δ) = k·s(δ/δt)·δ,  c(δ) = c·s(δ/δt),  s(u) = 3u² − 2u³ on [0, 1], 1 beyond

(F_s = kδ exactly once δ ≥ δt, so the static sinkage is still m g/(n k)); the implicit spring
term then uses the tangent stiffness dF_s/dδ = k (s + u s'(u)) at the start of the step:
F_n = F_s(δ) + (θ h dF_s/dδ + c(δ)) δ̇'. The
spring is symplectic (θ = 0, no numerical loss of rebound energy) while the contact oscillation is
resolved (Ω² = h² k Σ_j |W_ij| ≤ 2) and blends towards trapezoidal (θ → 1/2, unconditionally
stable) when it is not; the dampers are always implicit. The active set moves contacts between
separated / stick / slip until forces and end velocities satisfy their mode:

- separated if the solved F_n < 0; brought back if it penetrates and its spring would push;
- stick -> slip when |F_t| > μs F_n (ŝ opposite to the force that stiction needed);
- slip -> stick when the sliding velocity would reverse within the step, or at the start of a
  step when it is below ``stick_speed``; a contact that lands faster than that lands sliding.

The solve is a numba kernel (small dense systems, scalar loops) because it runs every physics step.

The law's parameters are one :class:`ContactParams` for every point, built from the config in one
place (:func:`contact_params`) and owned by the plant; the kernels read them by name, through
:func:`at_point`, so a ContactParams of (n,) arrays (a material per point: terrain patches,
physics/contact/solve.py) is read as ``law.stiffness[i]`` and one of floats as it is.
"""

from typing import NamedTuple

import numpy as np
from numba import njit, types
from numba.extending import overload

from legsim.core.config.contact import ContactConfig
from legsim.core.config.terrain import PatchConfig, load_material
from legsim.physics.contact.small_linalg import lu_solve

NONE, STICK, SLIP = 0, 1, 2  # ContactMemory.mode
MAX_ACTIVE_SET_ITERATIONS = 12


class ContactParams(NamedTuple):
    """Contact material: stiffness [N/m], damping [N·s/m], friction coefficients [-],
    stiction anchor spring [N/m] and damper [N·s/m], re-stick speed [m/s], depth over which the
    normal stiffness ramps in [m] (0: full stiffness at first contact). Floats (the kernels take it
    as it is)."""

    stiffness: float
    damping: float
    mu_static: float
    mu_dynamic: float
    tangential_stiffness: float
    tangential_damping: float
    stick_speed: float
    transition_depth: float = 0.0


def at_point(value, i):
    """A law parameter at point i: the float itself (one material for every point) or value[i] of
    an (n,) array (a material per point). Compiled per type (numba overload)."""
    return value if np.ndim(value) == 0 else value[i]


@overload(at_point)
def _at_point(value, i):
    if isinstance(value, (types.Float, types.Integer)):
        return lambda value, i: value
    return lambda value, i: value[i]


def contact_params(cfg: ContactConfig) -> ContactParams:
    """The config's ``contact`` table (filled from the terrain's material pack) as the law's
    parameters: the one place the config becomes the contact law."""
    return ContactParams(**{name: float(value) for name, value in cfg.model_dump().items()})


class MaterialPatches(NamedTuple):
    """Material zones (physics/contact/solve.py): rects (p, 4) world x_min, x_max, y_min, y_max
    [m]; laws (p, 8) each zone's ContactParams in field order (SI units). p = 0: none."""

    rects: np.ndarray
    laws: np.ndarray


NO_PATCHES = MaterialPatches(np.zeros((0, 4)), np.zeros((0, len(ContactParams._fields))))


def material_patches(patches: tuple[PatchConfig, ...], cfg: ContactConfig) -> MaterialPatches:
    """The ``terrain.patches`` zones with their packs' laws (the pack's keys over the ``contact``
    section's own defaults, so a zone of ice is ice whatever the terrain's material; the re-stick
    speed, not a material's, is ``cfg``'s)."""
    if not patches:
        return NO_PATCHES
    defaults = {**ContactConfig().model_dump(), "stick_speed": cfg.stick_speed}
    laws = [contact_params(ContactConfig(**{**defaults, **load_material(p.material)})) for p in patches]
    rects = [(p.x[0], p.x[1], p.y[0], p.y[1]) for p in patches]
    return MaterialPatches(np.array(rects, dtype=float), np.array(laws, dtype=float))


class ContactMemory(NamedTuple):
    """What the contact layer remembers between steps, per point (n points): mode (n,) NONE / STICK
    / SLIP, offset (n, 2) the tangential slide since sticking in (t1, t2) [m], slip_dir (n, 2) the
    unit sliding direction in (t1, t2)."""

    mode: np.ndarray
    offset: np.ndarray
    slip_dir: np.ndarray


class ContactLayer:
    """State (mode and stiction anchor per point) and the implicit solve for n point contacts."""

    def __init__(self, params: ContactParams | None, n_points: int):
        if params is None and n_points > 0:
            raise ValueError("contact points need a contact law (Plant's contact=contact_params(cfg.contact))")
        self.params = params
        self.memory = ContactMemory(np.zeros(n_points, dtype=np.int64), np.zeros((n_points, 2)), np.zeros((n_points, 2)))
        self.mode, self.offset, self.slip_dir = self.memory

    def reset(self) -> None:
        self.mode[:] = NONE


@njit(cache=True)
def solve_contacts(depth, v_now, v_free, W, memory, law, dt, force):
    """Contact forces for one step of n points; writes ``force`` (n, 3) local [N] (t1, t2, n) and
    updates ``memory`` (ContactMemory of the n points) in place.

    depth: (n,) penetration [m]; v_now, v_free: (n, 3) local velocities now and at the end of the
    step without contact force [m/s]; W: (3n, 3n) local Delassus operator [1/kg];
    law: ContactParams; dt: step [s]."""
    mode, offset = memory.mode, memory.offset
    n = depth.shape[0]
    for i in range(n):
        speed = np.hypot(v_now[i, 0], v_now[i, 1])
        if depth[i] <= 0.0:
            mode[i] = NONE
        elif mode[i] != STICK:  # landing, or sliding: stick again once slow, else slide along v
            _activate(i, speed, v_now, memory, at_point(law.stick_speed, i))
    spring, k_normal, c_normal = _normal_law(depth, law)
    gain = _implicit_gains(W, law, k_normal, c_normal, dt, n)
    v_end = np.empty((n, 3))
    for _ in range(MAX_ACTIVE_SET_ITERATIONS):
        _solve_linear(spring, v_free, W, gain, memory, law, dt, force)
        _end_velocity(v_free, W, force, dt, v_end)
        if not _switch_modes(force, v_end, depth, spring, gain, memory, law):
            break
    _project(force, mode, law)
    _end_velocity(v_free, W, force, dt, v_end)
    for i in range(n):
        if mode[i] == STICK:
            offset[i, 0] += dt * v_end[i, 0]
            offset[i, 1] += dt * v_end[i, 1]


@njit(cache=True)
def _end_velocity(v_free, W, force, dt, v_end):
    """v_end = v_free + h W F, all (n, 3) local (W (3n, 3n))."""
    n = v_free.shape[0]
    for r in range(3 * n):
        s = 0.0
        for c in range(3 * n):
            s += W[r, c] * force[c // 3, c % 3]
        v_end[r // 3, r % 3] = v_free[r // 3, r % 3] + dt * s


@njit(cache=True)
def _activate(i, speed, velocity, memory, stick_speed):
    """Bring contact i into play: sticking (from zero offset) if it barely slides, else sliding
    along its tangential velocity."""
    mode, offset, slip_dir = memory
    if speed < stick_speed:
        mode[i] = STICK
        offset[i] = 0.0
    else:
        mode[i] = SLIP
        slip_dir[i, 0], slip_dir[i, 1] = velocity[i, 0] / speed, velocity[i, 1] / speed


@njit(cache=True)
def _normal_law(depth, law):
    """Per point: spring force F_s(δ) [N], tangent stiffness dF_s/dδ [N/m] and damping c(δ)
    [N·s/m] of the normal law (ContactParams) with its stiffness ramp over law.transition_depth
    = δt (module doc)."""
    n = depth.shape[0]
    spring, k_normal, c_normal = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        k, c, ramp = at_point(law.stiffness, i), at_point(law.damping, i), at_point(law.transition_depth, i)
        delta = max(depth[i], 0.0)
        if ramp > 0.0 and delta < ramp:
            u = delta / ramp
            s = u * u * (3.0 - 2.0 * u)
            spring[i], k_normal[i], c_normal[i] = k * s * delta, k * (s + u * 6.0 * u * (1.0 - u)), c * s
        else:
            spring[i], k_normal[i], c_normal[i] = k * delta, k, c
    return spring, k_normal, c_normal


@njit(cache=True)
def _implicit_gains(W, law, k_normal, c_normal, dt, n):
    """(3n,) gains d = θ k h + c per row (k, c: the normal law's tangent stiffness and damping
    for normal rows, the anchor spring's for tangential rows), θ from the resolved-oscillation
    test (Gershgorin)."""
    gain = np.empty(3 * n)
    for r in range(3 * n):
        normal = r % 3 == 2
        stiffness = k_normal[r // 3] if normal else at_point(law.tangential_stiffness, r // 3)
        damping = c_normal[r // 3] if normal else at_point(law.tangential_damping, r // 3)
        omega_h_sq = dt * dt * stiffness * np.sum(np.abs(W[r]))
        theta = min(max(0.5 * (1.0 - 2.0 / max(omega_h_sq, 1e-12)), 0.0), 0.5)
        gain[r] = theta * stiffness * dt + damping
    return gain


@njit(cache=True)
def _solve_linear(spring, v_free, W, gain, memory, law, dt, force):
    """Solve the linear system of the current modes (spring: (n,) F_s(δ) [N]); writes ``force``
    (n, 3)."""
    mode, offset, slip_dir = memory
    n = spring.shape[0]
    A = np.eye(3 * n)
    b = np.zeros(3 * n)
    for i in range(n):
        rows = (3 * i, 3 * i + 1, 3 * i + 2)
        if mode[i] == NONE:
            continue
        normal = rows[2]
        A[normal] += dt * gain[normal] * W[normal]
        b[normal] = spring[i] - gain[normal] * v_free[i, 2]
        for a in range(2):
            r = rows[a]
            if mode[i] == STICK:
                A[r] += dt * gain[r] * W[r]
                b[r] = -at_point(law.tangential_stiffness, i) * offset[i, a] - gain[r] * v_free[i, a]
            else:
                A[r, normal] = at_point(law.mu_dynamic, i) * slip_dir[i, a]
    force[:] = lu_solve(A, b).reshape(n, 3)


@njit(cache=True)
def _switch_modes(force, v_end, depth, spring, gain, memory, law):
    """Move contacts whose force or end velocity violates their mode; True if any changed."""
    mode, offset, slip_dir = memory
    changed = False
    for i in range(depth.shape[0]):
        normal, tangential = force[i, 2], np.hypot(force[i, 0], force[i, 1])
        if mode[i] != NONE and normal < 0.0:
            mode[i] = NONE
            changed = True
        elif mode[i] == NONE:
            if depth[i] > 0.0 and spring[i] - gain[3 * i + 2] * v_end[i, 2] > 0.0:
                speed = np.hypot(v_end[i, 0], v_end[i, 1])
                _activate(i, speed, v_end, memory, at_point(law.stick_speed, i))
                changed = True
        elif mode[i] == STICK and tangential > at_point(law.mu_static, i) * normal:
            mode[i] = SLIP
            slip_dir[i, 0], slip_dir[i, 1] = -force[i, 0] / tangential, -force[i, 1] / tangential
            changed = True
        elif mode[i] == SLIP and v_end[i, 0] * slip_dir[i, 0] + v_end[i, 1] * slip_dir[i, 1] < 0.0:
            mode[i] = STICK
            offset[i] = 0.0
            changed = True
    return changed


@njit(cache=True)
def _project(force, mode, law):
    """Safety net if the active set did not settle: no pulling, tangential force in the cone."""
    for i in range(force.shape[0]):
        if mode[i] == NONE or force[i, 2] < 0.0:
            force[i] = 0.0
            continue
        tangential = np.hypot(force[i, 0], force[i, 1])
        limit = at_point(law.mu_static, i) * force[i, 2]
        if tangential > limit:
            force[i, 0] *= limit / tangential
            force[i, 1] *= limit / tangential
