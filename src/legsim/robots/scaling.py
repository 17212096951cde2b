"""Config defaults for a robot of any size, scaled from the default ~12 kg quadruped (numpy only).

Gait (dynamic similarity, Froude number v²/(g L) kept): with L the leg length (thigh + shank)
and L0, m0 the default robot's, the trunk stands ``foot radius − hip z + 0.625 L`` high (the
default's 0.27 m on 0.4 m legs), steps 0.15 L high and at most 0.4 L long, at 2.5 Hz·√(L0/L),
with the Raibert gain 0.03 s·√(L/L0) (time scales as √(L/g)).
Gains: joint torques scale as m g L, so kp scales as s = (m L)/(m0 L0) and kd as s·√(L/L0);
the joint friction torques and the hysteresis play radii (with the default motor's Kt·N) scale as s.
Motors: legsim's DC motor (motor.*, robot.gear_ratio defaults) with the current limit that gives
the file's smallest effort limit, τ = Kt·N·I_max, and the supply voltage that gives its smallest
velocity limit as the no-load speed, ω0 = V/(Ke·N): one motor model for all twelve joints,
never stronger than the weakest joint of the file.
"""

import math

import numpy as np

from legsim.core.config import MotorConfig, PidConfig, RobotConfig
from legsim.core.config_actuator import HysteresisConfig, JointFrictionConfig
from legsim.core.layout import N_LEGS

DEFAULT_BODY_HEIGHT_RATIO = 0.625  # (trunk height − foot radius) / leg length on the default robot
STEP_HEIGHT_RATIO, STEP_LENGTH_RATIO = 0.15, 0.4
DEFAULT_STEP_HZ, DEFAULT_RAIBERT_S = 2.5, 0.03


def default_size() -> tuple[float, float]:
    """(total mass [kg], leg length [m]) of the default quadruped (RobotConfig defaults)."""
    r = RobotConfig()
    return r.body_mass + N_LEGS * (r.abad_link_mass + r.thigh_mass + r.shank_mass), r.thigh_length + r.shank_length


def scaled_defaults(mass_kg: float, leg_m: float, foot_radius_m: float, hip_z_m: float) -> dict:
    """Nested config tables (gait, control.pid) for a robot of this mass [kg], leg length
    (thigh + shank) [m], foot radius [m] and hip height above the trunk origin [m]."""
    m0, l0 = default_size()
    s, time_scale = mass_kg * leg_m / (m0 * l0), math.sqrt(leg_m / l0)
    pid, friction = PidConfig(), JointFrictionConfig()
    return {
        "gait": {
            "body_height": round(foot_radius_m - hip_z_m + DEFAULT_BODY_HEIGHT_RATIO * leg_m, 4),
            "step_height": round(STEP_HEIGHT_RATIO * leg_m, 4),
            "max_step_length": round(STEP_LENGTH_RATIO * leg_m, 4),
            "step_frequency_hz": round(DEFAULT_STEP_HZ / time_scale, 3),
            "raibert_gain": round(DEFAULT_RAIBERT_S * time_scale, 4),
        },
        "control": {"pid": {
            "kp": _scaled(pid.kp, s),
            "kd": _scaled(pid.kd, s * time_scale),
        }},
        "actuator": {
            "friction": {
                "static_torque": _scaled(friction.static_torque, s),
                "coulomb_torque": _scaled(friction.coulomb_torque, s),
                "viscous": _scaled(friction.viscous, s * time_scale),
            },
            "hysteresis": {"radii_a": _scaled(HysteresisConfig().radii_a, s)},
        },
    }


def motor_defaults(effort_nm: np.ndarray, velocity_rad_s: np.ndarray) -> dict:
    """motor.current_limit [A] and motor.supply_voltage [V] from the (12,) effort [N·m] and
    velocity [rad/s] limits of a file (nan: not given; none given: legsim's defaults stay)."""
    motor, gear = MotorConfig(), RobotConfig().gear_ratio
    out = {}
    if np.isfinite(effort_nm).any():
        out["current_limit"] = round(float(np.nanmin(effort_nm)) / (motor.kt * gear), 4)
    if np.isfinite(velocity_rad_s).any():
        out["supply_voltage"] = round(float(np.nanmin(velocity_rad_s)) * motor.ke * gear, 4)
    return {"motor": out} if out else {}


def _scaled(value, factor: float):
    if isinstance(value, tuple):
        return [_round(v * factor) for v in value]
    return _round(value * factor)


def _round(value: float) -> float:
    """Four significant digits (small robots have small gains)."""
    return float(f"{value:.4g}")
