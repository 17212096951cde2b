"""The lock-step bridge: the one loop (sim/loop.py) with its joint controller replaced by an
outside controller over ZeroMQ or a serial line (sim/external.py's ExternalTorques, its
``on_tick``).

At every control tick (while the safety stop has not tripped) legsim sends the tick's frames
(frames.py: what the robot side sees after the buses, the planner's references and the model
feed-forward) as one message, and waits up to ``timeout_s`` for the
answer (CommandTick + Command_<leg>). Simulated time stands still meanwhile: the exchange costs
no simulated time (lock-step). An answer that does not come in time, or cannot be decoded, is a
deadline miss: the tick's command frame is lost on the command bus (buses.command: its policy
holds the last command or outputs zeros, and the loss is counted in summary.json's
bus_messages; with an ideal command bus the last command is held), as in a can_loss fault.
Answers to older ticks are dropped (counted as stale).

Protocol (links.py: a ZeroMQ PAIR socket, or a serial line): the client connects and sends
``HELLO``; legsim sends ticks until the run ends, then ``END``. A client that disconnects, or
Ctrl-C, stops the run after that tick; its data are kept and written like any run's.
"""

import ipaddress
import time
import traceback
from dataclasses import dataclass
from urllib.parse import urlsplit

import numpy as np

from legsim.app.bridge.frames import FrameCodec
from legsim.app.bridge.links import Link
from legsim.core.config import Config
from legsim.core.errors import LegsimInputError
from legsim.sim.external import external_torques
from legsim.sim.loop import Loop, RunOutcome
from legsim.sim.rig import assemble


def check_endpoint(endpoint: str, allow_remote: bool) -> str:
    """``tcp://HOST:PORT`` with a loopback HOST (127.0.0.0/8, ::1, localhost) unless allow_remote;
    a LegsimInputError naming what is wrong otherwise. Returns the endpoint."""
    parts = urlsplit(endpoint)
    try:
        port = parts.port
    except ValueError:
        port = None
    if parts.scheme != "tcp" or not parts.hostname or port is None or parts.path not in ("", "/"):
        raise LegsimInputError(f"--endpoint {endpoint!r}: expected tcp://HOST:PORT, e.g. tcp://127.0.0.1:5555")
    host = parts.hostname
    try:
        loopback = host == "localhost" or ipaddress.ip_address(host).is_loopback
    except ValueError:
        raise LegsimInputError(f"--endpoint {endpoint!r}: HOST must be an IP address or localhost") from None
    if not loopback and not allow_remote:
        raise LegsimInputError(f"--endpoint {endpoint!r}: {host} is not a loopback address; the bridge binds to "
                               "127.0.0.1 unless --allow-remote is given")  # fmt: skip
    return endpoint


@dataclass
class BridgeCounts:
    """What the exchange did: ticks sent, answers taken, deadline misses (no good answer in time),
    stale answers (to an older tick) and bad ones (undecodable, non-finite) dropped, the time of
    the first miss [s], why it stopped early (None: it did not)."""

    ticks: int = 0
    answered: int = 0
    deadline_misses: int = 0
    stale_answers: int = 0
    bad_answers: int = 0
    stopped_by: str | None = None
    first_miss_s: float | None = None

    def summary(self) -> dict:
        return {"ticks": self.ticks, "answered": self.answered, "deadline_misses": self.deadline_misses,
                "stale_answers": self.stale_answers, "bad_answers": self.bad_answers,
                "first_miss_s": self.first_miss_s, "stopped_by": self.stopped_by}  # fmt: skip


class Bridge:
    """One bridged run of ``cfg``: ``run()`` -> (RunOutcome, BridgeCounts)."""

    def __init__(self, cfg: Config, link: Link, timeout_s: float):
        self.cfg, self.link, self.timeout_s = cfg, link, timeout_s
        rig = assemble(cfg)
        self.codec = FrameCodec(rig.robot.layout)
        self.torques = external_torques(rig)
        self.torques.on_tick = self._on_tick
        self.loop = Loop(rig, np.random.default_rng(cfg.sim.seed))
        self.counts = BridgeCounts()
        self.command_bus = None if self.loop.robot.ideal_command_bus else self.loop.robot.command_bus
        self._loss_before_miss: float | None = None  # the command bus's loss while the client is late
        self._imu = np.zeros(6)

    def run(self) -> tuple[RunOutcome, BridgeCounts]:
        wall_start = time.perf_counter()
        trace = None
        try:
            status, message = self.loop.run(None)
        except Exception as err:  # a bug: keep what was recorded, like loop.run's callers
            status, message, trace = "error", " ".join(f"{type(err).__name__}: {err}".split()), traceback.format_exc()
        outcome = self.loop.outcome(status, message, time.perf_counter() - wall_start, 0.0, trace)
        outcome.summary["bridge"] = self.counts.summary()
        return outcome, self.counts

    def _on_tick(self, ref, fb, tau_ff) -> None:
        """One exchange: the tick's frames out, the command in (or a deadline miss)."""
        loop, counts = self.loop, self.counts
        t = loop.steps_done * loop.dt
        delivered = loop.robot.delivered
        self._imu[:3], self._imu[3:] = delivered.gyro_b, delivered.accel_b
        tick = counts.ticks
        frames = self.codec.sensor_frames(tick, {"q": fb.q, "q_ref": ref.q, "qd_ref": ref.qd, "tau_ff": tau_ff}, self._imu)
        counts.ticks += 1
        self.link.send(frames)
        deadline, tau, parts = time.monotonic() + self.timeout_s, None, []
        while tau is None and parts is not None:
            parts = self.link.receive(deadline)
            tau = None if parts is None else self._answer(tick, parts)
        if tau is None:
            self._miss(t)
        else:
            counts.answered += 1
            self.torques.command[:] = tau
            if self._loss_before_miss is not None:
                self._end_losing()
        if self.link.disconnected or self.link.interrupted:
            counts.stopped_by = "Ctrl-C" if self.link.interrupted else "client disconnected"
            loop.stop(t, by=f"bridge ({counts.stopped_by})")

    def _answer(self, tick: int, parts: list[bytes]) -> np.ndarray | None:
        """τ (n,) [N·m] of the answer ``parts`` when it answers ``tick``; else None, counting it
        as stale (an older tick's) or bad (undecodable, non-finite)."""
        try:
            answered, tau = self.codec.command(self.codec.decode(parts))
        except ValueError:
            self.counts.bad_answers += 1
            return None
        if answered != tick % 2**32:
            self.counts.stale_answers += 1
            return None
        if not np.all(np.isfinite(tau)):
            self.counts.bad_answers += 1
            return None
        return tau

    def _miss(self, t: float) -> None:
        counts = self.counts
        counts.deadline_misses += 1
        if counts.first_miss_s is None:
            counts.first_miss_s = t
            self.loop.events.append({"time_s": t, "event": "bridge: deadline missed (the command frame is lost)",
                                     "target": "robot"})  # fmt: skip
        if self.command_bus is not None and self._loss_before_miss is None:
            self._loss_before_miss = self.command_bus.loss_prob
            self.command_bus.set_loss(1.0)

    def _end_losing(self) -> None:
        """An answer in time again: the command bus's loss back to what it was before the miss
        (a can_loss fault's, say), unless something else (a fault starting or ending) set another
        value since."""
        if self.command_bus.loss_prob == 1.0:
            self.command_bus.set_loss(self._loss_before_miss)
        self._loss_before_miss = None
