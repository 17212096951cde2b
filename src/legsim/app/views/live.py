"""``legsim live``: the simulation paced to real time (or a fraction of it) with a viser page on
127.0.0.1 showing the robot in 3D and controls that act on the running simulation: joint PID
gains, gait (trot / stand), velocity command and a push.

The page's callbacks run on viser's thread and only queue changes; the loop applies them at its
next control tick (``on_control_tick``), logs each as a run event and prints it as one line
``live: t = <s> s: <change>`` on stdout. At the end of ``--duration``, on the page's stop button or
on Ctrl-C the run folder is written as by ``legsim run``."""

import queue
import time
from dataclasses import dataclass

import numpy as np

from legsim.app.views.meshes import geom_mesh
from legsim.app.views.replay import terrain_grid
from legsim.core.config import Config
from legsim.core.errors import LegsimInputError
from legsim.core.gaits import GAIT_KINDS
from legsim.core.layout import layout_of
from legsim.physics.render.poses import PoseProbe

DRAW_EVERY_S = 1.0 / 30.0  # [s] wall time between scene updates
PACE_EVERY_TICKS = 10  # control ticks between real-time pacing checks
GROUND_HALF_M = 6.0  # [m] ground mesh: ± this around the start


@dataclass(frozen=True)
class Change:
    """One change from the page: kind 'gain' | 'gait' | 'command' | 'push' | 'stop' and its values."""

    kind: str
    values: dict


class LiveSession:
    """The control-tick hook of a live run: applies queued changes, paces the run, draws it."""

    def __init__(self, server, cfg: Config, probe: PoseProbe, rate: float, echo=print):
        self.server, self.cfg, self.probe, self.rate, self.echo = server, cfg, probe, rate, echo
        self.changes: queue.Queue[Change] = queue.Queue()
        self.meshes = [
            server.scene.add_mesh_simple(f"/robot/{s.name}", *geom_mesh(s.kind, s.size), color=tuple(int(255 * c) for c in s.rgba[:3]),
                                         flat_shading=True, cast_shadow=False, receive_shadow=False)
            for s in probe.shapes
        ]  # fmt: skip
        self.ticks, self.events_seen = 0, 0
        self.wall_start: float | None = None
        self.last_draw = 0.0

    def __call__(self, loop, t: float) -> None:
        while not self.changes.empty():
            self._apply(loop, t, self.changes.get_nowait())
        self._echo_new_events(loop)
        self.ticks += 1
        if self.ticks % PACE_EVERY_TICKS:
            return
        now = time.perf_counter()
        if self.wall_start is None:
            self.wall_start = now - t / self.rate
        ahead = self.wall_start + t / self.rate - now
        if ahead > 0:
            time.sleep(ahead)
        if now - self.last_draw >= DRAW_EVERY_S:
            self.last_draw = now
            self.draw(loop.truth)

    def draw(self, truth) -> None:
        """Move the meshes to the true pose of the robot."""
        self.probe.at(np.concatenate([truth.base_pos_w, truth.base_quat, truth.q]))
        with self.server.atomic():
            for mesh, position, wxyz in zip(self.meshes, self.probe.geom_pos_w, self.probe.geom_quat_w):
                mesh.position, mesh.wxyz = position, wxyz

    def _apply(self, loop, t: float, change: Change) -> None:
        """One change through the loop's public methods; one it refuses (a gain without a PID, a
        gait the robot does not have) is printed and logged as ignored."""
        v = change.values
        try:
            if change.kind == "gain":
                loop.set_gains(t, v["joint_kind"], kp=v.get("kp"), kd=v.get("kd"), by="live")
            elif change.kind == "gait":
                loop.set_gait(t, v["gait"], by="live")
            elif change.kind == "command":
                loop.set_command(t, **v, by="live")
            elif change.kind == "stop":
                loop.stop(t, by="live")
            else:
                loop.push(t, v["force_N"], v["direction_deg"], v["duration_s"], by="live")
        except LegsimInputError as err:
            loop.events.append({"time_s": t, "event": f"live: {change.kind} change ignored: {err}", "target": "-"})

    def _echo_new_events(self, loop) -> None:
        """Print the run's new events that came from this page (a push's end included)."""
        for event in loop.events[self.events_seen:]:
            if event["event"].startswith("live: "):
                self.echo(f"live: t = {event['time_s']:.3f} s: {event['event'][6:]} ({event['target']})", flush=True)
        self.events_seen = len(loop.events)


def add_controls(server, session: LiveSession, cfg: Config) -> None:
    """The page's panels: gains per joint kind, gait, velocity command, push."""
    put = session.changes.put
    pid, layout = cfg.control.pid, layout_of(cfg.robot.source)
    with server.gui.add_folder("Joint PID gains"):
        for i, kind in enumerate(layout.joint_kinds):
            for gain, values, top in (("kp", pid.kp, 400.0), ("kd", pid.kd, 20.0)):
                initial = float(layout.per_kind(values)[i])
                handle = server.gui.add_number(f"{gain} {kind}", initial_value=initial, min=0.0, max=top, step=0.1)
                handle.on_update(lambda event, g=gain, k=kind: put(Change("gain", {"joint_kind": k, g: event.target.value})))
    with server.gui.add_folder("Gait"):
        kinds = GAIT_KINDS if layout.name == "quadruped" else ("trot", "stand")  # the quadruped's: core/gaits.py
        gait = server.gui.add_dropdown("gait", options=kinds, initial_value=cfg.gait.kind)
        gait.on_update(lambda event: put(Change("gait", {"gait": event.target.value})))
    with server.gui.add_folder("Velocity command"):
        for key, low, high in (("vx", -1.0, 1.0), ("vy", -0.5, 0.5), ("yaw_rate", -1.0, 1.0)):
            slider = server.gui.add_slider(key, min=low, max=high, step=0.05, initial_value=getattr(cfg.command, key))
            slider.on_update(lambda event, k=key: put(Change("command", {k: float(event.target.value)})))
    with server.gui.add_folder("Push"):
        force = server.gui.add_number("force [N]", initial_value=60.0, min=0.0, max=1000.0, step=1.0)
        direction = server.gui.add_number("direction [deg]", initial_value=90.0, min=-180.0, max=180.0, step=5.0)
        duration = server.gui.add_number("duration [s]", initial_value=0.1, min=0.01, max=2.0, step=0.01)
        button = server.gui.add_button("push")
        button.on_click(lambda _: put(Change("push", {"force_N": float(force.value), "direction_deg": float(direction.value),
                                                      "duration_s": float(duration.value)})))  # fmt: skip
    stop = server.gui.add_button("stop and save the run")
    stop.on_click(lambda _: put(Change("stop", {})))


def set_camera(server, cfg: Config) -> None:
    """New clients look at the standing robot from the front left."""
    height = cfg.gait.body_height
    server.initial_camera.position = (1.2, 1.4, height + 0.6)
    server.initial_camera.look_at = (0.0, 0.0, height)


def add_ground(server, terrain) -> None:
    """The terrain as a mesh over ±GROUND_HALF_M around the start (app/views/replay.py's samples)."""
    x, y, z = terrain_grid(terrain, np.full(2, -GROUND_HALF_M), np.full(2, GROUND_HALF_M))
    xy = np.stack(np.meshgrid(x, y), axis=-1).reshape(-1, 2)
    vertices = np.column_stack([xy, z.reshape(-1)])
    nx, ny = len(x), len(y)
    cells = (np.arange(ny - 1)[:, None] * nx + np.arange(nx - 1)[None, :]).reshape(-1)
    faces = np.concatenate([np.column_stack([cells, cells + 1, cells + nx + 1]),
                            np.column_stack([cells, cells + nx + 1, cells + nx])])  # fmt: skip
    server.scene.add_mesh_simple("/ground", vertices, faces, color=(150, 150, 140), side="double", cast_shadow=False,
                                 receive_shadow=False)  # fmt: skip
