"""Joint friction with stiction: breakaway F_s, running F_c + b·|ω| (seed 001 §3.2), as MuJoCo
joint damping chosen anew every step.

MuJoCo's Euler integrator treats dof_damping D implicitly: (M + dt·D) q̇⁺ = M q̇ + dt·f, so the
damping torque over a step is −D·q̇⁺, evaluated at the end of the step, coupled through the full
M(q) and unconditionally stable. A Coulomb friction F·sign(ω) is the damping D = F/|ω| (secant),
which holds over a step if ω is taken at the step's end. Each step predicts the speed the joint
would reach without dry friction, ω_f = ω + dt·(α + f/J), from the last step's acceleration
α = (ω − ω_prev)/dt, the dry friction that acted in it f = (D_prev − b)·ω, and J = M_jj the
joint's inertia; with Δ = dt·F_c/J the speed the running friction takes off in one step:

    stuck    |ω| < ω_s (the stick speed):   D = b + F_s/ω_s
    running  otherwise:                     D = b + F_c / max(|ω_f| − Δ, |ω|/2, ω_s)

|ω_f| − Δ is the predicted end speed with the running friction. In steady running this
extrapolates the acceleration; after a breakaway (f was the holding torque) it gives (τ − F_c)/J
at once; a reversal under a torque above F_s passes through zero without sticking. The floor |ω|/2
bounds the friction at 2·F_c should the joint keep its speed against the prediction (its true
inertia, coupled through M(q) and the contacts, is not M_jj), so a moving joint is never locked;
a joint coming to rest (|τ| < F_c) then loses more than half its speed per step and sticks within
a few steps once below ω_s.

A stuck joint under a torque τ < F_s creeps at τ/D < ω_s (1e-5 rad/s by default) and breaks away
when τ exceeds F_s (its speed then exceeds ω_s); a running joint feels F_c + b·|ω|; the friction
never reverses a speed by itself (implicit damping only shrinks it), so a joint coming to rest
(|τ| < F_c) stops without chatter and sticks. Limitation: a joint that reverses under a torque
between F_c and F_s passes through zero with F_c instead of sticking at the reversal (sticking
there needs an exact stop within one step: with a huge D that locks joints whose prediction is off,
which on the quadruped throws the contact layer, whose W = J M⁻¹ Jᵀ does not know D, out of step
and the robot falls). The step in which a stuck joint breaks away absorbs that step's whole torque
(an impulse deficit (τ − F_s)·dt); other errors are of the order of one step's change of
acceleration (torque steps, impacts).

Unlike MuJoCo's frictionloss constraint (exact and bounded, but 12 constraint rows cost ~20 µs per
step on the quadruped, ~10 µs when rows are only opened near zero speed), this adds one small
kernel per step (~1 µs) and MuJoCo's factorisation of M + dt·D, which the viscous part needs
anyway. The update must run before mj_step1: the passive force −D·q̇ (step1) and the implicit
integration (mj_step2) must see the same D. It owns dof_damping of its joints.

Whoever predicts the step's motion from M⁻¹ (the contact layer) must use (M + dt·D)⁻¹ instead
(:mod:`legsim.physics.contact.mass_factor`): a stuck joint is then as stiff for the prediction as it is in
the step; with M alone the contact forces of a standing robot alternate from step to step (±1-3 N
of 119 N measured).
"""

from dataclasses import dataclass

from typing import NamedTuple

import mujoco
import numpy as np
from numba import njit

from legsim.core.kernel_args import bind

SPEED_FLOOR = 0.5  # the running D never exceeds F_c/(0.5·|ω|): at most 2·F_c if the joint keeps its speed


@dataclass(frozen=True)
class FrictionParams:
    """Breakaway F_s [N·m], running Coulomb F_c [N·m], viscous b [N·m·s/rad], stick speed [rad/s]."""

    static_torque: float
    coulomb_torque: float
    viscous: float
    stick_speed: float


class FrictionLaw(NamedTuple):
    """The kernel's constants: static_torque, coulomb_torque [N·m], viscous [N·m·s/rad],
    stick_speed [rad/s] (FrictionParams) and dt the physics step [s]."""

    static_torque: float
    coulomb_torque: float
    viscous: float
    stick_speed: float
    dt: float


class FrictionBuffers(NamedTuple):
    """The kernel's arrays: MuJoCo's qvel (nv,), data.M (nC,) and dof_damping (nv,) (written);
    dof_idx (n,) the joints' dofs and diag_adr (n,) their diagonal entries in data.M; speed_prev (n,)
    [rad/s] and torque (n,) [N·m] the joints' own (JointFriction)."""

    qvel: np.ndarray
    mass: np.ndarray
    damping: np.ndarray
    dof_idx: np.ndarray
    diag_adr: np.ndarray
    speed_prev: np.ndarray
    torque: np.ndarray


class JointFriction:
    """Friction on the joints at ``dof_idx`` (n,) of a MuJoCo model, through its dof_damping."""

    def __init__(self, model: mujoco.MjModel, data: mujoco.MjData, dof_idx: np.ndarray, params: FrictionParams):
        self.params = params
        self.dof_idx = np.asarray(dof_idx, dtype=np.int64)
        n = len(self.dof_idx)
        self.speed_prev = np.zeros(n)  # joint speed at the start of the previous step [rad/s]
        self.torque = np.zeros(n)  # friction torque applied over the last step, −D·q̇⁺ [N·m]
        law = FrictionLaw(float(params.static_torque), float(params.coulomb_torque), float(params.viscous),
                          float(params.stick_speed), float(model.opt.timestep))
        all_diag_adr = (model.M_rowadr + model.M_rownnz - 1).astype(np.int64)  # diagonal of data.M, (nv,)
        self._buffers = FrictionBuffers(data.qvel, data.M, model.dof_damping, self.dof_idx, all_diag_adr[self.dof_idx],
                                        self.speed_prev, self.torque)
        self._update = bind(_update_damping, law, self._buffers)
        self.reset()

    def reset(self) -> None:
        """Start from the current joint speeds (no history; M need not be computed yet): a joint at
        rest is stuck, a moving one runs at F_c."""
        p, qvel, damping = self.params, self._buffers.qvel, self._buffers.damping
        speed = np.abs(qvel[self.dof_idx])
        self.speed_prev[:] = qvel[self.dof_idx]
        stuck = speed < p.stick_speed
        damping[self.dof_idx] = p.viscous + np.where(stuck, p.static_torque / p.stick_speed,
                                                     p.coulomb_torque / np.maximum(speed, p.stick_speed))
        self.torque[:] = 0.0

    def update(self) -> None:
        """Set dof_damping for the coming step (call before mj_step1); fills ``torque`` with the
        friction of the step that just ended."""
        self._update()


@njit(cache=True)
def _update_damping(law, buffers):
    """New dof_damping of the joints (module docstring) and the friction of the last step
    (FrictionLaw law, FrictionBuffers buffers)."""
    static, coulomb, viscous, stick_speed, dt = law
    qvel, mass, damping, dof_idx, diag_adr, speed_prev, torque = buffers
    for j in range(dof_idx.shape[0]):
        dof = dof_idx[j]
        speed = qvel[dof]
        torque[j] = -damping[dof] * speed
        inertia = mass[diag_adr[j]]
        per_inertia = dt / inertia if inertia > 0.0 else 0.0  # M is zero until MuJoCo first computes it
        dry = (damping[dof] - viscous) * speed  # dry friction that acted over the last step
        free = speed + (speed - speed_prev[j]) + per_inertia * dry  # end speed without dry friction
        coulomb_step = per_inertia * coulomb  # speed the running friction removes in one step
        if abs(speed) < stick_speed:
            damping[dof] = viscous + static / stick_speed
        else:
            damping[dof] = viscous + coulomb / max(abs(free) - coulomb_step, SPEED_FLOOR * abs(speed), stick_speed)
        speed_prev[j] = speed
