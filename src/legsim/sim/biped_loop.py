"""The biped's loop: plant truth -> walker (100 Hz) -> joint controller (1 kHz) -> motors.

Sensing: the joint controller reads encoder angles (sensors.encoder: white noise from the run's
generator, then quantised to 2π/2^bits, when enabled); the walker sees the true COM, its velocity,
the torso yaw and the contact forces' COP (the realism layer's robot side, buses and estimators
are built for the quadruped's legs and are not used here). Every physics step the contact layer
and motors step; on control ticks the joint controller runs with the gravity feed-forward of the
stance feet's sole corners; on log ticks a row with the stability state (measured ZMP, its margin
inside the support polygon of the loaded feet) is recorded.
"""

import math
import time
from typing import Callable

import numpy as np
from numba import njit

from legsim.control.base import JointFeedback, JointReference
from legsim.control.feedforward import gravity_feedforward, gravity_feedforward_into
from legsim.core.biped_layout import POINTS_PER_FOOT
from legsim.core.config import Config
from legsim.core.constants import GRAVITY
from legsim.core.rotations import body_z_axis
from legsim.sim.biped_assemble import BipedRig, assemble_biped
from legsim.sim.biped_metrics import biped_summary
from legsim.sim.biped_record import write_row
from legsim.sim.compile_watch import watch_compiles
from legsim.sim.control_io import accumulate_torque, interpolate_reference
from legsim.sim.stepping import step_to_end
from legsim.task.balance import center_of_pressure

LOADED_FOOT_N = 1.0  # [N] a foot whose contact forces sum above this belongs to the support polygon
INSIDE_MARGIN_M = 0.002  # [m] the ZMP counts as inside when at least this far from the polygon's edge
NOISE_BLOCK = 1000  # control ticks of encoder noise drawn at once
COLUMNS = ("time_s", "torso_x", "torso_y", "torso_z", "com_x", "com_y", "com_z", "com_ref_x", "com_ref_y",
           "zmp_x", "zmp_y", "zmp_ref_x", "zmp_ref_y", "zmp_margin_m", "zmp_inside", "fz_left", "fz_right",
           "tracking_rms_rad", "tau_peak_nm", "roll_rad", "pitch_rad")


@njit(cache=True)
def joint_inputs(t_s, tick, plan_time_s, plan_q, plan_qd, q_true, noise, sigma, lsb, q_prev, inv_dt, feedforward,
                 bias, foot_jac_w, stance, weight, dofs, ref_q, ref_qd, fb_q, fb_qd, ff):
    """What the joint controller gets at the control tick t_s [s], in one compiled call:
    - ref_q, ref_qd (12,): the plan of plan_time_s interpolated, q_ref + q̇_ref·(t − t_plan), q̇_ref;
    - fb_q = round((q + σ·noise)/lsb)·lsb (lsb 0: the true q itself), fb_qd = (fb_q − q_prev)/dt,
      then q_prev = fb_q; noise[tick] (12,) standard normal draws [rad], [rad/s];
    - when ``feedforward``: the stance corners' gravity feed-forward (control.feedforward) with the
      weight m g [N] into ff (12,) [N·m]."""
    interpolate_reference(plan_q, plan_qd, t_s - plan_time_s, ref_q, ref_qd)
    for j in range(q_true.shape[0]):
        q = q_true[j]
        if lsb > 0.0:
            q = np.round((q + sigma * noise[tick, j]) / lsb) * lsb
        fb_q[j] = q
        fb_qd[j] = (q - q_prev[j]) * inv_dt
        q_prev[j] = q
    if feedforward:
        gravity_feedforward_into(bias, foot_jac_w, stance, weight, dofs, ff)


def run_biped(cfg: Config, rng: np.random.Generator, progress: Callable[[float], None] | None = None):
    """Simulate the biped scenario ``cfg``; returns a sim.loop.RunOutcome."""
    from legsim.sim.loop import RunOutcome

    loop = BipedLoop(assemble_biped(cfg), rng)
    wall = time.perf_counter()
    with watch_compiles() as compiling:
        status, message = loop.run(progress)
    wall_s = time.perf_counter() - wall
    rows = loop.rows[:loop.rows_done]
    columns = {name: rows[:, i].copy() for i, name in enumerate(COLUMNS)} if loop.rows_done else {}
    summary = biped_summary(cfg, columns, loop, status, wall_s, compiling.seconds)
    return RunOutcome(status, message, columns, summary)


class BipedLoop:
    def __init__(self, rig: BipedRig, rng: np.random.Generator):
        self.rig, cfg = rig, rig.cfg
        self.rng = rng
        enc = cfg.sensors.encoder
        self.encoder_noise = enc.noise_std_rad if enc.enabled else 0.0
        self.encoder_lsb = 2 * np.pi / 2**enc.resolution_bits if enc.enabled else 0.0
        self._noise, self._draw = np.zeros((NOISE_BLOCK, 12)), NOISE_BLOCK
        self.inv_control_dt = 1.0 / cfg.sim.control_dt
        s = cfg.sim
        self.dt = s.physics_dt
        self.control_every, self.planner_every = round(s.control_dt / s.physics_dt), round(s.planner_dt / s.physics_dt)
        self.log_every, self.n_steps = round(s.log_dt / s.physics_dt), round(s.duration_s / s.physics_dt)
        self.controller = rig.controller
        self.controller.reset()
        plant = rig.plant
        plant.set_state(rig.qpos0)
        self.truth = plant.state
        self.trunk = plant.model.body("trunk").id
        n = 12
        self.ref, self.fb = JointReference.zeros(n), JointFeedback.zeros(n)
        self.q_prev = rig.qpos0[plant.qpos_idx].copy()
        self.torque, self.ff, self.torque_prev = np.zeros(n), np.zeros(n), np.zeros(n)
        self.torque_totals = np.zeros(3)  # Σ|Δτ| [N·m], peak |τ| [N·m], samples at the limit
        self.saturation_level = rig.joint_model.torque_limit * (1.0 - 1e-9)
        self.mass, self.dofs = rig.desc.total_mass, plant.dof_idx
        self.plan = None
        self.com_prev: np.ndarray | None = None
        self.com_vel = np.zeros(3)
        self.rows = np.zeros(((self.n_steps - 1) // self.log_every + 1, len(COLUMNS)))  # log rows, COLUMNS order
        self.rows_done = 0
        self.fell_at_s: float | None = None
        self.err_sq, self.err_n = 0.0, 0
        self.cos_tilt = float(np.cos(np.deg2rad(cfg.fall.tilt_deg)))
        self.steps_done = 0
        self.stop_requested = False  # set from outside to end the run after this step
        self.stance_points = np.ones(len(plant.site_ids), dtype=bool)
        truth = self.truth
        self._row_args = (truth.base_pos_w, truth.base_rpy, plant.data.subtree_com[self.trunk], plant.point_w,
                          plant.contact_force_w, truth.foot_pos_w, POINTS_PER_FOOT, LOADED_FOOT_N, INSIDE_MARGIN_M)
        self.push_at_step = self._push_schedule()
        self._push_steps = sorted(self.push_at_step) + [self.n_steps]  # steps at which the trunk force changes
        self._next_push = 0
        self.feedforward_on, self.fall_enabled = cfg.control.feedforward != "none", cfg.fall.enabled
        self._preload_motors()

    def _preload_motors(self) -> None:
        """Start with the winding currents that hold the standing pose (gravity feed-forward /
        (Kt N)): with L/R = 3 ms a robot started at zero current sags and bounces first."""
        plant = self.rig.plant
        plant.begin_step()
        torque = gravity_feedforward(self.truth.bias, self.truth.foot_jac_w, self.stance_points,
                                     self.rig.desc.total_mass, plant.dof_idx)
        motor = plant.motors.params
        plant.motors.current[:] = torque / (motor.kt * motor.gear_ratio)
        plant.motors.lagged_current[:] = plant.motors.current

    def _push_schedule(self) -> dict[int, np.ndarray]:
        """Pushes from the fault schedule (kind = "push"), step index -> trunk force (3,) [N] from
        that step on: force_N along direction_deg at the step within dt/2 of at_s, zeros at the one
        within dt/2 of at_s + duration_s (in fault order, a later fault's force winning)."""
        pushes = [f for f in self.rig.cfg.scheduled_faults() if f.kind == "push"]
        near = {round(s / self.dt) + d for f in pushes for s in (f.at_s, f.at_s + f.duration_s) for d in (-1, 0, 1)}
        schedule: dict[int, np.ndarray] = {}
        for k in sorted(k for k in near if 0 <= k < self.n_steps):
            t = k * self.dt
            for f in pushes:
                if abs(t - f.at_s) < 0.5 * self.dt:
                    angle = np.deg2rad(f.direction_deg)
                    schedule[k] = f.force_N * np.array([np.cos(angle), np.sin(angle), 0.0])
                elif abs(t - (f.at_s + f.duration_s)) < 0.5 * self.dt:
                    schedule[k] = np.zeros(3)
        return schedule

    def run(self, progress) -> tuple[str, str | None]:
        """Step to the end, a fall, a stop request or a divergence; returns (status, message)."""
        return step_to_end(self, progress)

    def _step(self, k: int) -> bool:
        plant, t = self.rig.plant, k * self.dt
        plant.begin_step()
        if k == self._push_steps[self._next_push]:
            plant.set_trunk_force(self.push_at_step[k])
            self._next_push += 1
        if k % self.control_every == 0:
            if k % self.planner_every == 0:
                self._replan(t)
            self._control(t)
        plant.finish_step(self.torque)
        self.steps_done = k + 1
        if k % self.log_every == 0:
            self._record(t)
        return k % self.planner_every == 0 and self.fall_enabled and self._fallen(t)

    def _replan(self, t: float) -> None:
        d, dt = self.rig.plant.data, self.rig.cfg.sim.planner_dt
        com = d.subtree_com[self.trunk].copy()
        if self.com_prev is not None:
            self.com_vel = (com - self.com_prev) / dt
        self.com_prev = com
        zmp_meas, _ = center_of_pressure(self.rig.plant.point_w, self.rig.plant.contact_force_w)
        plan = self.plan = self.rig.walker.update(t, com[:2], self.com_vel[:2], zmp_meas, float(self.truth.base_rpy[2]))
        self.stance_points = np.repeat(plan.stance, POINTS_PER_FOOT)
        truth, ref, fb = self.truth, self.ref, self.fb
        self._inputs = (plan.time_s, plan.q_ref, plan.qd_ref, truth.q, self._noise, self.encoder_noise,
                        self.encoder_lsb, self.q_prev, self.inv_control_dt, self.feedforward_on, truth.bias,
                        truth.foot_jac_w, self.stance_points, self.mass * GRAVITY, self.dofs, ref.q, ref.qd, fb.q,
                        fb.qd, self.ff)  # joint_inputs' arguments until the next plan

    def _control(self, t: float) -> None:
        if self._draw == NOISE_BLOCK:  # encoder noise drawn a block of ticks at a time
            self._noise[:] = self.rng.standard_normal(self._noise.shape)
            self._draw = 0
        joint_inputs(t, self._draw, *self._inputs)
        self._draw += 1
        controller = self.controller
        self.torque = controller.step(self.ref, self.fb, self.ff)
        self.err_sq += controller.error_sq
        self.err_n += 12
        accumulate_torque(self.torque, self.torque_prev, self.saturation_level, self.torque_totals)

    def _fallen(self, t: float) -> bool:
        truth, terrain = self.truth, self.rig.plant.terrain
        height = float(terrain.signed_distance(truth.base_pos_w))
        if float(body_z_axis(truth.base_quat) @ terrain.normal_w) < self.cos_tilt or height < self.rig.cfg.fall.min_height:
            self.fell_at_s = t
            return True
        return False

    def _record(self, t: float) -> None:
        plan = self.plan
        rms = math.sqrt(self.err_sq / self.err_n) if self.err_n else 0.0
        write_row(self.rows[self.rows_done], t, plan.com_ref, plan.zmp_ref, rms, self.torque_totals[1], *self._row_args)
        self.rows_done += 1
