"""Acceptance 6 (issue 2): DC motor and driver against their closed forms.

Motor (joint side, gear N, no gear losses):  L di/dt = V − R i − Ke·N·ω,   τ = Kt·N·i.
Steady state at full supply voltage V:
    no-load speed (τ = 0 → i = 0):      ω₀ = V / (Ke·N)
    stall torque (ω = 0 → i = V / R):   τ_s = Kt·V / R · N
    current limit I_max:                |τ| ≤ Kt·N·I_max
Voltage step V at ω = 0 from i = 0:     i(t) = V/R · (1 − e^(−t R / L))   (time constant L/R)

The parameters give Kt ≠ Ke on purpose (0.15 N·m/A vs 0.12 V·s/rad; a real motor in SI units
has Kt = Ke) so that a swapped constant fails the test; R, L, V and N are the config's defaults.
"""

from dataclasses import replace

import mujoco
import numpy as np
import pytest

from legsim.physics.actuation.motor import MotorBank, MotorParams
from legsim.physics.model.build import new_spec
from legsim.physics.plant import Plant
from legsim.physics.terrain.surfaces import PlaneTerrain

DT = 1e-3  # [s], the default physics step
ROTOR_INERTIA = 6.0e-5  # [kg·m²], reflected as I_rotor·N² (armature)
HUGE_TORQUE = 1e6  # [N·m] a command the driver can only meet with full voltage / full current
MOTOR = MotorParams(
    resistance=0.6,  # [Ω]
    inductance=5.0e-4,  # [H]  → L/R = 0.833 ms
    kt=0.15,  # [N·m/A]
    ke=0.12,  # [V·s/rad]
    supply_voltage=24.0,  # [V]
    current_limit=1.0e4,  # [A] high: not the active limit unless a test lowers it
    gear_ratio=9.0,
)


def hinge_plant(params: MotorParams, joint_range: float | None = None) -> Plant:
    """One link on a vertical hinge ``j`` (gravity off), motor-driven through the Plant.
    joint_range: ±limit [rad] to hold the joint against its stop, None for a free joint."""
    terrain = PlaneTerrain(0.0)
    spec = new_spec(DT, terrain)
    spec.option.gravity = [0.0, 0.0, 0.0]
    link = spec.worldbody.add_body(name="link", pos=[0.0, 0.0, 1.0])
    link.explicitinertial = True
    link.mass = 1.0
    link.ipos = [0.1, 0.0, 0.0]
    link.iquat = [1.0, 0.0, 0.0, 0.0]
    link.inertia = [1e-4, 1e-3, 1e-3]
    limits = {}
    if joint_range is not None:
        limits = dict(range=[-joint_range, joint_range], limited=mujoco.mjtLimited.mjLIMITED_TRUE)
    link.add_joint(
        name="j",
        type=mujoco.mjtJoint.mjJNT_HINGE,
        axis=[0.0, 0.0, 1.0],
        armature=ROTOR_INERTIA * params.gear_ratio**2,
        **limits,
    )
    spec.add_actuator(name="j", target="j", trntype=mujoco.mjtTrn.mjTRN_JOINT).set_to_motor()
    plant = Plant(spec.compile(), terrain, [], np.zeros(0), ["j"], params)
    plant.set_state(np.zeros(1))
    return plant


def _run(plant: Plant, torque_cmd: float, duration_s: float) -> dict:
    """Step with a constant command; per step (copies): torque [N·m], voltage [V], mean current
    [A], voltage_saturated (the plant may reuse its MotorOutput arrays from step to step)."""
    n = round(duration_s / DT)
    rec = {key: np.zeros(n) for key in ("torque", "voltage", "current")}
    rec["voltage_saturated"] = np.zeros(n, dtype=bool)
    for k in range(n):
        plant.step(np.array([torque_cmd]))
        for key in rec:
            rec[key][k] = getattr(plant.last_motor, key)[0]
    return rec


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_no_load_speed(sign):
    """Free joint, no load, a huge torque command: the driver saturates at ±V (tested through the
    Plant, the path the robot uses, not apply_voltage alone) and the joint settles at
    ω₀ = V / (Ke·N) = 24 / (0.12·9) = 22.2 rad/s within 2 %, with the current falling to zero.
    (Mechanical time constant J R / (Kt Ke N²) ≈ 6.5 ms, so 0.3 s is plenty.)"""
    plant = hinge_plant(MOTOR)
    out = _run(plant, sign * HUGE_TORQUE, 0.3)
    expected = MOTOR.supply_voltage / (MOTOR.ke * MOTOR.gear_ratio)
    assert plant.data.qvel[0] == pytest.approx(sign * expected, rel=0.02)
    assert out["voltage"][-1] == pytest.approx(sign * MOTOR.supply_voltage, rel=1e-12)
    assert out["voltage_saturated"][-1]
    assert abs(out["current"][-1]) < 0.02 * MOTOR.supply_voltage / MOTOR.resistance


def test_stall_torque():
    """Joint held against its stop (ω ≈ 0), full voltage, current limit out of the way:
    τ_s = Kt·V/R·N = 0.15·24/0.6·9 = 54 N·m within 2 %, and MuJoCo's joint receives that torque
    (qfrc_actuator), balanced by the stop. The motor bank alone at ω = 0 gives the same."""
    plant = hinge_plant(MOTOR, joint_range=0.01)
    out = _run(plant, HUGE_TORQUE, 0.3)
    expected = MOTOR.kt * MOTOR.supply_voltage / MOTOR.resistance * MOTOR.gear_ratio
    assert abs(plant.data.qvel[0]) < 1e-3 * MOTOR.no_load_speed  # held
    assert out["torque"][-1] == pytest.approx(expected, rel=0.02)
    assert plant.data.qfrc_actuator[0] == pytest.approx(expected, rel=0.02)
    assert plant.data.qfrc_constraint[0] == pytest.approx(-expected, rel=0.02)

    bank = MotorBank(MOTOR, 1, DT)
    for _ in range(100):
        torque = float(bank.step(np.array([HUGE_TORQUE]), np.zeros(1)).torque[0])
    assert torque == pytest.approx(expected, rel=0.02)


def test_current_lags_voltage_step_with_time_constant_L_over_R():
    """Bank alone at dt = 1e-5 s, V = 24 V at ω = 0: i(t) = V/R·(1 − e^(−t R/L)) at every
    sample (1e-6 of V/R), and i reaches (1 − 1/e) of V/R at t = L/R = 0.833 ms within 1 %."""
    dt = 1e-5
    bank = MotorBank(MOTOR, 1, dt)
    n = 400  # 4 ms ≈ 4.8 L/R
    t = dt * np.arange(1, n + 1)
    current = np.zeros(n)
    for k in range(n):
        bank.apply_voltage(np.array([MOTOR.supply_voltage]), np.zeros(1))
        current[k] = bank.current[0]
    i_final = MOTOR.supply_voltage / MOTOR.resistance  # 40 A
    tau_e = MOTOR.inductance / MOTOR.resistance
    np.testing.assert_allclose(current, i_final * (1 - np.exp(-t / tau_e)), rtol=0, atol=1e-6 * i_final)
    t_63 = np.interp((1 - np.exp(-1.0)) * i_final, current, t)
    assert t_63 == pytest.approx(tau_e, rel=0.01)


def test_current_step_is_exact_at_the_default_step():
    """At dt = 1 ms > L/R the zero-order-hold update is still exact: the end-of-step current
    is V/R·(1 − e^(−t_k R/L)) at t_k = k·dt, and the mean current over step k (which makes the
    torque) is the integral mean V/R·[1 − (L/R)/dt · e^(−t_(k−1) R/L)·(1 − e^(−dt R/L))]."""
    bank = MotorBank(MOTOR, 1, DT)
    tau_e = MOTOR.inductance / MOTOR.resistance
    i_final = MOTOR.supply_voltage / MOTOR.resistance
    for k in range(1, 6):
        torque, mean = (x.copy() for x in bank.apply_voltage(np.array([MOTOR.supply_voltage]), np.zeros(1)))
        t_start, t_end = (k - 1) * DT, k * DT
        assert bank.current[0] == pytest.approx(i_final * (1 - np.exp(-t_end / tau_e)), rel=1e-9)
        mean_expected = i_final * (1 - tau_e / DT * np.exp(-t_start / tau_e) * (1 - np.exp(-DT / tau_e)))
        assert mean[0] == pytest.approx(mean_expected, rel=1e-9)
        assert torque[0] == pytest.approx(MOTOR.kt * MOTOR.gear_ratio * mean_expected, rel=1e-9)


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_current_limit_bounds_torque(sign):
    """I_max = 28 A: R·I_max = 16.8 V < V, so the driver, not the supply, is the limit. Joint
    held, huge command: |τ| → Kt·N·I_max = 0.15·9·28 = 37.8 N·m within 2 % (not the 54 N·m
    stall torque) and never exceeds it."""
    params = replace(MOTOR, current_limit=28.0)
    plant = hinge_plant(params, joint_range=0.01)
    out = _run(plant, sign * HUGE_TORQUE, 0.3)
    peak = params.kt * params.gear_ratio * params.current_limit
    torque = out["torque"]
    assert torque[-1] == pytest.approx(sign * peak, rel=0.02)
    assert np.abs(torque).max() <= peak * (1 + 1e-9)
    assert not out["voltage_saturated"][-1]
