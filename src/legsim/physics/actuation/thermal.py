"""Winding temperature: a first-order thermal RC model driven by the copper losses.

    C_th dT/dt = i² R(T) − (T − T_amb) / R_th,        R(T) = R0 (1 + α (T − T_ref))

with C_th [J/K] the lumped heat capacity of winding and stator, R_th [K/W] the thermal resistance
to ambient, α = 0.00393 /K for copper, R0 the resistance at T_ref. With the current held over a
step the equation is linear in T, dT/dt = (a + b T) / C_th with a = i² R0 (1 − α T_ref) + T_amb / R_th
and b = i² R0 α − 1/R_th, and is stepped exactly. For a constant current its solution is the RC
step response T(t) = T_ss + (T(0) − T_ss) e^(−t/τ) with T_ss = −a/b and τ = −C_th/b, i.e.
τ = R_th C_th and ΔT_ss = i² R0 R_th at α = 0; a hot winding conducts worse (R(T) > R0), so at
α > 0 the rise is larger and slower, and runaway (b > 0) happens above i² R0 α R_th = 1.

The resistance also enters the electrical model: the driver computes its voltage from the nominal
R0, so a hot motor draws less current (and gives less torque) for the same command (seed 003 §6.5).
A feedback loop that raises the command to make up for it drives the current towards runaway; the
temperature is capped at MAX_WINDING_DEGC (the insulation is long gone there), which keeps R(T) and
the electrical step finite.
"""

from dataclasses import dataclass
from math import expm1

from numba import njit

MAX_WINDING_DEGC = 500.0  # [°C] ceiling of the modelled winding temperature


@dataclass(frozen=True)
class ThermalParams:
    """Thermal model of each winding; temperatures in °C, R_th [K/W], C_th [J/K], α [1/K]."""

    thermal_resistance: float
    thermal_capacitance: float
    ambient_degc: float
    reference_degc: float
    alpha_per_k: float
    warn_degc: float
    initial_rise_k: float = 0.0

    @property
    def time_constant_s(self) -> float:
        """R_th·C_th [s], the time constant at zero current (or α = 0)."""
        return self.thermal_resistance * self.thermal_capacitance


@njit(cache=True)
def winding_resistance(r0_ohm: float, temp_degc: float, reference_degc: float, alpha_per_k: float) -> float:
    """R(T) = R0 (1 + α (T − T_ref)) [Ω]."""
    return r0_ohm * (1.0 + alpha_per_k * (temp_degc - reference_degc))


@njit(cache=True)
def thermal_step(
    temp_degc: float, current_sq: float, r0_ohm: float, dt: float, capacitance: float, resistance_k_w: float,
    ambient_degc: float, reference_degc: float, alpha_per_k: float,
) -> float:
    """Winding temperature [°C] after one step dt [s] with the squared current [A²] held: the
    exact solution T + (a + b T)·dt/C·(e^x − 1)/x, x = b·dt/C (see the module docstring), at most
    MAX_WINDING_DEGC."""
    a = current_sq * r0_ohm * (1.0 - alpha_per_k * reference_degc) + ambient_degc / resistance_k_w
    b = current_sq * r0_ohm * alpha_per_k - 1.0 / resistance_k_w
    x = b * dt / capacitance
    if x > 30.0:  # runaway (b > 0, so T > −a/b heats) by more than e^30 within the step
        return MAX_WINDING_DEGC
    growth = expm1(x) / x if abs(x) > 1e-300 else 1.0
    return min(temp_degc + (a + b * temp_degc) * dt / capacitance * growth, MAX_WINDING_DEGC)
