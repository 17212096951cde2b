"""Time-series recording into preallocated columns (one column per signal, unit in its name)."""

import numpy as np

from legsim.core.layout import JOINT_NAMES, LEGS

AXES = ("x", "y", "z")


def column_names() -> list[str]:
    """All logged signals, in order."""
    names = ["time_s"]
    names += [f"base_pos_{a}_m" for a in AXES]
    names += [f"base_quat_{c}" for c in "wxyz"]
    names += ["base_roll_rad", "base_pitch_rad", "base_yaw_rad"]
    names += [f"base_vel_{a}_mps" for a in AXES]
    names += [f"base_angvel_{a}_radps" for a in AXES]
    names += ["command_vx_mps", "command_vy_mps", "command_yaw_rate_radps"]
    for suffix in ("q_rad", "qd_radps", "qref_rad", "tau_Nm", "current_A", "voltage_V"):
        names += [f"{joint}_{suffix}" for joint in JOINT_NAMES]
    for leg in LEGS:
        names += [f"{leg}_foot_pos_{a}_m" for a in AXES]
        names += [f"{leg}_foot_force_{a}_N" for a in AXES]
        names += [f"{leg}_contact", f"{leg}_stance_planned"]
    return names


class Recorder:
    """Rows of float64 in a (capacity, n_columns) array; ``record`` fills one row."""

    def __init__(self, capacity: int):
        self.names = column_names()
        self.rows = np.full((capacity, len(self.names)), np.nan)
        self.count = 0
        n_joints = len(JOINT_NAMES)
        self._joints = slice(20, 20 + 6 * n_joints)
        self._feet = slice(20 + 6 * n_joints, len(self.names))

    def record(self, time_s, state, rpy, q_ref, command, motor, foot_force_w, contact_mode, stance) -> None:
        """time_s [s]; state: RobotState; rpy: (3,) [rad]; q_ref: (12,) [rad]; command: (3,) vx,
        vy [m/s], yaw rate [rad/s]; motor:
        MotorOutput (torque, current, voltage (12,)); foot_force_w: (4, 3) [N]; contact_mode:
        (4,) 0 none / 1 stick / 2 slip; stance: (4,) planned support legs."""
        if self.count >= len(self.rows):
            return
        row = self.rows[self.count]
        row[0] = time_s
        row[1:4], row[4:8], row[8:11] = state.base_pos_w, state.base_quat, rpy
        row[11:14], row[14:17], row[17:20] = state.base_linvel_w, state.base_angvel_b, command
        joints = row[self._joints].reshape(6, -1)
        joints[0], joints[1], joints[2] = state.q, state.qd, q_ref
        joints[3], joints[4], joints[5] = motor.torque, motor.current, motor.voltage
        feet = row[self._feet].reshape(len(LEGS), 8)
        feet[:, 0:3], feet[:, 3:6] = state.foot_pos_w, foot_force_w
        feet[:, 6], feet[:, 7] = contact_mode, stance
        self.count += 1

    def columns(self) -> dict[str, np.ndarray]:
        """The recorded rows as named columns (copies)."""
        used = self.rows[: self.count]
        return {name: used[:, i].copy() for i, name in enumerate(self.names)}
