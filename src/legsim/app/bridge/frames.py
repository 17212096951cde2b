"""The bridge's CAN frames, one DBC for any robot layout (core/layout.py), encoded and decoded
with cantools; ``legsim export dbc`` writes the database.

legsim → controller, every control tick (ids for leg i of the layout, in ``legs`` order):

| frame | id | length | signals |
| --- | --- | --- | --- |
| ``Tick`` | 0x100 | 8 | ``tick`` (uint32): the exchange's number, from 0 |
| ``JointState_<leg>`` | 0x110 + i | 8 × kinds | ``<joint>_q`` [rad]: the encoder angles as the joint-state bus delivered them |
| ``JointRef_<leg>`` | 0x120 + i | 8 × kinds | ``<joint>_q_ref`` [rad]: the planner's reference, interpolated to now |
| ``JointRate_<leg>`` | 0x130 + i | 8 × kinds | ``<joint>_qd_ref`` [rad/s] |
| ``JointFf_<leg>`` | 0x140 + i | 8 × kinds | ``<joint>_tau_ff`` [N·m]: the model feed-forward (control.feedforward) |
| ``Imu`` | 0x150 | 48 | ``gyro_x..z`` [rad/s], ``accel_x..z`` [m/s²] as the IMU bus delivered them, trunk frame |

controller → legsim, its answer to each tick:

| frame | id | length | signals |
| --- | --- | --- | --- |
| ``CommandTick`` | 0x200 | 8 | ``tick``: the tick answered (older answers are dropped) |
| ``Command_<leg>`` | 0x210 + i | 8 × kinds | ``<joint>_tau`` [N·m]: the joint torque command (clipped at the torque limit) |

Every value signal is an IEEE double (little-endian, DBC ``SIG_VALTYPE_ 2``) in a CAN FD frame
(3 joints per leg: 24 bytes), so a frame carries the robot side's values exactly: the buses' own
delay, loss and quantisation act inside legsim as in ``legsim run`` (buses.*). On the wire
(server.py) a frame is its id as 4 bytes big-endian followed by its data.
"""

import struct

import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.core.layout import RobotLayout
from legsim.core.optional import require

TICK_ID, IMU_ID, COMMAND_TICK_ID = 0x100, 0x150, 0x200
SENSOR_BASES = {"JointState": (0x110, "q", "rad"), "JointRef": (0x120, "q_ref", "rad"),
                "JointRate": (0x130, "qd_ref", "rad/s"), "JointFf": (0x140, "tau_ff", "N*m")}
COMMAND_BASE = (0x210, "tau", "N*m")
IMU_SIGNALS = (("gyro_x", "rad/s"), ("gyro_y", "rad/s"), ("gyro_z", "rad/s"),
               ("accel_x", "m/s^2"), ("accel_y", "m/s^2"), ("accel_z", "m/s^2"))
MAX_DOUBLES_PER_FRAME = 8  # a CAN FD frame's 64 bytes
ID_BYTES = struct.Struct(">I")
# the DBC's header: its nodes and the bus type, so that cantools writes the FD frames' VFrameFormat
CAN_FD_HEADER = ('VERSION ""\n\nNS_ :\n\nBS_:\n\nBU_: legsim controller\n\n'
                 'BA_DEF_  "BusType" STRING ;\nBA_DEF_DEF_  "BusType" "";\nBA_ "BusType" "CAN FD";\n')


def _doubles(names_units, comment: str):
    from cantools.database.conversion import BaseConversion
    from cantools.database.can import Signal

    return [Signal(name, 64 * i, 64, "little_endian", True, conversion=BaseConversion.factory(1, 0, None, True),
                   unit=unit, comment=comment) for i, (name, unit) in enumerate(names_units)]  # fmt: skip


def _message(frame_id: int, name: str, signals, sender: str, comment: str, fd: bool = True):
    from cantools.database.can import Message

    length = max(8, 8 * len(signals)) if fd else 8
    return Message(frame_id, name, length, signals, senders=[sender], comment=comment, is_fd=fd and length > 8)


def robot_database(layout: RobotLayout):
    """The cantools Database of ``layout``'s bridge frames (the module's tables)."""
    cantools = require("cantools", "cantools", "bridge", "the bridge and `legsim export dbc`")
    from cantools.database.can import Signal

    kinds = layout.joint_kinds
    if len(kinds) > MAX_DOUBLES_PER_FRAME:
        raise LegsimInputError(f"robot {layout.name}: {len(kinds)} joints per leg; the bridge's frames carry at most "
                               f"{MAX_DOUBLES_PER_FRAME}")  # fmt: skip
    messages = [_message(TICK_ID, "Tick", [Signal("tick", 0, 32)], "legsim",
                         "control tick of the frames that follow", fd=False)]
    for frame, (base, suffix, unit) in SENSOR_BASES.items():
        for i, leg in enumerate(layout.legs):
            signals = _doubles([(f"{leg}_{kind}_{suffix}", unit) for kind in kinds], f"{frame} {leg}")
            messages.append(_message(base + i, f"{frame}_{leg}", signals, "legsim", f"{frame} of leg {leg}"))
    messages.append(_message(IMU_ID, "Imu", _doubles(IMU_SIGNALS, "IMU as delivered"), "legsim", "IMU, trunk frame"))
    messages.append(_message(COMMAND_TICK_ID, "CommandTick", [Signal("tick", 0, 32)], "controller",
                             "the tick these commands answer", fd=False))
    base, suffix, unit = COMMAND_BASE
    for i, leg in enumerate(layout.legs):
        signals = _doubles([(f"{leg}_{kind}_{suffix}", unit) for kind in kinds], f"Command {leg}")
        messages.append(_message(base + i, f"Command_{leg}", signals, "controller", f"joint torques of leg {leg}"))
    db = cantools.database.load_string(CAN_FD_HEADER, "dbc")  # a CAN FD bus: the DBC marks the FD frames
    db.messages.extend(messages)
    db.refresh()
    return db


def dbc_text(layout: RobotLayout) -> str:
    """The DBC file of ``layout``'s bridge frames."""
    return robot_database(layout).as_dbc_string()


class FrameCodec:
    """Encodes the sensor frames of a tick and decodes the controller's answer, for ``layout``."""

    def __init__(self, layout: RobotLayout):
        self.layout, self.db = layout, robot_database(layout)
        self.kinds, self.legs = layout.joint_kinds, layout.legs
        self._by_id = {m.frame_id: m for m in self.db.messages}
        self._errors = require("cantools.database.errors", "cantools", "bridge", "the bridge")

    def sensor_frames(self, tick: int, values: dict[str, np.ndarray], imu: np.ndarray) -> list[bytes]:
        """The frames of one tick on the wire. values: "q", "q_ref", "qd_ref", "tau_ff" -> (n_joints,);
        imu (6,): gyro [rad/s], specific force [m/s²]."""
        frames = [self._wire(TICK_ID, {"tick": tick % 2**32})]
        n = len(self.kinds)
        for frame, (base, suffix, _) in SENSOR_BASES.items():
            column = values[suffix]
            for i, leg in enumerate(self.legs):
                frames.append(self._wire(base + i, {f"{leg}_{k}_{suffix}": float(column[i * n + j])
                                                    for j, k in enumerate(self.kinds)}))  # fmt: skip
        frames.append(self._wire(IMU_ID, {name: float(v) for (name, _), v in zip(IMU_SIGNALS, imu)}))
        return frames

    def command_frames(self, tick: int, tau: np.ndarray) -> list[bytes]:
        """The controller's answer on the wire: CommandTick, then Command_<leg>."""
        base, suffix, _ = COMMAND_BASE
        n = len(self.kinds)
        return [self._wire(COMMAND_TICK_ID, {"tick": tick % 2**32})] + [
            self._wire(base + i, {f"{leg}_{k}_{suffix}": float(tau[i * n + j]) for j, k in enumerate(self.kinds)})
            for i, leg in enumerate(self.legs)]

    def decode(self, frames: list[bytes]) -> dict[str, dict[str, float]]:
        """{message name: {signal: value}} of wire frames (a short frame, an unknown id or a wrong
        length: a ValueError)."""
        out = {}
        for raw in frames:
            if len(raw) < ID_BYTES.size:
                raise ValueError(f"a frame of {len(raw)} bytes (at least the 4-byte id)")
            frame_id = ID_BYTES.unpack_from(raw)[0]
            message = self._by_id.get(frame_id)
            if message is None:
                raise ValueError(f"unknown frame id 0x{frame_id:X}")
            try:
                out[message.name] = message.decode(raw[ID_BYTES.size:], decode_choices=False, scaling=True)
            except self._errors.DecodeError as err:
                raise ValueError(f"frame {message.name}: {err}") from None
        return out

    def command(self, decoded: dict[str, dict[str, float]]) -> tuple[int, np.ndarray]:
        """(tick answered, τ (n_joints,) [N·m]) of a decoded answer; a ValueError for a missing frame."""
        base, suffix, _ = COMMAND_BASE
        try:
            tick = int(decoded["CommandTick"]["tick"])
            tau = [decoded[f"Command_{leg}"][f"{leg}_{k}_{suffix}"] for leg in self.legs for k in self.kinds]
        except KeyError as err:
            raise ValueError(f"the answer lacks {err.args[0]}") from None
        return tick, np.array(tau, dtype=float)

    def _wire(self, frame_id: int, signals: dict) -> bytes:
        return ID_BYTES.pack(frame_id) + self._by_id[frame_id].encode(signals, scaling=True, padding=True)
