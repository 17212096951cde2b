"""Config defaults for a robot of any size, scaled from the default ~12 kg quadruped (numpy only).

Gait (dynamic similarity, Froude number v²/(g L) kept): with L the leg length (thigh + shank)
and L0, m0 the default robot's, the trunk stands ``foot radius − hip z + 0.625 L`` high (the
default's 0.27 m on 0.4 m legs), steps 0.15 L high and at most 0.4 L long, at 2.5 Hz·√(L0/L),
with the Raibert gain 0.03 s·√(L/L0) (time scales as √(L/g)). The feet stand at least 0.4 ×
the trunk height out from the centre line (gait.stance_width adds what the hips lack): the
default robot stands at 0.48, pybullet's laikago at 0.35, which rolled over within 5 s of trot
and trots level at 0.40.
Gains: joint torques scale as m g L, so kp scales as s = (m L)/(m0 L0) and kd as s·√(L/L0);
the joint friction torques and the hysteresis play radii (with the default motor's Kt·N) scale as s.
The rotor inertia scales as the joints' inertia, m L²/(m0 L0²), so the joint loops keep the
default's bandwidth under the scaled gains and the bus and driver delays (vision60, 26.9 kg: at
the default rotor its joints rang, slipped 0.4 m and made 76 % of the command; scaled, 96 %).
Motors: legsim's DC motor (motor.*, robot.gear_ratio defaults) with the current limit that gives
the file's smallest effort limit, τ = Kt·N·I_max, and the supply voltage that gives the smallest
velocity limit of its hip and knee joints as the no-load speed, ω0 = V/(Ke·N): one motor model for
all twelve joints, never stronger than the weakest joint of the file, as fast as the joints that
swing the legs (an abad limit, often of a slower and stronger drive, would slow every joint:
vision60's abad allows 8.6 rad/s, its hips and knees 30 rad/s; abads turn little in a gait). Where
that supply could not drive the current limit through the winding at standstill (V/R < I_max: the
motor would never reach the file's effort limit), the resistance is lowered to R = V/I_max, so the
torque-speed line runs from the effort limit at stall to the velocity limit at no load, and the
inductance with it (both go as the winding's turns squared): the electrical time constant L/R stays
the default motor's 0.83 ms (a slower current loop under the scaled gains made vision60's joints
chatter). The command bus's int16 torque encoding (buses.command.scale) widens to carry 1.25 × the
peak torque where the default ±32.8 N·m would clip it.
"""

import math

import numpy as np

from legsim.core.config.control import PidConfig

from legsim.core.config.motor import MotorConfig

from legsim.core.config.robot import RobotConfig
from legsim.core.config.actuator import HysteresisConfig, JointFrictionConfig
from legsim.core.config.buses import CommandBusConfig
from legsim.core.layout import N_LEGS

DEFAULT_BODY_HEIGHT_RATIO = 0.625  # (trunk height − foot radius) / leg length on the default robot
STEP_HEIGHT_RATIO, STEP_LENGTH_RATIO = 0.15, 0.4
DEFAULT_STEP_HZ, DEFAULT_RAIBERT_S = 2.5, 0.03
MIN_STANCE_RATIO = 0.4  # lateral foot distance from the centre line / trunk height, at least
INT16_MAX = 32767  # counts of the command bus's torque encoding
BUS_HEADROOM = 1.25  # full scale over the peak torque


def default_size() -> tuple[float, float]:
    """(total mass [kg], leg length [m]) of the default quadruped (RobotConfig defaults)."""
    r = RobotConfig()
    return r.body_mass + N_LEGS * (r.abad_link_mass + r.thigh_mass + r.shank_mass), r.thigh_length + r.shank_length


def scaled_defaults(mass_kg: float, leg_m: float, foot_radius_m: float, hip_z_m: float,
                    half_width_m: float) -> dict:
    """Nested config tables (robot.rotor_inertia, gait, control.pid, actuator) for a robot of
    this mass [kg], leg length (thigh + shank) [m], foot radius [m], hip height above the trunk
    origin [m] and lateral foot distance from the trunk's centre line at q = 0 [m]."""
    m0, l0 = default_size()
    s, time_scale = mass_kg * leg_m / (m0 * l0), math.sqrt(leg_m / l0)
    pid, friction = PidConfig(), JointFrictionConfig()
    body_height = round(foot_radius_m - hip_z_m + DEFAULT_BODY_HEIGHT_RATIO * leg_m, 4)
    inertia_scale = mass_kg * leg_m**2 / (m0 * l0**2)
    return {
        "robot": {"rotor_inertia": _scaled(RobotConfig().rotor_inertia, inertia_scale)},
        "gait": {
            "body_height": body_height,
            "stance_width": round(max(0.0, MIN_STANCE_RATIO * body_height - half_width_m), 4),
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
    """motor.current_limit [A], motor.supply_voltage [V], motor.resistance [Ω] and inductance
    [H] where they must drop, and buses.command.scale [N·m/count] where it must widen, from the (12,) effort [N·m]
    and velocity [rad/s] limits of a file in JOINT_NAMES order (nan: not given; none given:
    legsim's defaults stay)."""
    motor, gear = MotorConfig(), RobotConfig().gear_ratio
    current, voltage = motor.current_limit, motor.supply_voltage
    out = {}
    if np.isfinite(effort_nm).any():
        current = out["current_limit"] = round(float(np.nanmin(effort_nm)) / (motor.kt * gear), 4)
    swinging = np.asarray(velocity_rad_s, dtype=float).reshape(N_LEGS, 3)[:, 1:]  # hips and knees
    if np.isfinite(swinging).any():
        voltage = out["supply_voltage"] = round(float(np.nanmin(swinging)) * motor.ke * gear, 4)
    if voltage / motor.resistance < current:
        out["resistance"] = float(f"{voltage / current:.4g}")
        out["inductance"] = float(f"{motor.inductance * out['resistance'] / motor.resistance:.4g}")
    tables = {"motor": out} if out else {}
    peak_nm = motor.kt * gear * current
    if BUS_HEADROOM * peak_nm > INT16_MAX * CommandBusConfig().scale:
        tables["buses"] = {"command": {"scale": float(f"{BUS_HEADROOM * peak_nm / INT16_MAX:.3g}")}}
    return tables


def _scaled(value, factor: float):
    if isinstance(value, tuple):
        return [_round(v * factor) for v in value]
    return _round(value * factor)


def _round(value: float) -> float:
    """Four significant digits (small robots have small gains)."""
    return float(f"{value:.4g}")
