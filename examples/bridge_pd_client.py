"""A joint PD controller outside legsim, on the bridge's CAN frames (``legsim bridge``): it needs
only pyzmq (or pyserial for ``--serial``), cantools, numpy and the DBC file of ``legsim export dbc``.

    legsim export dbc --out legsim.dbc
    legsim bridge default --endpoint tcp://127.0.0.1:5555 --set control.pid.derivative_filter_hz=0 &
    python examples/bridge_pd_client.py --dbc legsim.dbc --endpoint tcp://127.0.0.1:5555

Per joint, each tick: q̇ = (q − q_prev)/dt (q_prev = q at the first tick), and

    τ = kp (q_ref − q) + kd (q̇_ref − q̇) + τ_ff

in the operation order of legsim's PID kernel (control/pid.py) with ki = 0 and no derivative
filter: the run equals ``legsim run`` with ``control.pid.derivative_filter_hz=0`` bit for bit.
``--stop-after N`` stops answering after N ticks (a controller that hangs: deadline misses);
``--quit-after N`` disconnects after N ticks (legsim stops the run and keeps its data).
"""

import argparse
import struct
import sys

import cantools
import numpy as np

ID = struct.Struct(">I")
MAGIC = b"LS"  # the serial framing of app/bridge/links.py


class ZmqTransport:
    def __init__(self, endpoint: str):
        import zmq

        self.socket = zmq.Context().socket(zmq.PAIR)
        self.socket.setsockopt(zmq.LINGER, 0)
        self.socket.connect(endpoint)

    def send(self, parts: list[bytes]) -> None:
        self.socket.send_multipart(parts)

    def receive(self) -> list[bytes]:
        return self.socket.recv_multipart()

    def close(self) -> None:
        self.socket.close()


class SerialTransport:
    """"LS", the part count, each part's length and bytes, a checksum (sum mod 256)."""

    def __init__(self, port: str, baud: int):
        import serial

        self.port = serial.serial_for_url(port, baudrate=baud, timeout=None)

    def send(self, parts: list[bytes]) -> None:
        body = bytes([len(parts)]) + b"".join(bytes([len(p)]) + p for p in parts)
        self.port.write(MAGIC + body + bytes([sum(body) % 256]))

    def receive(self) -> list[bytes]:
        while True:
            while self.port.read(1) != MAGIC[:1] or self.port.read(1) != MAGIC[1:]:
                pass
            count = self.port.read(1)
            parts, body = [], bytearray(count)
            for _ in range(count[0]):
                size = self.port.read(1)
                part = self.port.read(size[0])
                parts.append(part)
                body += size + part
            if self.port.read(1)[0] == sum(body) % 256:
                return parts

    def close(self) -> None:
        self.port.close()


def per_joint(text: str, kinds: list[str], legs: list[str]) -> np.ndarray:
    """"80,80,60" (one value per joint kind) or "80" -> (n_joints,)."""
    values = [float(v) for v in text.split(",")]
    if len(values) == 1:
        values *= len(kinds)
    if len(values) != len(kinds):
        raise SystemExit(f"expected 1 or {len(kinds)} comma-separated values, got {text!r}")
    return np.tile(values, len(legs))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--dbc", required=True, help="the DBC file of `legsim export dbc`")
    parser.add_argument("--endpoint", default="tcp://127.0.0.1:5555")
    parser.add_argument("--serial", default=None, help="a serial port instead of --endpoint (pyserial)")
    parser.add_argument("--baud", type=int, default=1_000_000)
    parser.add_argument("--kp", default="80,80,60", help="N·m/rad per joint kind (the default scenario's)")
    parser.add_argument("--kd", default="2,2,1", help="N·m·s/rad per joint kind")
    parser.add_argument("--dt", type=float, default=0.001, help="control period sim.control_dt, s")
    parser.add_argument("--stop-after", type=int, default=None, help="stop answering after this many ticks")
    parser.add_argument("--quit-after", type=int, default=None, help="disconnect after this many ticks")
    args = parser.parse_args()
    db = cantools.database.load_file(args.dbc)
    by_id = {m.frame_id: m for m in db.messages}
    legs = [m.name.split("_", 1)[1] for m in db.messages if m.name.startswith("Command_")]
    command = db.get_message_by_name(f"Command_{legs[0]}")
    kinds = [s.name[len(legs[0]) + 1: -len("_tau")] for s in command.signals]
    joints = [f"{leg}_{kind}" for leg in legs for kind in kinds]
    kp, kd = per_joint(args.kp, kinds, legs), per_joint(args.kd, kinds, legs)
    inv_dt = 1.0 / args.dt
    q_prev = None
    link = ZmqTransport(args.endpoint) if args.serial is None else SerialTransport(args.serial, args.baud)
    link.send([b"HELLO"])
    ticks = 0
    while True:
        parts = link.receive()
        if parts[0] == b"END":
            break
        signals = {}
        for raw in parts:
            signals.update(by_id[ID.unpack_from(raw)[0]].decode(raw[ID.size:], decode_choices=False))
        tick = signals["tick"]
        q, q_ref, qd_ref, tau_ff = (np.array([signals[f"{j}_{s}"] for j in joints]) for s in ("q", "q_ref", "qd_ref", "tau_ff"))
        qd = np.zeros_like(q) if q_prev is None else (q - q_prev) * inv_dt
        q_prev = q
        tau = kp * (q_ref - q) + 0.0 + kd * (1.0 * qd_ref - qd) + tau_ff  # legsim's PID, ki = 0
        ticks += 1
        if args.quit_after is not None and ticks > args.quit_after:
            break  # a controller that goes away: legsim stops the run
        if args.stop_after is not None and ticks > args.stop_after:
            if ticks == args.stop_after + 1:
                print(f"bridge_pd_client: stopped answering after {args.stop_after} ticks", file=sys.stderr, flush=True)
            continue  # a hung controller: legsim's deadline passes
        answer = [ID.pack(db.get_message_by_name("CommandTick").frame_id)
                  + db.get_message_by_name("CommandTick").encode({"tick": tick})]
        for i, leg in enumerate(legs):
            message = db.get_message_by_name(f"Command_{leg}")
            values = {f"{leg}_{k}_tau": float(tau[i * len(kinds) + j]) for j, k in enumerate(kinds)}
            answer.append(ID.pack(message.frame_id) + message.encode(values))
        link.send(answer)
    print(f"bridge_pd_client: {ticks} ticks", file=sys.stderr)
    link.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
