"""Acceptance 3 (issue 4): joint friction with stiction against its closed forms and MuJoCo.

One link on a vertical hinge (gravity off), joint inertia J = M_jj (link about the axis + armature),
a constant torque τ and friction F_s = 0.35 N·m breakaway, F_c = 0.12 N·m + b·ω running,
b = 0.008 N·m·s/rad (seed 001 §3.2):

    held:      |τ| < F_s from rest → the joint does not move (creep < 1e-4 rad in 1 s)
    running:   J ω̇ = τ − F_c − b ω     (ω > 0)
    stopping:  τ = 0 from ω0 > 0:  ω(t) = (ω0 + F_c/b) e^(−b t/J) − F_c/b,
               at rest after t_stop = (J/b)·ln(1 + b ω0/F_c), then stays at rest (no chatter;
               the model halves the last ~1e-3 rad/s each step, as its joint_friction.py says)

and, for a sinusoidal torque that sticks and slips, the same trajectory as MuJoCo's own exact
friction-loss constraint switched between F_s and F_c at the same stick speed.
"""

import mujoco
import numpy as np
import pytest
from hinge import hinge_spec

from legsim.physics.actuation.joint_friction import FrictionParams, JointFriction

DT = 1e-3  # [s]
FRICTION = FrictionParams(static_torque=0.35, coulomb_torque=0.12, viscous=0.008, stick_speed=1e-5)
ARMATURE = 6.0e-5 * 9.0**2  # [kg·m²] reflected rotor inertia I_rotor·N²


def hinge() -> tuple[mujoco.MjModel, mujoco.MjData]:
    """Vertical hinge, 1 kg at 0.1 m: J = 1e-3 + 1·0.1² + armature = 0.01586 kg·m²."""
    model = hinge_spec(DT, ARMATURE)[0].compile()
    return model, mujoco.MjData(model)


def joint_inertia(model: mujoco.MjModel, data: mujoco.MjData) -> float:
    mujoco.mj_forward(model, data)
    return float(data.M[model.M_rowadr[0] + model.M_rownnz[0] - 1])


def simulate(torque, duration_s: float, qvel0: float = 0.0) -> tuple[np.ndarray, np.ndarray, float]:
    """Our friction; torque: a constant [N·m] or a function of time. Returns q, q̇ after each
    step (n,) and J."""
    model, data = hinge()
    data.qvel[0] = qvel0
    inertia = joint_inertia(model, data)
    friction = JointFriction(model, data, np.array([0]), FRICTION)
    n = round(duration_s / DT)
    q, qd = np.zeros(n), np.zeros(n)
    for k in range(n):
        friction.update()
        data.ctrl[0] = torque(k * DT) if callable(torque) else torque
        mujoco.mj_step(model, data)
        q[k], qd[k] = data.qpos[0], data.qvel[0]
    return q, qd, inertia


@pytest.mark.parametrize("torque", [0.3, -0.349, 0.349])
def test_torque_below_breakaway_holds(torque):
    """|τ| < F_s from rest: |q| < 1e-4 rad after 1 s (creep bound τ/(F_s/ω_s)·t ≈ 1e-5 rad)."""
    q, qd, _ = simulate(torque, 1.0)
    assert np.abs(q).max() < 1e-4
    assert np.abs(qd).max() < FRICTION.stick_speed


def test_torque_above_breakaway_moves():
    """τ = 0.36 N·m > F_s: the joint breaks away and runs, ω(1 s) > 0.5·(τ − F_c)/J·0.9 s."""
    q, qd, inertia = simulate(0.36, 1.0)
    assert qd[-1] > 0.5 * (0.36 - FRICTION.coulomb_torque) / inertia * 0.9


@pytest.mark.parametrize("torque", [0.5, -1.5])
def test_running_friction_matches_coulomb_plus_viscous(torque):
    """Once moving (|ω| > 0.05 rad/s), the acceleration over every step equals
    (τ − sign(ω)·F_c − b·ω⁺)/J within 1 % (ω⁺: end of the step, where MuJoCo's implicit damping
    evaluates it)."""
    q, qd, inertia = simulate(torque, 0.6)
    accel = np.diff(qd) / DT
    moving = np.abs(qd[:-1]) > 0.05
    expected = (torque - np.sign(qd[1:]) * FRICTION.coulomb_torque - FRICTION.viscous * qd[1:]) / inertia
    assert moving.sum() > 400
    np.testing.assert_allclose(accel[moving], expected[moving], rtol=0.01)


def test_stops_without_chatter_and_stays():
    """τ = 0 from ω0 = 2 rad/s: ω follows (ω0 + F_c/b)e^(−bt/J) − F_c/b within 1 % of ω0; 2 ms after
    t_stop = (J/b)·ln(1 + b ω0/F_c) the joint is below 1e-3 rad/s (halving each step) and 15 ms
    after, stuck (|ω| < ω_s); ω never changes sign and the joint then holds its angle to 1e-6 rad
    for the rest of the second."""
    omega0 = 2.0
    q, qd, inertia = simulate(0.0, 1.0, qvel0=omega0)
    b, f_c = FRICTION.viscous, FRICTION.coulomb_torque
    t = DT * np.arange(1, len(qd) + 1)
    t_stop = inertia / b * np.log(1 + b * omega0 / f_c)
    before = t < t_stop - 0.002
    expected = (omega0 + f_c / b) * np.exp(-b * t / inertia) - f_c / b
    np.testing.assert_allclose(qd[before], expected[before], atol=0.01 * omega0)
    assert np.all(np.abs(qd[t > t_stop + 0.002]) < 1e-3)
    after = t > t_stop + 0.015
    assert np.all(np.abs(qd[after]) < FRICTION.stick_speed)
    assert np.all(qd >= 0.0)
    assert np.ptp(q[after]) < 1e-6


def test_stick_slip_matches_mujoco_frictionloss_constraint():
    """Torque pulses ±0.5 N·m (> F_s) for 30 ms every 0.3 s, 0.05 N·m (< F_c) in between: the
    joint breaks away, slips, coasts to a stop and sticks, four times. Reference: MuJoCo's
    friction-loss constraint (exact, bounded Coulomb force) with frictionloss F_s while a step
    starts below ω_s, F_c otherwise, solimp 0.9999 and solref 2 ms (tight holding), dof_damping b.
    Ours differs by one thing: its stiction absorbs the whole torque of the step in which it breaks
    away (it cannot know that torque beforehand), an impulse deficit of (τ − F_s)·dt. So: speeds
    agree within Δv = (τ − F_s)·dt/J (+1 %); the stick intervals agree to 1 % of the steps; each
    pulse moves the joint as far within 2·Δv/v_peak + 0.5 % with v_peak = (τ − F_c)·30 ms/J
    (the distance goes as v²)."""

    def torque(t):
        sign = 1.0 if int(t / 0.3) % 2 == 0 else -1.0
        return sign * 0.5 if t % 0.3 < 0.03 else 0.05

    q, qd, inertia = simulate(torque, 1.2)
    model, data = hinge()
    dof = 0
    model.dof_damping[dof] = FRICTION.viscous
    model.dof_solimp[dof] = [0.9999, 0.9999, 0.001, 0.5, 2.0]
    model.dof_solref[dof] = [0.002, 1.0]
    q_ref, qd_ref = np.zeros_like(q), np.zeros_like(q)
    for k in range(len(q)):
        stuck = abs(data.qvel[dof]) < FRICTION.stick_speed
        model.dof_frictionloss[dof] = FRICTION.static_torque if stuck else FRICTION.coulomb_torque
        data.ctrl[0] = torque(k * DT)
        mujoco.mj_step(model, data)
        q_ref[k], qd_ref[k] = data.qpos[0], data.qvel[0]
    deficit = (0.5 - FRICTION.static_torque) * DT / inertia
    assert np.abs(qd - qd_ref).max() < 1.01 * deficit
    stuck, stuck_ref = np.abs(qd) < FRICTION.stick_speed, np.abs(qd_ref) < FRICTION.stick_speed
    assert all(stuck_ref[k : k + 300].sum() > 100 for k in range(0, 1200, 300))  # sticks in every period
    assert np.mean(stuck != stuck_ref) < 0.01
    v_peak = (0.5 - FRICTION.coulomb_torque) * 0.03 / inertia
    moved, moved_ref = q[299::300] - np.r_[0.0, q[299:-1:300]], q_ref[299::300] - np.r_[0.0, q_ref[299:-1:300]]
    np.testing.assert_allclose(moved, moved_ref, rtol=2 * deficit / v_peak + 0.005)


def test_reversal_above_breakaway_does_not_stick():
    """ω0 = +0.5 rad/s against τ = −1 N·m (> F_s): the joint decelerates at (τ − F_c − bω)/J,
    passes through zero without a stuck step (every step changes ω by at least 90 % of
    dt·(|τ| − F_s)/J) and accelerates backwards at (τ + F_c − bω)/J, each within 1 % away from the
    reversal step and from the second step on (the first has no acceleration to extrapolate)."""
    q, qd, inertia = simulate(-1.0, 0.2, qvel0=0.5)
    accel = np.diff(np.r_[0.5, qd]) / DT
    assert np.all(np.abs(accel) * DT > 0.9 * DT * (1.0 - FRICTION.static_torque) / inertia)
    sign_prev = np.sign(np.r_[0.5, qd[:-1]])
    same_sign = sign_prev == np.sign(qd)
    same_sign[0] = False
    reversal = np.flatnonzero(~same_sign[1:])[0] + 1
    same_sign[reversal - 1 : reversal + 2] = False  # the steps next to the zero crossing
    expected = (-1.0 - np.sign(qd) * FRICTION.coulomb_torque - FRICTION.viscous * qd) / inertia
    assert np.count_nonzero(sign_prev != np.sign(qd)) == 1
    np.testing.assert_allclose(accel[same_sign], expected[same_sign], rtol=0.01)
