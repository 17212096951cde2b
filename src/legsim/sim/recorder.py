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
        self._foot_block = self.names.index(f"{LEGS[0]}_foot_pos_x_m")

    def record(self, time_s, base, joints, feet) -> None:
        """time_s [s]; base: (16,) pos, quat, rpy, linvel_w, angvel_b; joints: (6, 12) q, qd,
        q_ref, tau, current, voltage; feet: (4, 8) pos_w, force_w, contact mode, planned stance."""
        if self.count >= len(self.rows):
            return
        row = self.rows[self.count]
        row[0] = time_s
        row[1:17] = base
        row[17 : 17 + 72] = joints.reshape(-1)
        row[self._foot_block :] = feet.reshape(-1)
        self.count += 1

    def columns(self) -> dict[str, np.ndarray]:
        """The recorded rows as named columns (copies)."""
        used = self.rows[: self.count]
        return {name: used[:, i].copy() for i, name in enumerate(self.names)}
