"""Acceptance 5 (issue 4): winding temperature, a first-order thermal RC model.

    C_th dT/dt = i² R(T) − (T − T_amb)/R_th,      R(T) = R0 (1 + α (T − T_ref))

Constant current, α = 0:   T(t) = T_amb + ΔT_ss (1 − e^(−t/τ)),  ΔT_ss = i² R0 R_th,  τ = R_th C_th
Constant current, α > 0:   the same form with T_ss = (i² R0 (1 − α T_ref) + T_amb/R_th) / (1/R_th − i² R0 α)
                           and τ = C_th / (1/R_th − i² R0 α)
In the motor: the driver sets V from the nominal R0, so at stall a hot winding carries
i = V/R(T) = i_cmd/(1 + α (T − T_ref)), and the torque drops by the same factor.
"""

import math

import numpy as np
import pytest

from legsim.physics.actuation.motor import ActuatorExtras, MotorBank, MotorParams
from legsim.physics.actuation.thermal import ThermalParams, thermal_step

R0 = 0.6  # [Ω]
THERMAL = ThermalParams(
    thermal_resistance=3.0, thermal_capacitance=60.0, ambient_degc=25.0, reference_degc=25.0, alpha_per_k=0.00393,
    warn_degc=70.0,
)
MOTOR = MotorParams(
    resistance=R0, inductance=5.0e-4, kt=0.125, ke=0.125, supply_voltage=24.0, current_limit=28.0, gear_ratio=9.0
)


def run_kernel(current_a: float, alpha: float, dt: float, steps: int) -> np.ndarray:
    temp, out = THERMAL.ambient_degc, np.zeros(steps)
    for k in range(steps):
        temp = thermal_step(temp, current_a**2, R0, dt, THERMAL.thermal_capacitance, THERMAL.thermal_resistance,
                            THERMAL.ambient_degc, THERMAL.reference_degc, alpha)
        out[k] = temp
    return out


def test_rc_step_response_without_temperature_coefficient():
    """i = 5 A, α = 0: ΔT_ss = 25·0.6·3 = 45 K, τ = 180 s; the step is exact at any dt, so with
    dt = 1 s over 15 min every sample matches T_amb + ΔT_ss(1 − e^(−t/τ)) to 1e-9 K."""
    temp = run_kernel(5.0, 0.0, 1.0, 900)
    t = np.arange(1, 901) * 1.0
    rise = 5.0**2 * R0 * THERMAL.thermal_resistance
    expected = THERMAL.ambient_degc + rise * (1 - np.exp(-t / THERMAL.time_constant_s))
    np.testing.assert_allclose(temp, expected, rtol=0, atol=1e-9)
    assert THERMAL.time_constant_s == 180.0


def test_rc_step_response_with_copper_coefficient():
    """i = 5 A, α = 0.00393/K: the linear equation's own T_ss and τ (module docstring) at every
    sample to 1e-9 K; the rise is 1/(1 − i² R0 α R_th) = 1.21× the α = 0 one, and slower."""
    i_sq, alpha, r_th, c_th = 25.0, THERMAL.alpha_per_k, THERMAL.thermal_resistance, THERMAL.thermal_capacitance
    temp = run_kernel(5.0, alpha, 1.0, 900)
    t = np.arange(1, 901) * 1.0
    conductance = 1 / r_th - i_sq * R0 * alpha
    t_ss = (i_sq * R0 * (1 - alpha * THERMAL.reference_degc) + THERMAL.ambient_degc / r_th) / conductance
    tau = c_th / conductance
    expected = t_ss + (THERMAL.ambient_degc - t_ss) * np.exp(-t / tau)
    np.testing.assert_allclose(temp, expected, rtol=0, atol=1e-9)
    assert (t_ss - 25.0) / 45.0 == pytest.approx(1 / (1 - i_sq * R0 * alpha * r_th))
    assert tau > THERMAL.time_constant_s


def test_motor_heats_like_the_rc_model():
    """Motor bank at stall (ω = 0, dt = 10 ms), constant 5 A command, α = 0: the winding
    temperature follows T_amb + i² R0 R_th (1 − e^(−t/τ)) within 2 % of the rise over 10 min (the
    current settles within L/R = 0.83 ms of the start)."""
    extras = ActuatorExtras(thermal=ThermalParams(3.0, 60.0, 25.0, 25.0, 0.0, 200.0))
    bank = MotorBank(MOTOR, 1, 0.01, extras)
    command = np.array([5.0 * MOTOR.kt * MOTOR.gear_ratio])
    n = 60000
    temp = np.zeros(n)
    for k in range(n):
        temp[k] = bank.step(command, np.zeros(1)).temperature_degc[0]
    t = 0.01 * np.arange(1, n + 1)
    rise = 5.0**2 * R0 * 3.0
    expected = 25.0 + rise * (1 - np.exp(-t / 180.0))
    np.testing.assert_allclose(temp, expected, rtol=0, atol=0.02 * rise * (1 - math.exp(-600 / 180)))
    assert bank.current[0] == pytest.approx(5.0, rel=1e-9)


def test_hot_winding_gives_less_current_and_torque():
    """Winding held at 85 °C (C_th huge): the stall current for a 10 A command is
    10 A / (1 + α·60 K) = 8.092 A and the torque Kt·N times that, to 1e-9."""
    held = ThermalParams(3.0, 1e15, 25.0, 25.0, THERMAL.alpha_per_k, 200.0, initial_rise_k=60.0)
    extras = ActuatorExtras(thermal=held)
    bank = MotorBank(MOTOR, 1, 1e-3, extras)
    command = np.array([10.0 * MOTOR.kt * MOTOR.gear_ratio])
    for _ in range(100):
        out = bank.step(command, np.zeros(1))
    expected = 10.0 / (1 + THERMAL.alpha_per_k * 60.0)
    assert out.current[0] == pytest.approx(expected, rel=1e-9)
    assert out.motor_torque[0] == pytest.approx(MOTOR.kt * MOTOR.gear_ratio * expected, rel=1e-9)


def test_overheat_flag_and_onsets():
    """Rated 70 °C, starting 1 K below it: a 20 A stall current heats the winding past 70 °C (flag
    on, one onset); no current cools it back (flag off); heating again counts a second onset."""
    warm = ThermalParams(3.0, 60.0, 25.0, 25.0, THERMAL.alpha_per_k, 70.0, initial_rise_k=44.0)
    extras = ActuatorExtras(thermal=warm)
    bank = MotorBank(MOTOR, 2, 0.01, extras)
    hot = np.array([20.0 * MOTOR.kt * MOTOR.gear_ratio, 0.0])  # the second motor idles
    for _ in range(500):
        out = bank.step(hot, np.zeros(2))
    assert out.overheated.tolist() == [True, False] and bank.overheat_onsets.tolist() == [1, 0]
    for _ in range(6000):
        out = bank.step(np.zeros(2), np.zeros(2))
    assert not out.overheated.any() and out.temperature_degc[0] < 70.0
    for _ in range(3000):
        out = bank.step(hot, np.zeros(2))
    assert out.overheated[0] and bank.overheat_onsets.tolist() == [2, 0]
    assert out.temperature_degc[1] < 70.0


def test_heat_windings_adds_a_temperature_step_that_cools_off():
    """heat_windings(+30 K) on one motor at no current: its winding starts 30 K above ambient and
    cools as 30·e^(−t/τ) (τ = 180 s) to 1e-9 K; the other motor stays at ambient."""
    bank = MotorBank(MOTOR, 2, 1.0, ActuatorExtras(thermal=THERMAL))
    bank.heat_windings(np.array([True, False]), 30.0)
    for _ in range(100):
        out = bank.step(np.zeros(2), np.zeros(2))
    assert out.temperature_degc[0] == pytest.approx(25.0 + 30.0 * math.exp(-100.0 / 180.0), abs=1e-9)
    assert out.temperature_degc[1] == 25.0
    with pytest.raises(ValueError, match="actuator.thermal.enabled"):
        MotorBank(MOTOR, 1, 1.0).heat_windings(np.array([0]), 5.0)


def test_thermal_off_reports_no_temperature():
    """Without the thermal model the temperature is NaN (not modelled) and nothing overheats."""
    out = MotorBank(MOTOR, 1, 1e-3).step(np.array([30.0]), np.zeros(1))
    assert np.isnan(out.temperature_degc[0]) and not out.overheated[0]


def test_runaway_is_capped():
    """Above i² R0 α R_th = 1 (i > 11.9 A for these values) a held current heats without bound:
    T grows like e^(t/τ') with τ' = C_th/(i² R0 α − 1/R_th); the model stops at 500 °C."""
    temp = run_kernel(30.0, THERMAL.alpha_per_k, 1.0, 3000)
    assert temp[20] - temp[10] > temp[10] - temp[0]  # accelerating
    assert temp.max() == 500.0
