"""The one loop: it owns the order of operations and the rates.

Every physics step (``sim.physics_dt``, default 1 ms):

1. plant.begin_step()            MuJoCo kinematics, M(q), bias, contact geometry: the truth
2. robot.sense()                 sensors sample the truth, buses carry the readings, calibration
                                 and the estimator (200 Hz) update: the robot-side ``view``
3. on control ticks (1 kHz)      scheduled faults start or end; on planner ticks (100 Hz) the
                                 cond(M) monitor checks each leg's mass-matrix block (and
                                 switches the trot planner's IK of a leg above its threshold),
                                 then the planner (posture while calibrating, standing or lying
                                 down; else the trot) turns the view into joint references; the
                                 references are interpolated to now, the velocity estimate and
                                 the feed-forward formed, the joint controller -> τ_cmd
4. plant.finish_step(τ)          τ_cmd over the CAN bus, failed motors masked; drivers/motors,
                                 implicit contact solve, MuJoCo integration
5. on log ticks a row of the time series; on planner ticks the fall check (on the truth)

Logic uses simulation time only; the wall clock is read for the real-time factor (numba's compile
time left out: sim/compile_watch.py) and nothing else.
"""

import time
import traceback
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from legsim.control.backlash import backlash_offset
from legsim.control.base import JointFeedback, JointReference
from legsim.control.feedforward import gravity_feedforward
from legsim.control.supervisor import HybridController, SafetyMonitor
from legsim.core.config import Config
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.core.rotations import body_z_axis, rot_z, world_yaw_rate
from legsim.core.state import RobotState
from legsim.physics.model.cache import ModelCache
from legsim.realism.faults import FaultSchedule
from legsim.sim.rig import Rig, assemble, standing_pose
from legsim.sim.control_io import (
    accumulate_torque,
    interpolate_reference,
    measure_joints,
)
from legsim.sim.compile_watch import watch_compiles
from legsim.sim.controllers import bus_delay_steps, find_wrapped, make_velocity_observer, safety_events
from legsim.sim.fault_effects import apply_fault
from legsim.sim.metrics import Accumulators, summarize
from legsim.sim.recorder import Recorder
from legsim.sim.robot_side import RobotSide
from legsim.sim.robots.registry import own_loop
from legsim.sim.stepping import step_to_end
from legsim.task.quadruped.cond_monitor import CondMonitor
from legsim.task.quadruped.damped_ik import DampedLegIk
from legsim.task.quadruped.kinematics import leg_fk, leg_jacobian
from legsim.task.quadruped.planner import Plan
from legsim.task.quadruped.posture import ALL_STANCE, PosturePlanner

ProgressCallback = Callable[[float], None]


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


def run(
    cfg: Config, rng: np.random.Generator, progress: ProgressCallback | None = None,
    on_control_tick: Callable[["Loop", float], None] | None = None, models: ModelCache | None = None,
) -> RunOutcome:
    """Simulate ``cfg`` from the standing pose. ``rng`` is the run's only source of randomness;
    ``on_control_tick(loop, t)``, if given, is called before each control tick (live changes,
    the quadruped's loop only); ``models``: compiled models to reuse (a campaign worker's
    cache), else the model is built."""
    robot_loop = own_loop(cfg)  # e.g. the biped's (sim/biped_loop.py)
    if robot_loop is not None:
        return robot_loop(cfg, rng, progress)
    loop = Loop(assemble(cfg, models), rng)
    loop.on_control_tick = on_control_tick
    wall_start = time.perf_counter()
    trace = None
    with watch_compiles() as compiling:  # kernels not in numba's cache compile at their first call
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
        compile_s=compiling.seconds,
    )
    if status in ("diverged", "error"):
        summary["error"] = message
    summary["controller"] = cfg.control.joint
    summary["estimator"] = cfg.estimation.estimator
    summary["safety_events"] = loop.safety_events()
    summary["faults"] = loop.faults.summary(loop.fell_at_s, loop.steps_done * loop.dt)
    summary["recovered"] = all(f["recovered"] is not False for f in summary["faults"])
    summary["events"] = loop.events
    summary["bus_messages"] = loop.robot.bus_counts()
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
        self.acc = Accumulators(control_dt_s=s.control_dt)
        self.fell_at_s: float | None = None
        self.steps_done = 0
        self.min_cos_tilt = float(np.cos(np.deg2rad(cfg.fall.tilt_deg)))
        self.fall_check = cfg.fall.enabled
        self.controller = rig.controller
        self.hybrid = find_wrapped(rig.controller, HybridController)
        self.needs_mass_matrix = self.controller.uses_mass_matrix or cfg.control.feedforward == "computed_torque"
        self.leg_kinematics = self.controller.uses_leg_kinematics
        self.mass, self.dofs = rig.desc.total_mass, rig.plant.dof_idx
        n = len(self.dofs)
        self.feedforward = np.zeros(n)
        self.feedforward_kind = cfg.control.feedforward
        self.rotor_inertia = cfg.robot.rotor_inertia * cfg.robot.gear_ratio**2 if cfg.control.motor_feedforward else 0.0
        self.torque_cmd = np.zeros(n)
        self.torque_cmd_prev = np.zeros(n)
        self.torque_totals = np.zeros(3)  # Σ|Δτ| [N·m], peak |τ| [N·m], saturated samples
        self.inv_control_dt = 1.0 / s.control_dt
        self.cond_monitor, self.cond_m = _cond_monitor(rig), np.full(rig.plant.dof_idx.size // 3, np.nan)
        self.backlash_width = cfg.actuator.backlash.width_rad if cfg.control.backlash_compensation else 0.0
        self._backlash_offset = np.zeros(n)
        self.saturation_level = rig.joint_model.torque_limit * (1.0 - 1e-9)
        self.ref, self.fb = JointReference.zeros(n), JointFeedback.zeros(n)
        self.q_prev = np.zeros(n)
        self.eso = make_velocity_observer(cfg, rig.joint_model) if cfg.control.velocity_source == "eso" else None
        self.eso_delay = bus_delay_steps(cfg)
        self._command_history, self._history_at = np.zeros((self.eso_delay + 1, n)), 0
        self.command = np.zeros(3)
        self.plan: Plan | None = None
        qpos, self.feet_h = standing_pose(rig)
        q0 = qpos[rig.plant.qpos_idx]
        rig.plant.set_state(qpos)
        self.truth: RobotState = rig.plant.state
        self.robot = RobotSide(cfg, self.truth, rig.desc.legs, q0, rng, _encoder_angles(cfg, rig.plant))
        self.state: RobotState = self.robot.view  # what planner and controller see
        self.posture = PosturePlanner(self.feet_h, rig.desc.legs, s.planner_dt, rig.planner.damped_ik)
        self.walk_from_s = self.robot.calibration_s if cfg.gait.kind == "trot" else np.inf
        self.trot_t0: float | None = None  # when the trot planner started [s]
        self.faults = FaultSchedule(cfg.scheduled_faults())
        self.next_fault_s = self.faults.next_change_s()
        self.torque_scale = np.ones(n)  # 0 for failed motors, < 1 for weakened ones
        self.motor_cmd = np.zeros(n)
        self.events: list[dict] = []
        self.on_control_tick: Callable[["Loop", float], None] | None = None  # outside changes (app/views/live.py)
        self.stop_requested = False  # set from outside (app/views/live.py) to end the run after this step
        self._onsets_seen = rig.plant.motors.overheat_onsets.copy()
        self.controller.reset()
        self.q_prev[:] = q0
        if self.eso is not None:
            self.eso.reset(self.q_prev)

    def run(self, progress: ProgressCallback | None) -> tuple[str, str | None]:
        """Step to the end, a fall, a stop request or a divergence; returns (status, message)."""
        status, message = step_to_end(self, progress)
        if status == "ok" and message is None:
            self._record_final()
        return status, message

    def _step(self, k: int) -> bool:
        """One physics step; True if the robot fell."""
        plant, t = self.rig.plant, k * self.dt
        plant.begin_step()
        control_tick = k % self.control_every == 0
        monitor_tick = self.cond_monitor is not None and k % self.planner_every == 0
        plant.observe(self.needs_mass_matrix and control_tick or monitor_tick)  # the truth, sampled by the sensors
        self.robot.sense(k, self.truth, ALL_STANCE if self.plan is None else self.plan.stance)
        if control_tick:
            if self.on_control_tick is not None:
                self.on_control_tick(self, t)
            self._apply_faults(t)
            self._control(k, t)
        np.multiply(self.robot.command(t, self.torque_cmd), self.torque_scale, out=self.motor_cmd)
        plant.finish_step(self.motor_cmd)
        self.steps_done = k + 1
        if k % self.log_every == 0:
            self._record(t)
        if k % self.planner_every == 0:
            self._log_overheating(t)
        return self.fall_check and k % self.planner_every == 0 and self._fallen(t)

    def _log_overheating(self, t: float) -> None:
        """An event for every winding that went above its rating since the last check."""
        motors = self.rig.plant.motors
        onsets = motors.overheat_onsets
        for j in np.flatnonzero(onsets != self._onsets_seen):
            self.events.append({"time_s": t, "event": f"overheated ({motors.temperature_degc[j]:.1f} °C)",
                                "target": JOINT_NAMES[j]})
        self._onsets_seen[:] = onsets

    def _control(self, k: int, t: float) -> None:
        state = self.state
        if k % self.planner_every == 0:
            self._replan(t)
        self._update_reference(t)
        self._update_feedback()
        self._update_feedforward()
        self.torque_cmd = self.controller.step(self.ref, self.fb, self.feedforward)
        self.acc.tracking_sq_sum += self.controller.error_sq
        self.acc.tracking_samples += len(state.q)
        accumulate_torque(self.torque_cmd, self.torque_cmd_prev, self.saturation_level, self.torque_totals)

    def _replan(self, t: float) -> None:
        state = self.state
        v_heading = rot_z(state.base_rpy[2]).T @ state.base_linvel_w
        self.command = self._command(t)
        speed = float(np.hypot(self.command[0], self.command[1]))
        self.acc.commanded_speed_sum += speed
        self.acc.command_samples += 1
        yaw_rate = world_yaw_rate(state.base_quat, state.base_angvel_b)
        if self.cond_monitor is not None:
            self._monitor_conditioning(t)
        previous_qd = None if self.plan is None else self.plan.qd_ref
        self.plan = self._plan(t, v_heading, yaw_rate)
        if previous_qd is not None:  # piecewise-constant reference acceleration
            np.subtract(self.plan.qd_ref, previous_qd, out=self.ref.qdd)
            self.ref.qdd /= self.planner_every * self.dt
        if self.hybrid is not None:
            walking = max(speed, abs(float(self.command[2]))) > self.rig.cfg.control.hybrid.walk_speed
            self.hybrid.select(0 if walking else 1)

    def _monitor_conditioning(self, t: float) -> None:
        """cond(M) of each leg's joint block (the truth's M, like the controllers' model terms);
        an event for each leg crossing its threshold, whose trot IK switches with it."""
        monitor, damped = self.cond_monitor, self.rig.planner.damped_ik
        for change in monitor.update(self.truth.mass_matrix):
            if change.above:
                limit, ik = f"above {monitor.threshold:g}", "damped numeric IK"
            else:
                limit, ik = f"below {monitor.release * monitor.threshold:g}", "analytic IK"
            response = f": {ik}" if damped is not None else ""
            self.events.append({"time_s": t, "event": f"cond(M) {change.cond:.4g} {limit}{response}",
                                "target": LEGS[change.leg]})
        if damped is not None:
            damped.switched[:] = monitor.above
        self.cond_m[:] = monitor.cond

    def _plan(self, t: float, v_heading: np.ndarray, yaw_rate: float) -> Plan:
        """The posture planner until walking starts (calibration at rest, `stand` gait) and after
        a lie-down; else the trot planner on its own clock (it starts at phase 0)."""
        if t < self.walk_from_s:
            return self.posture.update(t)
        if self.trot_t0 is None:
            self.trot_t0 = t
            self.rig.planner.reset(self.feet_h)
        truth = self.truth  # perception: a perfect map and where the robot stands on it
        plan = self.rig.planner.update(t - self.trot_t0, v_heading, yaw_rate, self.command, truth.base_pos_w,
                                       float(truth.base_rpy[2]))
        plan.time_s += self.trot_t0
        return plan

    def _apply_faults(self, t: float) -> None:
        """Start and end the scheduled faults due at this control tick; log them."""
        if t + self.control_every * self.dt <= self.next_fault_s:
            return
        starting, ending = self.faults.changes(t, self.control_every * self.dt)
        self.next_fault_s = self.faults.next_change_s()
        for record, active in [(r, True) for r in starting] + [(r, False) for r in ending]:
            apply_fault(self, record, active, t)
            self.events.append({"time_s": t, "event": f"{record.spec.kind} {'starts' if active else 'ends'}",
                                "target": record.target})

    def on_leg_failure(self, t: float, joints: np.ndarray) -> None:
        """The failed joints leave the safety monitor's checks; control.safety.leg_failure_response:
        lie down in a controlled way (posture ramp)."""
        monitor = find_wrapped(self.controller, SafetyMonitor)
        if monitor is not None:
            monitor.ignore(joints)
        safety = self.rig.cfg.control.safety
        if safety.leg_failure_response != "lie_down":
            return
        feet_now = None
        if t >= self.walk_from_s:  # leaving the trot: start from the feet where the trot has them
            self.posture = PosturePlanner(self.feet_h, self.rig.desc.legs, self.rig.cfg.sim.planner_dt,
                                          self.rig.planner.damped_ik)
            feet_now = self.plan.foot_h
        self.posture.lower_to(safety.lie_height_m, t, safety.lie_down_s, feet_now)
        self.walk_from_s = np.inf
        self.events.append({"time_s": t, "event": f"lying down to {safety.lie_height_m:g} m", "target": "robot"})

    def _update_reference(self, t: float) -> None:
        plan, ref = self.plan, self.ref
        interpolate_reference(plan.q_ref, plan.qd_ref, t - plan.time_s, ref.q, ref.qd)
        if self.backlash_width:  # the rotor's reference: toward the tooth the last torque loads
            ref.q += backlash_offset(self.torque_cmd, self.backlash_width, self._backlash_offset)
        if self.leg_kinematics:
            geo = self.rig.desc.legs
            q_legs = ref.q.reshape(-1, 3)
            ref.foot_pos_b = leg_fk(q_legs, geo)
            ref.foot_vel_b = np.einsum("lij,lj->li", leg_jacobian(q_legs, geo), ref.qd.reshape(-1, 3))

    def _update_feedback(self) -> None:
        """Measured q, the velocity estimate, and the model terms the controller asked for."""
        state, fb = self.state, self.fb
        measure_joints(state.q, self.q_prev, self.inv_control_dt, fb.q, fb.qd, self.eso is None)
        if self.eso is not None:  # told the command acting now: the one sent eso_delay ticks ago
            self._command_history[self._history_at] = self.torque_cmd
            acting = self._command_history[(self._history_at - self.eso_delay) % len(self._command_history)]
            self._history_at = (self._history_at + 1) % len(self._command_history)
            self.eso.update(state.q, acting)
            fb.qd[:] = self.eso.velocity
        fb.pitch_rad = float(state.base_rpy[1])
        if self.needs_mass_matrix:
            fb.mass_matrix[:] = state.mass_matrix[np.ix_(self.dofs, self.dofs)]
        if self.leg_kinematics:
            geo = self.rig.desc.legs
            fb.foot_pos_b = leg_fk(fb.q.reshape(-1, 3), geo)
            fb.foot_jac_b = leg_jacobian(fb.q.reshape(-1, 3), geo)

    def _update_feedforward(self) -> None:
        """control.feedforward: gravity = bias and stance weight support; computed_torque adds
        M_jj·q̈_ref; motor_feedforward adds the reflected rotor inertia I_r·N²·q̈_ref."""
        kind, state, ff = self.feedforward_kind, self.state, self.feedforward
        if kind == "none":
            ff[:] = 0.0
        else:
            gravity_feedforward(state.bias, state.foot_jac_w, self.plan.stance, self.mass, self.dofs, out=ff)
        if kind == "computed_torque":
            ff += self.fb.mass_matrix @ self.ref.qdd
        if self.rotor_inertia:
            ff += self.rotor_inertia * self.ref.qdd

    def safety_events(self) -> list[dict]:
        """The safety monitor's event log (empty without a monitor)."""
        return safety_events(self.controller)

    def _command(self, t: float) -> np.ndarray:
        """(3,) vx, vy [m/s], yaw rate [rad/s], ramped up over command.ramp_s."""
        c = self.rig.cfg.command
        walking_s = t - self.walk_from_s
        if walking_s < 0:
            return np.zeros(3)
        scale = min(1.0, walking_s / c.ramp_s) if c.ramp_s > 0 else 1.0
        return scale * np.array([c.vx, c.vy, c.yaw_rate])

    def collect_totals(self, steps_done: int) -> None:
        """Copy the plant's running totals into the accumulators."""
        plant, acc = self.rig.plant, self.acc
        acc.energy_J = plant.energy_J
        acc.saturated_samples = plant.saturated_samples
        acc.voltage_samples = steps_done * len(plant.dof_idx)
        acc.foot_slip_m = plant.slip_m
        acc.torque_variation_Nm, acc.peak_torque_cmd_Nm = float(self.torque_totals[0]), float(self.torque_totals[1])
        acc.torque_saturated_samples = int(self.torque_totals[2])

    def _fallen(self, t: float) -> bool:
        """Fell: the trunk's z axis tilted more than fall.tilt_deg from the ground normal, or its
        centre lower than fall.min_height above the ground."""
        terrain, truth = self.rig.plant.terrain, self.truth
        height = float(terrain.signed_distance(truth.base_pos_w))
        cos_tilt = float(body_z_axis(truth.base_quat) @ terrain.normal_w)
        if cos_tilt < self.min_cos_tilt or height < self.rig.cfg.fall.min_height:
            self.fell_at_s = t
            return True
        return False

    def _record(self, t: float) -> None:
        plant, pos = self.rig.plant, self.truth.base_pos_w
        height = pos[2] - plant.terrain.height_at(pos[0], pos[1])
        self.recorder.record(
            t, self.truth, height, self.ref.q, self.torque_cmd, self.command, plant.last_motor, plant.contact_force_w,
            plant.foot_normal_w, plant.contact.mode, self.plan.stance, self.robot.view, self.robot.delivered,
            self.motor_cmd, self.cond_m,
        )

    def _record_final(self) -> None:
        """A last row at the end time (mj_step1 only computes derived quantities: no step)."""
        plant = self.rig.plant
        plant.begin_step()
        plant.observe(self.needs_mass_matrix)
        self.robot.sense(self.n_steps, self.truth, self.plan.stance)
        self._record(self.n_steps * self.dt)


def _cond_monitor(rig: Rig) -> CondMonitor | None:
    """The cond(M) monitor of ``cond_monitor.*`` on the legs' joints (None when off); with
    ``damped_ik`` the trot planner gets the damped IK it switches legs to (legs the planner
    already solves numerically, of another layout, have nothing to switch)."""
    c = rig.cfg.cond_monitor
    if not c.enabled:
        return None
    if c.damped_ik and rig.desc.legs.analytic:
        rig.planner.damped_ik = DampedLegIk(rig.desc.legs)
    return CondMonitor(rig.plant.dof_idx.reshape(-1, 3), c.threshold, c.release)


def _encoder_angles(cfg: Config, plant) -> np.ndarray | None:
    """The rotor angles (n,) [rad, joint units] for motor-side encoders on a gear with backlash;
    None (the link angles) otherwise: without a dead band the two are the same."""
    if cfg.sensors.encoder.side == "motor" and cfg.actuator.backlash.enabled:
        return plant.motors.rotor_angle
    return None
