"""Issue 4: the driver's current-loop lag and PWM limit, the hysteresis of the torque-current map,
the torque factor, and the `actuator` config table mapped onto the physics parameters.

    lag:        i_d' = (i_c − i_d)/τ, stepped exactly: for a step i_c from 0 at t = 0,
                i_d(t_k) = i_c (1 − e^(−t_k/τ)) at the samples t_k = k·dt, and the step's mean
                (what the driver applies) i_c [1 − (τ/dt) e^(−t_(k−1)/τ) (1 − e^(−dt/τ))]
    PWM:        |V| ≤ duty·V_supply; at stall the torque saturates at Kt·N·duty·V_supply/R
    hysteresis: Prandtl–Ishlinskii operator on the current, τ = Kt·N·y: with plays of radii r_k and
                weights w_k (Σ w = 1) the two branches of the τ-i loop are 2 Σ w_k r_k apart in current
                at every torque beyond the largest radius; one play of radius h/2 (width h) freezes the
                torque for the first h of a reversal; pinched to zero torque at zero current
                (physics/actuation/hysteresis.py; the operator's own properties: test_hysteresis.py)
"""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from legsim.core.config.actuator import ActuatorConfig, JointFrictionConfig
from legsim.physics.actuation.motor import ActuatorExtras, MotorBank, MotorParams
from legsim.physics.actuation.params import actuator_extras, friction_params
from legsim.physics.actuation.hysteresis import HysteresisParams

DT = 1e-3  # [s]
MOTOR = MotorParams(
    resistance=0.6, inductance=5.0e-4, kt=0.125, ke=0.125, supply_voltage=24.0, current_limit=28.0, gear_ratio=9.0
)
TORQUE_PER_AMP = MOTOR.kt * MOTOR.gear_ratio  # Kt·N [N·m/A]


def test_current_lag_step_response():
    """τ = 5 ms, a 10 A step command at stall: the lagged command is 10(1 − e^(−t_k/τ)) A at every
    sample and its step mean is the integral mean above, both to 1e-12 A; it passes 1 − 1/e at t = τ."""
    tau = 0.005
    bank = MotorBank(MOTOR, 1, DT, ActuatorExtras(current_lag_s=tau))
    n = 30
    t = DT * np.arange(1, n + 1)
    lagged, applied = np.zeros(n), np.zeros(n)
    for k in range(n):
        applied[k] = bank.step(np.array([10.0 * TORQUE_PER_AMP]), np.zeros(1)).current_cmd[0]
        lagged[k] = bank.lagged_current[0]
    np.testing.assert_allclose(lagged, 10.0 * (1 - np.exp(-t / tau)), rtol=0, atol=1e-12)
    mean = 10.0 * (1 - tau / DT * np.exp(-(t - DT) / tau) * (1 - np.exp(-DT / tau)))
    np.testing.assert_allclose(applied, mean, rtol=0, atol=1e-12)
    assert np.interp(10.0 * (1 - math.exp(-1)), lagged, t) == pytest.approx(tau, rel=0.01)


def test_no_lag_applies_the_command_at_once():
    """τ = 0: the current command over the first step is the (limited) command itself."""
    bank = MotorBank(MOTOR, 1, DT)
    assert bank.step(np.array([100.0]), np.zeros(1)).current_cmd[0] == MOTOR.current_limit


@pytest.mark.parametrize("sign", [1.0, -1.0])
def test_pwm_duty_limits_the_voltage(sign):
    """duty 0.95 of 24 V, current limit out of the way, huge command at stall: |V| = 22.8 V exactly,
    flagged as saturated, and the torque settles at Kt·N·22.8/0.6 = 42.75 N·m within 1e-6."""
    params = MotorParams(**{**MOTOR.__dict__, "current_limit": 1e4})
    bank = MotorBank(params, 1, DT, ActuatorExtras(max_duty=0.95))
    for _ in range(50):
        out = bank.step(np.array([sign * 1e6]), np.zeros(1))
    assert out.voltage[0] == sign * 0.95 * 24.0
    assert out.voltage_saturated[0]
    assert out.motor_torque[0] == pytest.approx(sign * TORQUE_PER_AMP * 0.95 * 24.0 / 0.6, rel=1e-6)


SINGLE_PLAY = HysteresisParams((0.1,), (1.0,))  # h = 0.2 A
DEFAULT_TABLE = HysteresisParams((0.0, 0.05, 0.1, 0.15, 0.2), (0.2,) * 5)  # 2 Σ w r = 0.2 A


def _sweep_loop(hysteresis: HysteresisParams):
    """(current, torque, ramp length): the command sweeps ±3 A (triangle, 2 mA per step, stall, so
    the mean current follows within 1 mA after the L/R transient)."""
    bank = MotorBank(MOTOR, 1, DT, ActuatorExtras(hysteresis=hysteresis))
    ramp = np.arange(0.0, 3.0, 0.002)
    sweep = np.r_[ramp, ramp[::-1], -ramp, -ramp[::-1], ramp]
    current, torque = np.zeros(len(sweep)), np.zeros(len(sweep))
    for k, amps in enumerate(sweep):
        out = bank.step(np.array([amps * TORQUE_PER_AMP]), np.zeros(1))
        current[k], torque[k] = out.current[0], out.motor_torque[0]
    return current, torque, len(ramp)


@pytest.mark.parametrize("hysteresis", [SINGLE_PLAY, DEFAULT_TABLE], ids=["single play", "default table"])
def test_hysteresis_loop_width(hysteresis):
    """Width 2 Σ w r = 0.2 A for both tables: on the rising and falling branches the current at
    which the torque crosses ±0.5 and ±1 N·m (beyond the largest radius, 0.2 A) differs by 0.2 A
    within 2 %; the torque never opposes the current and vanishes with it (|y| ≤ 2|i| within the
    pinch, |i| < Σ w r = 0.1 A)."""
    h = 0.2
    current, torque, n = _sweep_loop(hysteresis)
    falling = slice(n + 10, 3 * n)  # from +3 A down to -3 A
    rising = slice(3 * n + 10, 5 * n)  # from -3 A up to +3 A
    for level in (-1.0, -0.5, 0.5, 1.0):
        i_up = np.interp(level, torque[rising], current[rising])
        i_down = np.interp(level, torque[falling][::-1], current[falling][::-1])
        assert i_up - i_down == pytest.approx(h, rel=0.02)
    assert np.all(torque * current >= 0.0)
    small = np.abs(current) < h / 2
    assert np.all(np.abs(torque[small]) <= 2 * TORQUE_PER_AMP * np.abs(current[small]) + 1e-12)


def test_single_play_freezes_the_torque_after_a_reversal():
    """One play of width h = 0.2 A: right after the reversal at the top the torque stays at its
    peak until the current has fallen by h (± one 2 mA step)."""
    h = 0.2
    current, torque, n = _sweep_loop(SINGLE_PLAY)
    top = n + int(np.argmax(torque[n:2 * n] < torque[n - 1] - 1e-12))  # first step the torque moves
    assert current[n - 1] - current[top] == pytest.approx(h, abs=0.003)


def test_torque_scale_weakens_the_motor():
    """torque_scale 0.5 on one of two motors halves its torque for the same current."""
    bank = MotorBank(MOTOR, 2, DT)
    bank.torque_scale[1] = 0.5
    for _ in range(20):
        out = bank.step(np.full(2, 5.0), np.zeros(2))
    assert out.current[1] == pytest.approx(out.current[0], rel=1e-12)
    assert out.motor_torque[1] == pytest.approx(0.5 * out.motor_torque[0], rel=1e-12)


def test_config_defaults_map_onto_the_models():
    """The defaults: lag 0.5 ms, duty 0.95, five plays 0-0.2 A of equal weight, thermal τ = 3 K/W·60 J/K = 180 s and rated
    70 °C, backlash 0.08° with the reflected rotor inertia, friction 0.35/0.12 N·m + 0.008 N·m·s/rad."""
    rotor = 6.0e-5 * 9.0**2
    assert ActuatorConfig().backlash.enabled is False  # off by default: it needs motor-side encoders
    extras = actuator_extras(ActuatorConfig(backlash={"enabled": True}), rotor)
    assert (extras.current_lag_s, extras.max_duty, extras.hysteresis) == (0.0005, 0.95, DEFAULT_TABLE)
    assert extras.thermal.time_constant_s == 180.0 and extras.thermal.warn_degc == 70.0
    assert extras.backlash.width_rad == pytest.approx(math.radians(0.08)) and extras.backlash.rotor_inertia == rotor
    friction = friction_params(ActuatorConfig())
    assert (friction.static_torque, friction.coulomb_torque, friction.viscous) == (0.35, 0.12, 0.008)


def test_config_all_off_is_the_ideal_actuator():
    """Every group disabled: the ideal driver and motor (ActuatorExtras()) and no friction."""
    off = {"enabled": False}
    cfg = ActuatorConfig(driver=off, friction=off, backlash=off, hysteresis=off, thermal=off)
    assert actuator_extras(cfg, 4.86e-3) == ActuatorExtras()
    assert friction_params(cfg) is None


def test_config_rejects_inconsistent_values():
    """Running friction above breakaway, and backlash without a rotor, are errors naming the key."""
    with pytest.raises(ValidationError, match="coulomb_torque"):
        JointFrictionConfig(static_torque=0.1, coulomb_torque=0.2)
    with pytest.raises(ValueError, match="robot.rotor_inertia"):
        actuator_extras(ActuatorConfig(backlash={"enabled": True}), 0.0)
