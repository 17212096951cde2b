"""The `actuator` config table (core/config/actuator.py) as the physics models' parameters."""

from legsim.core.config.actuator import ActuatorConfig
from legsim.physics.actuation.motor import ActuatorExtras
from legsim.physics.actuation.backlash import BacklashParams
from legsim.physics.actuation.hysteresis import HysteresisParams
from legsim.physics.actuation.joint_friction import FrictionParams
from legsim.physics.actuation.thermal import ThermalParams


def actuator_extras(cfg: ActuatorConfig, reflected_rotor_inertia: float) -> ActuatorExtras:
    """Driver, hysteresis, thermal and backlash parameters of the enabled groups;
    reflected_rotor_inertia: I_rotor·N² [kg·m²], the rotor's inertia when backlash is on."""
    driver, hyst, thermal, gear = cfg.driver, cfg.hysteresis, cfg.thermal, cfg.backlash
    if gear.enabled and reflected_rotor_inertia <= 0:
        raise ValueError("actuator.backlash needs a rotor with inertia: set robot.rotor_inertia > 0")
    return ActuatorExtras(
        current_lag_s=driver.current_lag_s if driver.enabled else 0.0,
        max_duty=driver.max_duty if driver.enabled else 1.0,
        hysteresis=HysteresisParams(hyst.radii_a, hyst.weights) if hyst.enabled else None,
        thermal=ThermalParams(
            thermal_resistance=thermal.thermal_resistance,
            thermal_capacitance=thermal.thermal_capacitance,
            ambient_degc=thermal.ambient_degc,
            reference_degc=thermal.reference_degc,
            alpha_per_k=thermal.alpha_per_k,
            warn_degc=thermal.warn_degc,
            initial_rise_k=thermal.initial_rise_k,
        ) if thermal.enabled else None,
        backlash=BacklashParams(gear.width_rad, reflected_rotor_inertia)
        if gear.enabled else None,
    )


def friction_params(cfg: ActuatorConfig) -> FrictionParams | None:
    """Joint friction parameters, None when it is off."""
    f = cfg.friction
    return FrictionParams(f.static_torque, f.coulomb_torque, f.viscous, f.stick_speed) if f.enabled else None
