"""Robot logs written for tests: a legsim-named table as Parquet, the same as a CSV under other
names and units with its column map, and as a ROS 2 bag (MCAP) of JointState and Imu messages
written with rosbags (a Unitree-style low state: per-motor q, dq, tau_est and the IMU)."""

from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.csv as pa_csv
import pyarrow.parquet as pq

from legsim.core.layout import QUADRUPED

JOINTS = QUADRUPED.joint_names
FLIPPED = "FR_hip"  # the CSV logs this joint with its sign flipped


def write_parquet(path: Path, columns: dict[str, np.ndarray]) -> Path:
    pq.write_table(pa.table({k: pa.array(np.asarray(v)) for k, v in columns.items()}), path)
    return path


def write_mapped_csv(folder: Path, columns: dict[str, np.ndarray]) -> tuple[Path, Path]:
    """The legsim columns as motor-numbered CSV columns, angles in degrees, time in ms, FLIPPED
    with its sign flipped; returns (csv, column map)."""
    table = {"stamp_ms": columns["time_s"] * 1e3}
    lines = ["[log]", 'time = "stamp_ms"', 'time_unit = "ms"', "[log.columns]"]
    for i, joint in enumerate(JOINTS):
        sign = -1.0 if joint == FLIPPED else 1.0
        table[f"motor{i}_q_deg"] = sign * np.degrees(columns[f"{joint}_q_rad"])
        lines.append(f'{joint}_q_rad = {{ source = "motor{i}_q_deg", unit = "deg", sign = {int(sign)} }}')
        for signal in ("qref_rad", "tau_cmd_Nm", "tau_Nm", "qd_radps"):
            name = f"{joint}_{signal}"
            if name in columns:
                table[f"motor{i}_{signal}"] = columns[name]
                lines.append(f'{name} = "motor{i}_{signal}"')
    for name in ("base_roll_rad", "base_pitch_rad", "base_yaw_rad"):
        if name in columns:
            table[name.replace("base_", "imu_")] = columns[name]
            lines.append(f'{name} = "{name.replace("base_", "imu_")}"')
    csv, cmap = folder / "robot.csv", folder / "robot_map.toml"
    pa_csv.write_csv(pa.table(table), csv)
    cmap.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return csv, cmap


def write_bag(path: Path, columns: dict[str, np.ndarray]) -> Path:
    """A ROS 2 MCAP bag: /joint_states (sensor_msgs/JointState: position, velocity, effort per
    motor, effort = tau_cmd) and /imu (roll and pitch as a quaternion); returns its column map."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_HUMBLE)
    JointState, Header, Time = (store.types[n] for n in ("sensor_msgs/msg/JointState", "std_msgs/msg/Header",
                                                         "builtin_interfaces/msg/Time"))  # fmt: skip
    q = np.column_stack([columns[f"{j}_q_rad"] for j in JOINTS])
    tau = np.column_stack([columns[f"{j}_tau_cmd_Nm"] for j in JOINTS])
    qref = np.column_stack([columns[f"{j}_qref_rad"] for j in JOINTS])
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        joints = writer.add_connection("/joint_states", JointState.__msgtype__, typestore=store)
        refs = writer.add_connection("/joint_refs", JointState.__msgtype__, typestore=store)
        for k, t in enumerate(columns["time_s"]):
            ns = int(round((t + 1.0) * 1e9))  # the bag's clock starts at 1 s: the log starts at its first sample
            header = Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9), frame_id="")
            for connection, position in ((joints, q[k]), (refs, qref[k])):
                message = JointState(header=header, name=list(JOINTS), position=position, velocity=np.zeros(12),
                                     effort=tau[k])  # fmt: skip
                writer.write(connection, ns, store.serialize_cdr(message, JointState.__msgtype__))
    cmap = path.with_suffix(".toml")
    lines = ["[log.columns]"]
    for i, joint in enumerate(JOINTS):
        lines += [f'{joint}_q_rad = "/joint_states.position.{i}"', f'{joint}_tau_cmd_Nm = "/joint_states.effort.{i}"',
                  f'{joint}_qref_rad = "/joint_refs.position.{i}"']  # fmt: skip
    cmap.write_text("\n".join(["[log]"] + lines) + "\n", encoding="utf-8")
    return cmap
