"""Time-series recording into preallocated columns (one column per signal, unit and frame in its
name: ``_w`` world, ``_b`` trunk body frame).

A row stamped t holds the state sensed at t (pose, velocities, q, q̇, foot positions), the
references and command in force at t, and the actuation and contact forces applied over the step
[t, t + physics_dt] (for the final row, the step that ended at t).
"""

import numpy as np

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
        self._slices, start = {}, 0
        for group, names in column_groups().items():
            self._slices[group] = slice(start, start + len(names))
            start += len(names)

    def record(
        self, time_s, state, height, q_ref, tau_cmd, command, motor, foot_force_w, normal_w, contact_mode, stance
    ):
        """time_s [s]; state: RobotState; height: trunk centre above the ground under it (vertical)
        [m]; q_ref, tau_cmd: (12,) [rad], [N·m]; command: (3,) vx,
        vy [m/s], yaw rate [rad/s]; motor: MotorOutput (torque, current, voltage (12,));
        foot_force_w: (4, 3) [N]; normal_w: (3,) ground normal; contact_mode: (4,) 0 none /
        1 stick / 2 slip; stance: (4,) planned support legs."""
        if self.count >= len(self.rows):
            raise IndexError(f"recorder full ({len(self.rows)} rows)")
        row, cut = self.rows[self.count], self._slices
        row[0] = time_s
        base = row[cut["base"]]
        base[0:3], base[3], base[4:8] = state.base_pos_w, height, state.base_quat
        base[8:11], base[11:14], base[14:17] = state.base_rpy, state.base_linvel_w, state.base_angvel_b
        row[cut["command"]] = command
        joints = row[cut["joints"]].reshape(len(JOINT_SIGNALS), -1)
        joints[0], joints[1], joints[2], joints[3] = state.q, state.qd, q_ref, tau_cmd
        joints[4], joints[5], joints[6] = motor.torque, motor.current, motor.voltage
        feet = row[cut["feet"]].reshape(len(LEGS), len(FOOT_SIGNALS))
        feet[:, 0:3], feet[:, 3:6], feet[:, 6] = state.foot_pos_w, foot_force_w, foot_force_w @ normal_w
        feet[:, 7], feet[:, 8] = contact_mode, stance
        self.count += 1

    def columns(self) -> dict[str, np.ndarray]:
        """The recorded rows as named columns (copies)."""
        used = self.rows[: self.count]
        return {name: used[:, i].copy() for i, name in enumerate(self.names)}
