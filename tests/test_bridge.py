"""``legsim bridge`` and ``legsim export dbc``: the DBC round-trips through cantools; the Python
example client (examples/bridge_pd_client.py) gives ``legsim run``'s run bit for bit; a client
that stops answering costs deadline misses that the command bus counts as lost frames; a client
that disconnects or Ctrl-C ends the run with its data; the C client stands the robot; a port in
use is refused in one line."""

import json
import os
import select
import shutil
import signal
import socket
import subprocess
import sys
import threading
import tty
from pathlib import Path

import cantools
import numpy as np
import pyarrow.parquet as pq
import pytest
import zmq
from cli_runner import legsim_inline

from legsim.app.scenarios import load_config
from legsim.sim.loop import run

ROOT = Path(__file__).resolve().parents[1]
CLIENT = ROOT / "examples" / "bridge_pd_client.py"
NO_DERIVATIVE_FILTER = "control.pid.derivative_filter_hz=0"  # the example client's PD has none


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def dbc(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("dbc") / "legsim.dbc"
    done = subprocess.run([sys.executable, "-m", "legsim", "export", "dbc", "--out", str(path)], capture_output=True,
                          text=True, timeout=120)  # fmt: skip
    assert done.returncode == 0 and done.stdout.strip() == str(path), done.stderr
    return path


def bridge(tmp_path: Path, args: list[str], dbc: Path):
    """(bridge process, client process, endpoint) of ``legsim bridge ARGS`` on a free port and the
    example Python client."""
    endpoint = f"tcp://127.0.0.1:{free_port()}"
    server = subprocess.Popen([sys.executable, "-m", "legsim", "bridge", *args, "--endpoint", endpoint, "--out",
                               str(tmp_path)], cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)  # fmt: skip
    controller = subprocess.Popen(python_client(dbc) + [endpoint], stderr=subprocess.PIPE, text=True)
    return server, controller, endpoint


def finish(server, controller, timeout_s: float = 120) -> tuple[subprocess.CompletedProcess, Path]:
    out, err = server.communicate(timeout=timeout_s)
    controller.wait(timeout=30)
    assert server.returncode == 0, err[-3000:]
    return subprocess.CompletedProcess(server.args, server.returncode, out, err), Path(out.strip().splitlines()[-1])


def test_the_dbc_round_trips_through_cantools(dbc):
    """Every frame of the exported DBC: encode → decode gives the values back (value signals are
    IEEE doubles: exactly; the tick an uint32); FD frames are marked so (24 bytes: 3 doubles)."""
    db = cantools.database.load_file(dbc)
    names = {m.name for m in db.messages}
    assert {"Tick", "Imu", "CommandTick", "JointState_FL", "JointRef_RR", "JointRate_FR", "JointFf_RL",
            "Command_FL"} <= names and len(names) == 23  # fmt: skip
    rng = np.random.default_rng(0)
    for message in db.messages:
        values = {s.name: int(rng.integers(0, 2**32)) if s.name == "tick" else float(rng.normal(0, 10)) for s in message.signals}
        assert message.decode(message.encode(values)) == values
    state = db.get_message_by_name("JointState_FL")
    assert state.is_fd and state.length == 24 and [s.name for s in state.signals] == ["FL_abad_q", "FL_hip_q", "FL_knee_q"]


@pytest.mark.parametrize("frames, text", [([b"\x00\x00\x02"], "at least the 4-byte id"),
                                          ([b"\x00\x00\x07\x77abcd"], "unknown frame id 0x777"),
                                          ([b"\x00\x00\x02\x10abc"], "Command_FL: Wrong data size"),
                                          ([b"\x00\x00\x02\x00" + bytes(8)], "lacks Command_FL")])  # fmt: skip
def test_a_malformed_answer_is_refused_by_the_codec(frames, text):
    """What the bridge counts as a bad answer (a deadline miss), not a crash of the run."""
    from legsim.app.bridge.frames import FrameCodec
    from legsim.core.layout import QUADRUPED

    codec = FrameCodec(QUADRUPED)
    with pytest.raises(ValueError, match=text):
        codec.command(codec.decode(frames))


def test_the_python_client_gives_legsim_run_bit_for_bit(tmp_path, dbc):
    """0.5 s of the default trot through the bridge with the example PD client equals the same
    scenario and seed run by legsim's own PID (ki = 0, no derivative filter): every column."""
    args = ["default", "--duration", "0.5", "--seed", "3", "--set", NO_DERIVATIVE_FILTER]
    server, controller, _ = bridge(tmp_path, args, dbc)
    done, folder = finish(server, controller)
    assert "500 ticks, 500 answered, 0 deadline misses" in done.stderr
    bridged = pq.read_table(folder / "timeseries.parquet").to_pydict()
    _, cfg = load_config("default", [NO_DERIVATIVE_FILTER], 3, 0.5)
    own = run(cfg, np.random.default_rng(3)).columns
    assert set(own) == set(bridged)
    different = [k for k in own if not np.array_equal(own[k], np.asarray(bridged[k], dtype=own[k].dtype), equal_nan=True)]
    assert different == []


def bridge_inline(scenario: str, duration_s: float, timeout_s: float, client: list[str], on_start=None):
    """(RunOutcome, BridgeCounts, client process) of a bridged run in this process (no run folder
    written) with the client command ``client`` + its endpoint; the client's stderr is a pipe;
    ``on_start(client process)`` runs in a thread beside the run when given."""
    from legsim.app.bridge.links import HELLO, ZmqLink
    from legsim.app.bridge.server import Bridge

    endpoint = f"tcp://127.0.0.1:{free_port()}"
    sock = ZmqLink(endpoint)
    try:
        _, cfg = load_config(scenario, [], None, duration_s)
        session = Bridge(cfg, sock, timeout_s)
        controller = subprocess.Popen([*client, endpoint], stderr=subprocess.PIPE, text=True)
        if on_start is not None:
            threading.Thread(target=on_start, args=(controller,), daemon=True).start()
        assert sock.wait_for(HELLO, 60.0)
        outcome, counts = session.run()
    finally:
        sock.close(goodbye=True)
    controller.wait(timeout=30)
    return outcome, counts, controller


def python_client(dbc: Path, *args: str) -> list[str]:
    return [sys.executable, str(CLIENT), "--dbc", str(dbc), *args, "--endpoint"]


def test_a_client_that_stops_answering_costs_deadline_misses_lost_on_the_bus(dbc):
    """The client answers 100 ticks of 200, then hangs: each later tick waits out its 20 ms
    deadline, a miss that the command bus counts as a lost frame (it holds the last command,
    buses.command.policy = "hold"); the run goes on to its end. (A loaded machine may miss one
    of the first deadlines too: misses + answers = ticks.)"""
    outcome, counts, _ = bridge_inline("stand", 0.2, 0.02, python_client(dbc, "--stop-after", "100"))
    assert outcome.status == "ok" and outcome.message is None and len(outcome.columns["time_s"]) == 41
    assert counts.ticks == 200 and counts.answered + counts.deadline_misses == 200
    assert 95 <= counts.answered <= 100 and counts.first_miss_s <= 0.1
    assert outcome.summary["bus_messages"]["buses.command"]["lost"] == counts.deadline_misses
    assert any(e["event"].startswith("bridge: deadline missed") for e in outcome.summary["events"])


def test_a_client_that_disconnects_ends_the_run_with_its_data(dbc):
    outcome, counts, _ = bridge_inline("stand", 5.0, 10.0, python_client(dbc, "--quit-after", "200"))
    assert outcome.status == "ok" and outcome.message.startswith("stopped at t = 0.2")
    assert counts.stopped_by == "client disconnected" and counts.answered == 200
    assert len(outcome.columns["time_s"]) == 41  # 0.2 s of the 5 s at 200 Hz, the data kept


def test_ctrl_c_ends_the_run_with_its_data(dbc):
    """SIGINT while legsim waits on a hung client (30 s deadline): the run stops after that tick,
    its data kept (ticks 0..50: 0.05 s, 11 rows at 200 Hz)."""

    def interrupt_when_hung(controller):
        assert "stopped answering" in controller.stderr.readline()  # legsim now waits on tick 51
        os.kill(os.getpid(), signal.SIGINT)

    outcome, counts, _ = bridge_inline("stand", 5.0, 30.0, python_client(dbc, "--stop-after", "50"),
                                       on_start=interrupt_when_hung)  # fmt: skip
    assert counts.stopped_by == "Ctrl-C" and counts.answered == 50 and counts.deadline_misses == 1
    assert outcome.status == "ok" and outcome.message == "stopped at t = 0.051 s"
    assert len(outcome.columns["time_s"]) == 11


class PtyMaster:
    """The master end of a pty as the pyserial-like stream SerialLink reads (read, write,
    timeout, in_waiting)."""

    def __init__(self, fd: int):
        self.fd, self.timeout, self.in_waiting = fd, 0.0, 0

    def read(self, size: int) -> bytes:
        ready, _, _ = select.select([self.fd], [], [], self.timeout)
        return os.read(self.fd, 65536) if ready else b""

    def write(self, data: bytes) -> None:
        os.write(self.fd, data)

    def close(self) -> None:
        os.close(self.fd)


def test_the_same_frames_over_a_serial_line_give_the_same_run(dbc):
    """0.2 s of the default trot with the Python client on a pty (pyserial on its side, the
    bridge's "LS" framing): every column equals legsim's own PID run, as over ZeroMQ."""
    from legsim.app.bridge.links import HELLO, SerialLink
    from legsim.app.bridge.server import Bridge

    master, slave = os.openpty()
    tty.setraw(slave)
    link = SerialLink(None, stream=PtyMaster(master))
    try:
        _, cfg = load_config("default", [NO_DERIVATIVE_FILTER], 4, 0.2)
        session = Bridge(cfg, link, 10.0)
        controller = subprocess.Popen([*python_client(dbc)[:-1], "--serial", os.ttyname(slave)], stderr=subprocess.PIPE,
                                      text=True)  # fmt: skip
        assert link.wait_for(HELLO, 60.0)
        outcome, counts = session.run()
    finally:
        link.close(goodbye=True)
    controller.wait(timeout=30)
    os.close(slave)
    assert counts.answered == 200 and counts.deadline_misses == 0 and link.unpacker.dropped == 0
    own = run(cfg, np.random.default_rng(4)).columns
    assert [k for k in own if not np.array_equal(own[k], outcome.columns[k], equal_nan=True)] == []


def _c_client(tmp_path: Path) -> Path:
    """examples/bridge_pd_client.c built against pyzmq's libzmq (skip without gcc)."""
    if shutil.which("gcc") is None:
        pytest.skip("no gcc")
    libs = sorted((Path(zmq.__file__).parent.parent / "pyzmq.libs").glob("libzmq*"))
    link = [str(libs[0]), f"-Wl,-rpath,{libs[0].parent}"] if libs else ["-lzmq"]
    binary = tmp_path / "bridge_pd_client"
    built = subprocess.run(["gcc", "-O2", "-std=c11", "-Wall", "-Werror", "-o", str(binary),
                            str(ROOT / "examples" / "bridge_pd_client.c"), *link], capture_output=True, text=True)  # fmt: skip
    if built.returncode != 0 and not libs:
        pytest.skip(f"no libzmq to link: {built.stderr[-300:]}")
    assert built.returncode == 0, built.stderr
    return binary


def test_the_c_client_stands_the_robot(tmp_path, dbc):
    """1 s of the stand scenario under the C PD client: the trunk stays within 1 cm of its
    standing height (its own PID holds it within a few mm)."""
    outcome, counts, _ = bridge_inline("stand", 1.0, 5.0, [str(_c_client(tmp_path))])
    height = outcome.columns["base_height_m"]
    assert counts.answered == 1000 and counts.deadline_misses == 0
    assert np.max(np.abs(height - height[0])) < 0.01


def test_a_port_in_use_is_refused_in_one_line(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    port = free_port()
    context = zmq.Context()
    taken = context.socket(zmq.PAIR)
    taken.bind(f"tcp://127.0.0.1:{port}")
    try:
        code, out, err = legsim_inline(["bridge", "--endpoint", f"tcp://127.0.0.1:{port}"], capsys)
    finally:
        taken.close(0)
        context.term()
    assert code == 2 and out == "" and err.splitlines() == [
        f"legsim: error: --endpoint 'tcp://127.0.0.1:{port}': cannot bind (Address already in use); choose a free port"]
    assert list(tmp_path.iterdir()) == []
