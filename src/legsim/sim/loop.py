"""The one loop: it owns the order of operations and the rates.

Every physics step (``sim.physics_dt``, default 1 ms):

1. plant.begin_step()            MuJoCo kinematics, M(q), bias, contact geometry, sensed state
2. on planner ticks (100 Hz)     planner.update(velocity, yaw rate, command) -> joint references
3. on control ticks (1 kHz)      references interpolated to now; feed-forward + joint PID -> τ_cmd
4. plant.finish_step(τ_cmd)      drivers/motors, implicit contact solve, MuJoCo integration
5. on log ticks a row of the time series; on planner ticks the fall check

Logic uses simulation time only; the wall clock is read for the real-time factor and nothing else.
"""

import time
import traceback
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from legsim.control.feedforward import gravity_feedforward
from legsim.core.config import Config
from legsim.core.errors import SimulationDiverged
from legsim.core.rotations import body_z_axis, rot_z, world_yaw_rate
from legsim.core.state import RobotState
from legsim.sim.assemble import Rig, assemble, standing_pose
from legsim.sim.metrics import Accumulators, summarize
from legsim.sim.recorder import Recorder
from legsim.task.planner import Plan

ProgressCallback = Callable[[float], None]
PROGRESS_EVERY_S = 0.1  # [s] of simulated time between progress callbacks


@dataclass
class RunOutcome:
    """status: 'ok' | 'fell' | 'diverged' | 'error'; message: why it stopped early (None if it
    did not); columns: recorded time series up to the stop; summary: summary.json content;
    traceback: the Python traceback when status is 'error' (an unexpected exception)."""

    status: str
    message: str | None
    columns: dict[str, np.ndarray]
    summary: dict = field(default_factory=dict)
    traceback: str | None = None


def run(cfg: Config, rng: np.random.Generator, progress: ProgressCallback | None = None) -> RunOutcome:
    """Simulate ``cfg`` from the standing pose. ``rng`` is the run's only source of randomness."""
    loop = Loop(assemble(cfg), rng)
    wall_start = time.perf_counter()
    trace = None
    try:
        status, message = loop.run(progress)
    except Exception as err:  # a bug, not bad input: keep what was recorded and say what happened
        status, message, trace = "error", " ".join(f"{type(err).__name__}: {err}".split()), traceback.format_exc()
    wall_s = time.perf_counter() - wall_start
    loop.collect_totals(loop.steps_done)
    columns = loop.recorder.columns()
    summary = summarize(
        columns,
        loop.acc,
        total_mass=loop.rig.desc.total_mass,
        status=status,
        fell_at_s=loop.fell_at_s,
        seed=cfg.sim.seed,
        wall_s=wall_s,
    )
    if status in ("diverged", "error"):
        summary["error"] = message
    return RunOutcome(status, message, columns, summary, trace)


class Loop:
    """Per-run state of the loop: current plan and command, accumulators, recorder."""

    def __init__(self, rig: Rig, rng: np.random.Generator):
        self.rig, self.rng = rig, rng
        cfg: Config = rig.cfg
        s = cfg.sim
        self.dt = s.physics_dt
        self.control_every = round(s.control_dt / s.physics_dt)
        self.planner_every = round(s.planner_dt / s.physics_dt)
        self.log_every = round(s.log_dt / s.physics_dt)
        self.n_steps = round(s.duration_s / s.physics_dt)
        self.recorder = Recorder(self.n_steps // self.log_every + 2)  # + the final row
        self.acc = Accumulators()
        self.fell_at_s: float | None = None
        self.steps_done = 0
        self.min_cos_tilt = float(np.cos(np.deg2rad(cfg.fall.tilt_deg)))
        self.fall_check = cfg.fall.enabled
        self.needs_mass_matrix = rig.pid.uses_mass_matrix
        self.gravity_feedforward = cfg.control.feedforward == "gravity"
        self.mass, self.dofs = rig.desc.total_mass, rig.plant.dof_idx
        self.no_feedforward = np.zeros(len(rig.plant.dof_idx))
        self.torque_cmd = np.zeros(len(rig.plant.dof_idx))
        self.q_ref = np.zeros_like(self.torque_cmd)
        self.command = np.zeros(3)
        self.plan: Plan | None = None
        self.state: RobotState | None = None
        qpos, feet_h = standing_pose(rig)
        rig.plant.set_state(qpos)
        rig.planner.reset(feet_h)
        rig.pid.reset()

    def run(self, progress: ProgressCallback | None) -> tuple[str, str | None]:
        """Step to the end, a fall or a divergence; returns (status, message)."""
        progress_every = max(1, round(PROGRESS_EVERY_S / self.dt))
        try:
            for k in range(self.n_steps):
                if self._step(k):
                    return "fell", f"fell at t = {self.fell_at_s:.3f} s"
                if progress is not None and (k + 1) % progress_every == 0:
                    progress((k + 1) * self.dt)
        except SimulationDiverged as err:
            return "diverged", str(err)
        self._record_final()
        return "ok", None

    def _step(self, k: int) -> bool:
        """One physics step; True if the robot fell."""
        plant, t = self.rig.plant, k * self.dt
        plant.begin_step()
        observe = k % self.control_every == 0 or k % self.log_every == 0
        if observe:
            self.state = plant.observe(self.needs_mass_matrix)
        if k % self.control_every == 0:
            self._control(k, t)
        plant.finish_step(self.torque_cmd)
        self.steps_done = k + 1
        if k % self.log_every == 0:
            self._record(t)
        return self.fall_check and k % self.planner_every == 0 and self._fallen(t)

    def _control(self, k: int, t: float) -> None:
        state, pid = self.state, self.rig.pid
        if k % self.planner_every == 0:
            v_heading = rot_z(state.base_rpy[2]).T @ state.base_linvel_w
            self.command = self._command(t)
            self.acc.commanded_speed_sum += float(np.hypot(self.command[0], self.command[1]))
            self.acc.command_samples += 1
            yaw_rate = world_yaw_rate(state.base_quat, state.base_angvel_b)
            self.plan = self.rig.planner.update(t, v_heading, yaw_rate, self.command)
        plan = self.plan
        self.q_ref = plan.q_ref + plan.qd_ref * (t - plan.time_s)
        feedforward = self.no_feedforward
        if self.gravity_feedforward:
            feedforward = gravity_feedforward(state.bias, state.foot_jac_w, plan.stance, self.mass, self.dofs)
        self.torque_cmd = pid.step(self.q_ref, plan.qd_ref, state.q, feedforward)
        self.acc.tracking_sq_sum += pid.error_sq
        self.acc.tracking_samples += len(state.q)

    def _command(self, t: float) -> np.ndarray:
        """(3,) vx, vy [m/s], yaw rate [rad/s], ramped up over command.ramp_s."""
        c = self.rig.cfg.command
        scale = min(1.0, t / c.ramp_s) if c.ramp_s > 0 else 1.0
        return scale * np.array([c.vx, c.vy, c.yaw_rate])

    def collect_totals(self, steps_done: int) -> None:
        """Copy the plant's running totals into the accumulators."""
        plant, acc = self.rig.plant, self.acc
        acc.energy_J = plant.energy_J
        acc.saturated_samples = plant.saturated_samples
        acc.voltage_samples = steps_done * len(plant.dof_idx)
        acc.foot_slip_m = plant.slip_m

    def _fallen(self, t: float) -> bool:
        """Fell: the trunk's z axis tilted more than fall.tilt_deg from the ground normal, or its
        centre lower than fall.min_height above the ground."""
        terrain = self.rig.plant.terrain
        height = float(terrain.signed_distance(self.state.base_pos_w))
        cos_tilt = float(body_z_axis(self.state.base_quat) @ terrain.normal_w)
        if cos_tilt < self.min_cos_tilt or height < self.rig.cfg.fall.min_height:
            self.fell_at_s = t
            return True
        return False

    def _record(self, t: float) -> None:
        plant, pos = self.rig.plant, self.state.base_pos_w
        height = pos[2] - plant.terrain.height_at(pos[0], pos[1])
        self.recorder.record(
            t, self.state, height, self.q_ref, self.torque_cmd, self.command, plant.last_motor, plant.contact_force_w,
            plant.normal_w, plant.contact.mode, self.plan.stance,
        )

    def _record_final(self) -> None:
        """A last row at the end time (mj_step1 only computes derived quantities: no step)."""
        plant = self.rig.plant
        plant.begin_step()
        self.state = plant.observe(self.needs_mass_matrix)
        self._record(self.n_steps * self.dt)
