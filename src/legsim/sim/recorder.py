"""Time-series recording into preallocated columns (one column per signal, unit and frame in its
name: ``_w`` world, ``_b`` trunk body frame).

A row stamped t holds the state sensed at t (pose, velocities, q, q̇, foot positions), the
references and command in force at t, and the actuation and contact forces applied over the step
[t, t + physics_dt] (for the final row, the step that ended at t).
"""

import numpy as np
from numba import njit

from legsim.core.layout import JOINT_NAMES, LEGS

AXES = ("x", "y", "z")
JOINT_SIGNALS = ("q_rad", "qd_radps", "qref_rad", "tau_cmd_Nm", "tau_Nm", "current_A", "voltage_V")
FOOT_SIGNALS = (
    [f"foot_pos_w_{a}_m" for a in AXES]
    + [f"foot_force_w_{a}_N" for a in AXES]
    + ["foot_force_n_N", "contact", "stance_planned"]
)


def column_groups() -> dict[str, list[str]]:
    """Column names by group, in recording order."""
    return {
        "time": ["time_s"],
        "base": [f"base_pos_w_{a}_m" for a in AXES]
        + ["base_height_m"]
        + [f"base_quat_q{c}" for c in "wxyz"]
        + ["base_roll_rad", "base_pitch_rad", "base_yaw_rad"]
        + [f"base_vel_w_{a}_mps" for a in AXES]
        + [f"base_angvel_b_{a}_radps" for a in AXES],
        "command": ["command_vx_mps", "command_vy_mps", "command_yaw_rate_radps"],
        "joints": [f"{joint}_{signal}" for signal in JOINT_SIGNALS for joint in JOINT_NAMES],
        "feet": [f"{leg}_{signal}" for leg in LEGS for signal in FOOT_SIGNALS],
    }


def column_names() -> list[str]:
    """All logged signals, in order."""
    return [name for names in column_groups().values() for name in names]


class Recorder:
    """Rows of float64 in a (capacity, n_columns) array; ``record`` fills one row."""

    def __init__(self, capacity: int):
        self.names = column_names()
        self.rows = np.full((capacity, len(self.names)), np.nan)
        self.count = 0

    def record(
        self, time_s, state, height, q_ref, tau_cmd, command, motor, foot_force_w, normal_w, contact_mode, stance
    ):
        """time_s [s]; state: RobotState; height: trunk centre above the ground under it (vertical)
        [m]; q_ref, tau_cmd: (12,) [rad], [N·m]; command: (3,) vx, vy [m/s], yaw rate [rad/s];
        motor: MotorOutput (torque, current, voltage (12,)); foot_force_w: (4, 3) [N]; normal_w:
        (3,) ground normal; contact_mode: (4,) 0 none / 1 stick / 2 slip; stance: (4,) planned
        support legs."""
        if self.count >= len(self.rows):
            raise IndexError(f"recorder full ({len(self.rows)} rows)")
        _write_row(
            self.rows[self.count], time_s, state.base_pos_w, height, state.base_quat, state.base_rpy,
            state.base_linvel_w, state.base_angvel_b, command, state.q, state.qd, q_ref, tau_cmd, motor.torque,
            motor.current, motor.voltage, state.foot_pos_w, foot_force_w, normal_w, contact_mode, stance,
        )
        self.count += 1

    def columns(self) -> dict[str, np.ndarray]:
        """The recorded rows as named columns (copies)."""
        used = self.rows[: self.count]
        return {name: used[:, i].copy() for i, name in enumerate(self.names)}


@njit(cache=True)
def _write_row(
    row, time_s, base_pos, height, quat, rpy, linvel, angvel, command, q, qd, q_ref, tau_cmd, torque, current,
    voltage, foot_pos, foot_force, normal, mode, stance,
):
    """Fill one row in column_groups() order (compiled: ~20 slice copies per row in Python cost
    more than the rest of a physics step)."""
    row[0] = time_s
    row[1:4], row[4], row[5:9], row[9:12] = base_pos, height, quat, rpy
    row[12:15], row[15:18], row[18:21] = linvel, angvel, command
    n, start = q.shape[0], 21
    for signal in (q, qd, q_ref, tau_cmd, torque, current, voltage):
        row[start : start + n] = signal
        start += n
    for leg in range(foot_pos.shape[0]):
        row[start : start + 3], row[start + 3 : start + 6] = foot_pos[leg], foot_force[leg]
        row[start + 6] = foot_force[leg] @ normal
        row[start + 7], row[start + 8] = mode[leg], stance[leg]
        start += 9
