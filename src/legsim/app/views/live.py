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

from legsim.app.views.replay import terrain_grid
from legsim.app.views.meshes import geom_mesh
from legsim.control.pid import JointPid
from legsim.core.config import Config
from legsim.core.layout import JOINT_KINDS, JOINT_NAMES
from legsim.physics.render.poses import PoseProbe
from legsim.task.quadruped.posture import PosturePlanner

DRAW_EVERY_S = 1.0 / 30.0  # [s] wall time between scene updates
PACE_EVERY_TICKS = 10  # control ticks between real-time pacing checks
STAND_RAMP_S = 0.5  # [s] from the trot's feet to the standing footholds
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
        self.push_until_s: float | None = None
        self.ticks = 0
        self.wall_start: float | None = None
        self.last_draw = 0.0

    def __call__(self, loop, t: float) -> None:
        while not self.changes.empty():
            self._apply(loop, t, self.changes.get_nowait())
        if self.push_until_s is not None and t >= self.push_until_s:
            loop.rig.plant.set_trunk_force(np.zeros(3))
            self.push_until_s = None
            self._log(loop, t, "push ends", "trunk")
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
        v = change.values
        if change.kind == "gain":
            pid = _find_pid(loop.controller)
            if pid is None:
                self._log(loop, t, f"gain change ignored: control.joint = {self.cfg.control.joint} (live gains: pid)", "-")
                return
            joints = np.array([name.endswith("_" + v["joint_kind"]) for name in JOINT_NAMES])
            pid.set_gains(joints, kp=v.get("kp"), kd=v.get("kd"))
            text = ", ".join(f"{k} = {v[k]:g}" for k in ("kp", "kd") if v.get(k) is not None)
            self._log(loop, t, f"gain {text}", f"{v['joint_kind']} joints")
        elif change.kind == "gait":
            _switch_gait(loop, t, v["gait"])
            self._log(loop, t, f"gait {v['gait']}", "robot")
        elif change.kind == "command":
            cfg = loop.rig.cfg
            loop.rig.cfg = cfg.model_copy(update={"command": cfg.command.model_copy(update=v)})
            self._log(loop, t, "command " + ", ".join(f"{k} = {x:g}" for k, x in v.items()), "robot")
        elif change.kind == "stop":
            loop.stop_requested = True
            self._log(loop, t, "stop", "run")
        elif change.kind == "push":
            angle = np.deg2rad(v["direction_deg"])
            loop.rig.plant.set_trunk_force(v["force_N"] * np.array([np.cos(angle), np.sin(angle), 0.0]))
            self.push_until_s = t + v["duration_s"]
            self._log(loop, t, f"push {v['force_N']:g} N towards {v['direction_deg']:g} deg for {v['duration_s']:g} s",
                      "trunk")  # fmt: skip

    def _log(self, loop, t: float, event: str, target: str) -> None:
        loop.events.append({"time_s": t, "event": f"live: {event}", "target": target})
        self.echo(f"live: t = {t:.3f} s: {event} ({target})", flush=True)


def _find_pid(controller) -> JointPid | None:
    """The PID inside the controller chain (safety monitor → inner ...), or None."""
    while controller is not None and not isinstance(controller, JointPid):
        controller = getattr(controller, "inner", None)
    return controller


def _switch_gait(loop, t: float, gait: str) -> None:
    """'stand': while trotting, ramp from the trot's feet to the standing footholds, then stay;
    'trot': walk again (not before the start-up calibration ends) from the standing footholds (the
    trot planner restarts; the command ramps up again). Choosing the current gait changes nothing."""
    cfg, trotting = loop.rig.cfg, t >= loop.walk_from_s
    if gait == "stand":
        if trotting:
            loop.posture = PosturePlanner(loop.feet_h, loop.rig.robot.description.legs, cfg.sim.planner_dt, loop.rig.planner.damped_ik)
            loop.posture.lower_to(cfg.gait.body_height, t, STAND_RAMP_S, loop.plan.foot_h)
        loop.walk_from_s = np.inf
    elif not trotting:
        loop.walk_from_s, loop.trot_t0 = max(t, loop.robot.calibration_s), None


def add_controls(server, session: LiveSession, cfg: Config) -> None:
    """The page's panels: gains per joint kind, gait, velocity command, push."""
    put = session.changes.put
    pid = cfg.control.pid
    with server.gui.add_folder("Joint PID gains"):
        for i, kind in enumerate(JOINT_KINDS):
            for gain, values, top in (("kp", pid.kp, 400.0), ("kd", pid.kd, 20.0)):
                initial = float(np.broadcast_to(values, (3,))[i])
                handle = server.gui.add_number(f"{gain} {kind}", initial_value=initial, min=0.0, max=top, step=0.1)
                handle.on_update(lambda event, g=gain, k=kind: put(Change("gain", {"joint_kind": k, g: event.target.value})))
    with server.gui.add_folder("Gait"):
        gait = server.gui.add_dropdown("gait", options=("trot", "stand"), initial_value=cfg.gait.kind)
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
