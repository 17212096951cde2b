"""What ``legsim log inspect`` says about a log: its rate, length, the legsim signals found by
group, its gaps and bridged missing values, and which replays it allows."""

from legsim.app.simreal.log import RobotLog
from legsim.core.layout import RobotLayout

MAX_GAPS_LISTED = 5


def signal_groups(log: RobotLog, layout: RobotLayout) -> dict[str, int]:
    """Group -> how many of its columns the log holds."""
    joints, legs = layout.joint_names, layout.legs
    groups = {
        "joint angles (q_rad)": [f"{j}_q_rad" for j in joints],
        "joint rates (qd_radps)": [f"{j}_qd_radps" for j in joints],
        "joint references (qref_rad)": [f"{j}_qref_rad" for j in joints],
        "commanded torques (tau_cmd_Nm)": [f"{j}_tau_cmd_Nm" for j in joints],
        "joint torques (tau_Nm)": [f"{j}_tau_Nm" for j in joints],
        "motor currents (current_A)": [f"{j}_current_A" for j in joints],
        "trunk attitude (base_roll/pitch/yaw_rad)": ["base_roll_rad", "base_pitch_rad", "base_yaw_rad"],
        "IMU (imu_gyro/accel)": [f"imu_{s}_b_{a}_{u}" for s, u in (("gyro", "radps"), ("accel", "mps2")) for a in "xyz"],
        "foot normal forces (foot_force_n_N)": [f"{leg}_foot_force_n_N" for leg in legs],
    }
    return {group: sum(n in log.columns for n in names) for group, names in groups.items() if names}


def replay_drives(log: RobotLog, layout: RobotLayout) -> list[str]:
    """The --drive values this log supports."""
    drives = []
    if all(log.has(f"{j}_tau_cmd_Nm") or log.has(f"{j}_tau_Nm") for j in layout.joint_names):
        drives.append("torque")
    if all(log.has(f"{j}_qref_rad") for j in layout.joint_names):
        drives.append("reference")
    return drives


def inspect_lines(log: RobotLog, layout: RobotLayout) -> list[str]:
    """The report, one line each."""
    lines = [f"log: {log.source}",
             f"file rate: {log.file_rate_hz:.4g} Hz; duration {log.duration_s:.3f} s; "
             f"{len(log.time_s)} samples at the control rate ({1.0 / (log.time_s[1] - log.time_s[0]):.4g} Hz)",
             f"columns in legsim's names: {len(log.columns)}"]  # fmt: skip
    groups = signal_groups(log, layout)
    n_joints, n_feet = layout.n_joints, len(layout.legs)
    for group, found in groups.items():
        total = 3 if "trunk" in group else 6 if "IMU" in group else n_feet if "foot" in group else n_joints
        lines.append(f"  {group}: {found}/{total}")
    if log.gaps:
        listed = ", ".join(f"{a:.3f}-{b:.3f} s" for a, b in log.gaps[:MAX_GAPS_LISTED])
        more = f" and {len(log.gaps) - MAX_GAPS_LISTED} more" if len(log.gaps) > MAX_GAPS_LISTED else ""
        lines.append(f"gaps (bridged by interpolation): {len(log.gaps)}: {listed}{more}")
    else:
        lines.append("gaps: none")
    if log.nan_filled:
        worst = max(log.nan_filled, key=log.nan_filled.get)
        lines.append(f"missing values bridged: {sum(log.nan_filled.values())} in {len(log.nan_filled)} columns "
                     f"(most: {worst}, {log.nan_filled[worst]})")  # fmt: skip
    drives = replay_drives(log, layout)
    lines.append(f"replay-log --drive: {', '.join(drives) if drives else 'none (no torques, no references)'}")
    return lines
