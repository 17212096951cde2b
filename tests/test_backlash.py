"""Acceptance 4 (issue 4): gear backlash, a dead band of width b between rotor and link.

One link on a vertical hinge (gravity off) driven through the motor bank with backlash; the rotor
has the reflected inertia J_m = I_rotor·N² and the joint no armature of its own.

    dead band:   driven slowly back and forth, the link stands still while the rotor crosses the
                 band at each reversal: a flat part of width b in q(θ_m); outside it q = θ_m ∓ b/2
    engagement:  plastic impact, momentum conserved: q̇⁺ = (J_m ω + J_l q̇) / (J_m + J_l)
    engaged:     rigid gear, the pair accelerates at τ_m / (J_l + J_m)
"""

import math

import mujoco
import numpy as np
import pytest
from hinge import LINK_INERTIA, hinge_spec

from legsim.control.backlash import backlash_offset
from legsim.physics.actuation.motor import ActuatorExtras, JointBuffers, MotorBank, MotorParams
from legsim.physics.actuation.backlash import BacklashParams

DT = 1e-3  # [s]
WIDTH = math.radians(0.08)  # [rad] seed 003 §6.4
ROTOR = 6.0e-5 * 9.0**2  # [kg·m²] J_m = I_rotor·N²
MOTOR = MotorParams(
    resistance=0.6, inductance=5.0e-4, kt=0.125, ke=0.125, supply_voltage=24.0, current_limit=1e4, gear_ratio=9.0
)


class GearedHinge:
    """Vertical hinge (J_l = 1e-3 + 1·0.1² = 0.011 kg·m²) behind a motor bank with backlash, stepped
    the way the plant does it: begin (prepare: gear mode and armature; mj_step1), then the
    controller reads the state at the start of the step, then finish (drive, mj_step2)."""

    def __init__(self, link_friction: float = 0.0):
        spec, joint = hinge_spec(DT)
        joint.frictionloss = link_friction  # MuJoCo's exact Coulomb constraint holds the link when free
        joint.solimp_friction = [0.9999, 0.9999, 0.001, 0.5, 2.0]
        joint.solref_friction = [0.002, 1.0]
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        self.link_inertia = LINK_INERTIA
        self.bank = MotorBank(MOTOR, 1, DT, ActuatorExtras(backlash=BacklashParams(WIDTH, ROTOR)))
        self.idx = np.zeros(1, dtype=np.int64)
        self.smooth = np.zeros(1)
        d, idx = self.data, self.idx
        self.joints = JointBuffers(np.zeros(1), d.qpos, d.qvel, idx, idx, idx, d.ctrl, self.model.dof_armature,
                                   d.qfrc_passive, d.qfrc_bias, self.smooth)
        self.bank.reset(np.zeros(1), np.zeros(1))

    def begin(self) -> None:
        self.bank.prepare(self.joints)
        mujoco.mj_step1(self.model, self.data)

    def finish(self, torque_cmd: float) -> None:
        self.joints.torque_cmd[0] = torque_cmd
        self.bank.drive(self.joints)
        mujoco.mj_step2(self.model, self.data)

    def step(self, torque_cmd: float) -> None:
        self.begin()
        self.finish(torque_cmd)


def test_reversal_shows_a_flat_part_of_the_band_width():
    """A rotor position loop (kp 200 N·m/rad, kd 2 N·m·s/rad on θ_m) follows a triangle ±5 mrad
    at 20 mrad/s; link friction 0.05 N·m holds the link while the gear is free. At both reversals
    the rotor travels b = 0.08° (within 10 %) from its turning point before the link moves (by
    1e-6 rad); while the link moves, q = θ_m − s·b/2 (s = ±1, the engaged side) to 1e-9 rad."""
    rig = GearedHinge(link_friction=0.05)
    n = 1500  # 1.5 s: up to +5 mrad (0.25 s), down to -5 mrad (0.5 s), up again
    t = DT * np.arange(n)
    reference = 0.005 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * t / 1.0))  # triangle, period 1 s
    rotor, link, side = np.zeros(n), np.zeros(n), np.zeros(n)
    for k in range(n):
        rig.begin()  # rotor and link at the start of step k
        rotor[k], link[k], side[k] = rig.bank.rotor_angle[0], rig.data.qpos[0], rig.bank.gear_side[0]
        rig.finish(200.0 * (reference[k] - rotor[k]) - 2.0 * rig.bank.rotor_speed[0])
    widths = []
    for turn in (250, 750):  # reference turning points
        window = slice(turn - 100, turn + 200)
        k_peak = turn - 100 + int(np.argmax(np.abs(rotor[window])))
        held = link[k_peak]
        k_move = k_peak + int(np.argmax(np.abs(link[k_peak:] - held) > 1e-6))
        widths.append(abs(rotor[k_peak] - rotor[k_move - 1]))
    np.testing.assert_allclose(widths, WIDTH, rtol=0.10)
    moving = (np.abs(np.gradient(link, DT)) > 1e-3) & (side != 0)
    assert moving.sum() > 500
    np.testing.assert_allclose(link[moving], rotor[moving] - side[moving] * WIDTH / 2, atol=1e-9)


def test_engagement_conserves_momentum():
    """Link at rest, rotor free at ω0 = 2 rad/s in the middle of the band, no torque: after the
    gap closes (b/2/ω0 = 0.35 ms, inside the first step) rotor and link move together at
    J_m ω0 / (J_m + J_l) (plastic impact), to 1e-9 relative."""
    rig = GearedHinge()
    omega0 = 2.0
    rig.bank.rotor_speed[0] = omega0
    rig.step(0.0)  # free: the rotor closes the gap
    for _ in range(3):
        rig.step(0.0)
    expected = ROTOR * omega0 / (ROTOR + rig.link_inertia)
    assert rig.bank.gear_side[0] == 1.0
    assert rig.data.qvel[0] == pytest.approx(expected, rel=1e-9)
    assert rig.bank.rotor_speed[0] == pytest.approx(expected, rel=1e-9)


def test_engaged_gear_is_rigid():
    """Once engaged under a constant command the pair is one body: armature J_m on the joint and
    q̈ = τ_m / (J_l + J_m) with τ_m the motor torque of the step, to 1e-6 relative."""
    rig = GearedHinge()
    for _ in range(20):
        rig.step(0.5)
    assert rig.bank.gear_side[0] == 1.0
    assert rig.model.dof_armature[0] == ROTOR
    speed = rig.data.qvel[0]
    rig.step(0.5)
    accel = (rig.data.qvel[0] - speed) / DT
    assert accel == pytest.approx(rig.bank.output.motor_torque[0] / (rig.link_inertia + ROTOR), rel=1e-6)


def test_free_gear_leaves_the_link_alone():
    """In the band the link gets no torque and no armature, and the rotor turns under the motor
    torque alone: ω(t) = ω0 + τ_m t / J_m while the joint stays at rest."""
    rig = GearedHinge()
    rig.bank.rotor_angle[0] = -WIDTH / 2 + 1e-12  # at the far side of the band: room to accelerate
    rig.step(0.2)
    assert rig.bank.gear_side[0] == 0.0
    assert rig.model.dof_armature[0] == 0.0
    assert rig.data.qvel[0] == 0.0 and rig.data.ctrl[0] == 0.0
    assert rig.bank.rotor_speed[0] == pytest.approx(DT * rig.bank.output.motor_torque[0] / ROTOR, rel=1e-12)


def test_without_backlash_prepare_changes_nothing():
    """No backlash: prepare leaves the joint armature alone and the joint gets the motor torque."""
    rig = GearedHinge()
    bank = MotorBank(MOTOR, 1, DT)
    rig.model.dof_armature[0] = ROTOR
    bank.prepare(rig.joints)
    assert rig.model.dof_armature[0] == ROTOR
    mujoco.mj_step1(rig.model, rig.data)
    rig.joints.torque_cmd[0] = 0.5
    bank.drive(rig.joints)
    assert rig.data.ctrl[0] == bank.output.motor_torque[0] != 0.0


def _track_triangle(compensate: bool):
    """The rotor loop of the reversal test on a link with 0.5 N·m of friction (the load: the
    teeth transmit |τ| ≈ 0.5 N·m, tanh(0.5/0.2) = 0.987), with or without the compensation of
    control/backlash.py on its reference. Returns per step: link error q − r, rotor error
    θ − θ_ref, the engaged side s and the link speed."""
    rig = GearedHinge(link_friction=0.5)
    n = 1500
    reference = 0.005 * (2 / np.pi) * np.arcsin(np.sin(2 * np.pi * DT * np.arange(n) / 1.0))
    link_err, rotor_err, side, speed = (np.zeros(n) for _ in range(4))
    torque, offset = np.zeros(1), np.zeros(1)
    for k in range(n):
        rig.begin()
        theta_ref = reference[k] + (backlash_offset(torque, WIDTH, offset)[0] if compensate else 0.0)
        rotor = rig.bank.rotor_angle[0]
        link_err[k], rotor_err[k] = rig.data.qpos[0] - reference[k], rotor - theta_ref
        side[k], speed[k] = rig.bank.gear_side[0], rig.data.qvel[0]
        torque[0] = 200.0 * (theta_ref - rotor) - 2.0 * rig.bank.rotor_speed[0]
        rig.finish(torque[0])
    return link_err, rotor_err, side, speed


def test_compensation_puts_the_link_where_the_rotor_loop_is_told():
    """Engaged on side s the link sits at q = θ − s·b/2. A rotor loop tracking θ_ref = r leaves the
    link error q − r = (θ − θ_ref) − s·b/2; with θ_ref = r + (b/2)·tanh(τ/τ_t) the gear's offset
    cancels up to (b/2)·(1 − tanh(|τ|/τ_t)) = 1.3 % of b/2 here (plus the one-step lag of τ).
    The loop (kp 200 N·m/rad) keeps the offset's feedback gain kp·b/(2τ_t) = 0.7 below 1."""
    for compensate, expected_shift in ((False, 1.0), (True, 0.0)):
        link_err, rotor_err, side, speed = _track_triangle(compensate)
        moving = (np.abs(speed) > 1e-3) & (side != 0)
        assert moving.sum() > 300
        gear_offset = (rotor_err - link_err)[moving] / (side[moving] * WIDTH / 2)  # in units of s·b/2
        np.testing.assert_allclose(np.median(gear_offset), expected_shift, atol=0.03)
