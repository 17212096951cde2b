"""The `actuator` config table: what the real drive train adds to the ideal DC motor of `motor`:
the driver's current-loop lag and PWM limit, joint friction, gear backlash, magnetic hysteresis of
the torque-current map and winding temperature. SI units; every group has `enabled` (false: that
part is ideal, as without this table).

Defaults: driver lag 0.5 ms, not the seed's 5 ms (seed 000 §2.3): with 5 ms the default trot
falls, up to 2 ms it walks as without lag, and FOC current loops close at ~1 kHz and more; joint
friction 0.35 N·m breakaway, 0.12 N·m + 0.008 N·m·s/rad running (seed 001 §3.2); backlash 0.08°
(seed 003 §6.4); hysteresis: a Prandtl–Ishlinskii operator after seed 002 §2.2 (physics/
hysteresis.py), whose seed gives no loop: a width of 0.2 A is our choice (0.7 % of the 28 A limit),
as five plays of equal weight with radii evenly from 0 to 0.2 A (the loop's half-width Σ w r =
0.1 A, as the single 0.2 A play legsim had before, with rounded corners); thermal: α of copper,
rated winding temperature 70 °C (seed 000 §5.2: "85 °C, rated 70 °C"), R_th and C_th estimates
for an A1-class quadruped joint motor (see the fields).
"""

import math

from pydantic import model_validator

from legsim.core.config.base import Bool, Num, Section, field


class DriverConfig(Section):
    enabled: Bool = field(True, "-", "current-loop lag and PWM duty limit; false: instant current, full supply")
    current_lag_s: Num = field(
        0.0005, "s", "time constant of the current loop's first-order lag (~300 Hz loop; the seed's 5 ms "
        "makes the default trot fall); 0: none", ge=0, le=0.1,
    )
    max_duty: Num = field(0.95, "-", "largest PWM duty cycle: |V| <= max_duty * motor.supply_voltage", gt=0, le=1)


class JointFrictionConfig(Section):
    enabled: Bool = field(True, "-", "Coulomb + viscous joint friction with stiction (seed 001 §3.2)")
    static_torque: Num = field(0.35, "N*m", "breakaway torque: a joint at rest moves only above it", ge=0, le=100)
    coulomb_torque: Num = field(0.12, "N*m", "running (Coulomb) friction torque", ge=0, le=100)
    viscous: Num = field(0.008, "N*m*s/rad", "viscous friction coefficient", ge=0, le=100)
    stick_speed: Num = field(
        1.0e-5, "rad/s", "speed below which a joint counts as stuck; a held joint creeps at most this fast",
        gt=0, le=0.1,
    )

    @model_validator(mode="after")
    def _running_below_static(self):
        if self.coulomb_torque > self.static_torque:
            raise ValueError(
                f"actuator.friction.coulomb_torque = {self.coulomb_torque:g} must not exceed "
                f"actuator.friction.static_torque = {self.static_torque:g} N*m"
            )
        return self


class BacklashConfig(Section):
    enabled: Bool = field(
        False, "-", "gear dead band between rotor and link; the rotor moves on its own while the gear is free"
    )
    width_rad: Num = field(math.radians(0.08), "rad", "total dead band (0.08°, seed 003 §6.4)", gt=0, le=0.2)


MAX_PLAYS = 64


class HysteresisConfig(Section):
    enabled: Bool = field(True, "-", "Prandtl–Ishlinskii operator (a weighted sum of plays) on the torque-current "
                          "map (seed 002 §2.2)")
    radii_a: tuple[Num, ...] = field(
        (0.0, 0.05, 0.1, 0.15, 0.2), "A", "play radii r_k, increasing, >= 0 (0: the reversible part); one radius "
        "h/2 with weight 1 is a single play of loop width h",
    )
    weights: tuple[Num, ...] = field(
        (0.2, 0.2, 0.2, 0.2, 0.2), "-", "relative play weights w_k >= 0, one per radius, scaled to sum 1 (Kt stays "
        "motor.kt); the loop is 2*sum(w r) wide in current",
    )

    @model_validator(mode="after")
    def _table(self):
        radii, weights = self.radii_a, self.weights
        if not 1 <= len(radii) <= MAX_PLAYS or len(weights) != len(radii):
            raise ValueError(
                f"actuator.hysteresis.radii_a ({len(radii)} values) and weights ({len(weights)}) must be lists of "
                f"the same length, 1 to {MAX_PLAYS}"
            )
        if radii[0] < 0 or any(b <= a for a, b in zip(radii, radii[1:])) or radii[-1] > 100:
            raise ValueError(
                f"actuator.hysteresis.radii_a = {list(radii)} must increase strictly, from >= 0 to <= 100 A"
            )
        if min(weights) < 0 or sum(weights) <= 0:
            raise ValueError(f"actuator.hysteresis.weights = {list(weights)} must be >= 0 with a positive sum")
        return self


class ThermalConfig(Section):
    enabled: Bool = field(True, "-", "first-order winding temperature, resistance R(T) of copper")
    ambient_degc: Num = field(25.0, "degC", "ambient temperature", ge=-50, le=100)
    initial_rise_k: Num = field(0.0, "K", "winding temperature above ambient at t = 0", ge=0, le=300)
    reference_degc: Num = field(25.0, "degC", "temperature at which motor.resistance holds", ge=-50, le=100)
    alpha_per_k: Num = field(0.00393, "1/K", "temperature coefficient of copper resistance", ge=0, le=0.01)
    thermal_resistance: Num = field(
        3.0, "K/W", "winding to ambient (A1-class actuator, estimate in the 2-4 K/W range)", gt=0, le=100
    )
    thermal_capacitance: Num = field(
        60.0, "J/K", "lumped winding + stator (~0.15 kg at ~400 J/(kg*K)); tau = R_th*C_th = 180 s", gt=0, le=1e5
    )
    warn_degc: Num = field(70.0, "degC", "rated winding temperature: above it the motor counts as overheated",
                           gt=0, le=300)


class ActuatorConfig(Section):
    driver: DriverConfig = DriverConfig()
    friction: JointFrictionConfig = JointFrictionConfig()
    backlash: BacklashConfig = BacklashConfig()
    hysteresis: HysteresisConfig = HysteresisConfig()
    thermal: ThermalConfig = ThermalConfig()
