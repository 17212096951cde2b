"""Time-series recording into preallocated columns (one column per signal, unit and frame in its
name: ``_w`` world, ``_b`` trunk body frame).

A row stamped t holds the state sensed at t (pose, velocities, q, q̇, foot positions), the
references and command in force at t, and the actuation and contact forces applied over the step
[t, t + physics_dt] (for the final row, the step that ended at t).
"""

from operator import is_
from typing import NamedTuple

import numpy as np
from numba import njit

from legsim.core.kernel_args import bind
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.core.state import StateArrays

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
        "robot_side": [f"est_base_{a}_rad" for a in ("roll", "pitch", "yaw")]
        + [f"est_base_vel_w_{a}_mps" for a in AXES]
        + [f"imu_gyro_b_{a}_radps" for a in AXES]
        + [f"imu_accel_b_{a}_mps2" for a in AXES]
        + [f"{joint}_q_meas_rad" for joint in JOINT_NAMES]
        + [f"{joint}_tau_motor_cmd_Nm" for joint in JOINT_NAMES],
        "monitor": [f"{leg}_cond_M" for leg in LEGS],
    }


def column_names() -> list[str]:
    """All logged signals, in order."""
    return [name for names in column_groups().values() for name in names]


ROBOT_SIDE_START = column_names().index("est_base_roll_rad")
MONITOR_START = column_names().index(f"{LEGS[0]}_cond_M")


class JointRow(NamedTuple):
    """The joint signals of a row besides q and q̇, (nj,) each: q_ref [rad], tau_cmd [N·m], and the
    motors' torque [N·m], current [A] and voltage [V]."""

    q_ref: np.ndarray
    tau_cmd: np.ndarray
    torque: np.ndarray
    current: np.ndarray
    voltage: np.ndarray


class FootRow(NamedTuple):
    """The foot signals of a row besides their positions: force_w (4, 3) [N], normal_w (4, 3) the
    ground normal under each foot, mode (4,) contact mode, stance (4,) planned support legs."""

    force_w: np.ndarray
    normal_w: np.ndarray
    mode: np.ndarray
    stance: np.ndarray


class RobotSideRow(NamedTuple):
    """The robot-side signals of a row: the estimate's rpy (3,) [rad] and linvel_w (3,) [m/s], the
    delivered gyro_b (3,) [rad/s] and accel_b (3,) [m/s²], the encoder angles q_meas (nj,) [rad],
    the drivers' torque commands motor_cmd (nj,) [N·m]."""

    rpy: np.ndarray
    linvel_w: np.ndarray
    gyro_b: np.ndarray
    accel_b: np.ndarray
    q_meas: np.ndarray
    motor_cmd: np.ndarray


class Row(NamedTuple):
    """Everything one row reads: at (2,) its time [s] and trunk height [m] and index (1,) the row
    (buffers the Recorder writes), the truth (StateArrays), command (3,) vx, vy [m/s], yaw rate
    [rad/s], JointRow, FootRow, RobotSideRow and cond_m (4,) the cond(M) monitor's latest values."""

    at: np.ndarray
    index: np.ndarray
    state: StateArrays
    command: np.ndarray
    joints: JointRow
    feet: FootRow
    robot_side: RobotSideRow
    cond_m: np.ndarray


class Recorder:
    """Rows of float64 in a (capacity, n_columns) array; ``record`` fills one row."""

    def __init__(self, capacity: int):
        self.names = column_names()
        self.rows = np.full((capacity, len(self.names)), np.nan)
        self.count = 0
        self._at, self._index = np.zeros(2), np.zeros(1, dtype=np.int64)
        self._copies = (np.zeros(3), np.zeros(len(JOINT_NAMES)), np.zeros(len(LEGS)))  # command, tau_cmd, stance
        self._sources: tuple = ()  # the objects and arrays the bound row writer reads
        self._write = None

    def record(
        self, time_s, state, height, q_ref, tau_cmd, command, motor, foot_force_w, normal_w, contact_mode, stance,
        view, readings, motor_cmd, cond_m,
    ):
        """time_s [s]; state: RobotState; height: trunk centre above the ground under it (vertical)
        [m]; q_ref, tau_cmd: (12,) [rad], [N·m]; command: (3,) vx, vy [m/s], yaw rate [rad/s];
        motor: MotorOutput (torque, current, voltage (12,)); foot_force_w: (4, 3) [N]; normal_w:
        (4, 3) ground normal under each foot; contact_mode: (4,) 0 none / 1 stick / 2 slip; stance: (4,) planned
        support legs; view: the robot-side RobotState (estimate, encoder angles); readings: the
        SensorReadings delivered to the robot side; motor_cmd: (12,) torque commands as the drivers
        received them (after the CAN bus and fault masks) [N·m]; cond_m: (4,) the cond(M) monitor's
        latest condition number per leg (NaN with the monitor off).

        The row writer is compiled once for these buffers (core.kernel_args.bind) and bound again
        only if one of them is another object than last time; command, tau_cmd and stance (new
        arrays now and then in the loop) are copied into the recorder's own."""
        if self.count >= len(self.rows):
            raise IndexError(f"recorder full ({len(self.rows)} rows)")
        sources = (state, q_ref, motor, foot_force_w, normal_w, contact_mode, view, readings, motor_cmd, cond_m)
        if len(sources) != len(self._sources) or not all(map(is_, sources, self._sources)):
            self._sources, self._write = sources, bind(_write_row, self.rows, self._row(*sources))
        copied_command, copied_tau, copied_stance = self._copies
        copied_command[:], copied_tau[:], copied_stance[:] = command, tau_cmd, stance
        self._at[0], self._at[1], self._index[0] = time_s, height, self.count
        self._write()
        self.count += 1

    def _row(self, state, q_ref, motor, foot_force_w, normal_w, contact_mode, view, readings, motor_cmd, cond_m) -> Row:
        command, tau_cmd, stance = self._copies
        joints = JointRow(q_ref, tau_cmd, motor.torque, motor.current, motor.voltage)
        robot_side = RobotSideRow(view.base_rpy, view.base_linvel_w, readings.gyro_b, readings.accel_b, view.q, motor_cmd)
        return Row(self._at, self._index, state.arrays(), command, joints, FootRow(foot_force_w, normal_w, contact_mode,
                                                                                   stance), robot_side, cond_m)

    def columns(self) -> dict[str, np.ndarray]:
        """The recorded rows as named columns (copies)."""
        used = self.rows[: self.count]
        return {name: used[:, i].copy() for i, name in enumerate(self.names)}


@njit(cache=True)
def _write_row(rows, r):
    """Fill row r.index[0] of rows in column_groups() order from the Row r (compiled: ~20 slice
    copies per row in Python cost more than the rest of a physics step)."""
    row, state, joints, feet = rows[r.index[0]], r.state, r.joints, r.feet
    row[0] = r.at[0]
    row[1:4], row[4], row[5:9], row[9:12] = state.base_pos_w, r.at[1], state.base_quat, state.base_rpy
    row[12:15], row[15:18], row[18:21] = state.base_linvel_w, state.base_angvel_b, r.command
    n, start = state.q.shape[0], 21
    for signal in (state.q, state.qd, joints.q_ref, joints.tau_cmd, joints.torque, joints.current, joints.voltage):
        row[start : start + n] = signal
        start += n
    foot_pos, force, normal = state.foot_pos_w, feet.force_w, feet.normal_w
    for leg in range(foot_pos.shape[0]):
        row[start : start + 3], row[start + 3 : start + 6] = foot_pos[leg], force[leg]
        row[start + 6] = force[leg, 0] * normal[leg, 0] + force[leg, 1] * normal[leg, 1] + force[leg, 2] * normal[leg, 2]
        row[start + 7], row[start + 8] = feet.mode[leg], feet.stance[leg]
        start += 9
    side, start = r.robot_side, ROBOT_SIDE_START
    row[start : start + 3], row[start + 3 : start + 6] = side.rpy, side.linvel_w
    row[start + 6 : start + 9], row[start + 9 : start + 12] = side.gyro_b, side.accel_b
    row[start + 12 : start + 12 + n] = side.q_meas
    row[start + 12 + n : start + 12 + 2 * n] = side.motor_cmd
    row[MONITOR_START : MONITOR_START + r.cond_m.shape[0]] = r.cond_m
