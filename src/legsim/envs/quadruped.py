"""``legsim/Quadruped-v0``: a Gymnasium environment on the one loop (sim/loop.py).

Each ``step`` writes the action into the loop's outside source (sim/external.py) and advances the
loop by ``step_dt_s`` (default: the planner period, 10 ms); every realism model, fault and terrain
of the scenario acts as in ``legsim run``.

Actions, (12,) in [-1, 1]:
- ``joint_targets``: joint references q_ref = q_stand + target_scale_rad · a (clipped to the joint
  limits), tracked by the scenario's joint controller (its PID by default);
- ``torques``: joint torque commands τ = a · torque_limit [N·m] (the safety monitor still acts).

Observations (48,) float32, from the robot side (encoders over the joint bus, the estimator's
trunk state) unless ``observe_truth``: gravity's direction in the trunk frame (3), trunk body
rates [rad/s] (3), trunk velocity in the trunk frame [m/s] (3), q − q_stand [rad] (12), joint
velocity estimate [rad/s] (12), the previous action (12), the velocity command vx, vy [m/s],
yaw rate [rad/s] (3).

Reward per step (from the truth; v_h the trunk velocity in the heading frame, ω the body rates):

    r = 1.0 exp(−|v_h,xy − c_xy|² / 0.25) + 0.5 exp(−(ω_z − c_yaw)² / 0.25)
        − 2.0 v_z² − 0.05 (ω_x² + ω_y²) − 2e-4 Σ τ_cmd² − 0.01 |a − a_prev|²

Terminated when the robot falls (fall.*) or the simulation diverges; truncated at the
scenario's sim.duration_s. ``reset(seed=S)`` runs the scenario with sim.seed = S (bit for bit
the same episode for the same S); ``reset()`` draws the next seed from the env's generator.
"""

import gymnasium
import numpy as np

from legsim.app.scenarios import load_config
from legsim.core.config.base import MAX_SEED
from legsim.core.errors import LegsimInputError
from legsim.core.rotations import quat_to_rot
from legsim.physics.model.cache import ModelCache
from legsim.sim.external import external_references, external_torques
from legsim.sim.loop import Loop
from legsim.sim.rig import assemble

ACTIONS = ("joint_targets", "torques")
REWARD_WEIGHTS = {"velocity": 1.0, "yaw_rate": 0.5, "vertical_speed": 2.0, "roll_pitch_rate": 0.05,
                  "torque": 2e-4, "action_rate": 0.01}
TRACKING_SIGMA_SQ = 0.25  # [(m/s)², (rad/s)²] width of the tracking terms
OBS_BASE = 3 + 3 + 3  # gravity direction, body rates, body velocity


class QuadrupedEnv(gymnasium.Env):
    """scenario: a built-in name or .toml path; sets: ``--set``-style overrides ("key=value");
    duration_s: the episode length [s] (default: the scenario's); step_dt_s: one env step [s], a
    multiple of sim.control_dt (default sim.planner_dt); target_scale_rad: the joint-target
    action's range about the standing pose [rad]; observe_truth: observe the simulator's truth
    instead of the robot side."""

    metadata = {"render_modes": []}

    def __init__(self, scenario: str = "default", action: str = "joint_targets", sets: tuple[str, ...] = (),
                 duration_s: float | None = None, step_dt_s: float | None = None, target_scale_rad: float = 0.5,
                 observe_truth: bool = False):
        if action not in ACTIONS:
            raise LegsimInputError(f"action {action!r}: expected one of {', '.join(ACTIONS)}")
        self.scenario, self.sets, self.duration_s = scenario, list(sets), duration_s
        self.action_mode, self.target_scale, self.observe_truth = action, float(target_scale_rad), observe_truth
        _, cfg = load_config(scenario, self.sets, None, duration_s)
        control_dt = cfg.sim.control_dt
        self.step_dt = cfg.sim.planner_dt if step_dt_s is None else float(step_dt_s)
        ticks = self.step_dt / control_dt
        if not (self.step_dt > 0 and abs(ticks - round(ticks)) < 1e-9):
            raise LegsimInputError(f"step_dt_s {step_dt_s!r}: expected a positive multiple of sim.control_dt "
                                   f"({control_dt:g} s)")  # fmt: skip
        self._models = ModelCache()
        self._start(cfg, cfg.sim.seed)
        n = self.n_joints
        self.action_space = gymnasium.spaces.Box(-1.0, 1.0, (n,), np.float32)
        self.observation_space = gymnasium.spaces.Box(-np.inf, np.inf, (OBS_BASE + 3 * n + 3,), np.float32)

    def _start(self, cfg, seed: int) -> None:
        """A fresh rig and loop of ``cfg`` seeded with ``seed``, the outside source installed."""
        rig = assemble(cfg, self._models)
        self.q_stand = rig.qpos0[rig.plant.qpos_idx].copy()
        self.q_lower, self.q_upper = rig.joint_model.q_lower, rig.joint_model.q_upper
        self.torque_limit = rig.joint_model.torque_limit
        if self.action_mode == "torques":
            self.source, self.references = external_torques(rig), None
        else:
            self.source = self.references = external_references(rig)
        self.loop = Loop(rig, np.random.default_rng(seed))
        self.n_joints = len(self.q_stand)
        self.prev_action = np.zeros(self.n_joints)
        self.steps = 0

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        run_seed = seed if seed is not None else int(self.np_random.integers(0, MAX_SEED))
        _, cfg = load_config(self.scenario, self.sets, run_seed, self.duration_s)
        self._start(cfg, run_seed)
        return self._observation(), {"time_s": 0.0, "seed": run_seed}

    def step(self, action):
        a = np.clip(np.asarray(action, dtype=float), -1.0, 1.0)
        if self.references is not None:
            np.clip(self.q_stand + self.target_scale * a, self.q_lower, self.q_upper, out=self.references.q_ref)
        else:
            self.source.command[:] = a * self.torque_limit
        self.steps += 1
        end = self.loop.advance(self.steps * self.step_dt)
        reward = self._reward(a)
        self.prev_action[:] = a
        status = "running" if end is None else end[0]
        terminated = status in ("fell", "diverged")
        truncated = status == "ok"
        return self._observation(), reward, terminated, truncated, {"time_s": self.steps * self.step_dt,
                                                                    "status": status}

    def _observation(self) -> np.ndarray:
        loop = self.loop
        state = loop.truth if self.observe_truth else loop.state
        rot_t = quat_to_rot(state.base_quat).T
        qd = state.qd if self.observe_truth else loop.fb.qd
        return np.concatenate([rot_t @ np.array([0.0, 0.0, -1.0]), state.base_angvel_b, rot_t @ state.base_linvel_w,
                               state.q - self.q_stand, qd, self.prev_action, loop.command_target],
                              dtype=np.float32)  # fmt: skip

    def _reward(self, a: np.ndarray) -> float:
        """The documented reward (module docstring), on the truth."""
        truth, command, w = self.loop.truth, self.loop.command_target, REWARD_WEIGHTS
        yaw = float(truth.base_rpy[2])
        c, s = np.cos(yaw), np.sin(yaw)
        vx, vy, vz = truth.base_linvel_w
        v_heading = np.array([c * vx + s * vy, -s * vx + c * vy])
        rates = truth.base_angvel_b
        velocity_error_sq = float(np.sum((v_heading - command[:2]) ** 2))
        torque = self.loop.torque_cmd
        return float(w["velocity"] * np.exp(-velocity_error_sq / TRACKING_SIGMA_SQ)
                     + w["yaw_rate"] * np.exp(-(rates[2] - command[2]) ** 2 / TRACKING_SIGMA_SQ)
                     - w["vertical_speed"] * vz ** 2 - w["roll_pitch_rate"] * (rates[0] ** 2 + rates[1] ** 2)
                     - w["torque"] * float(torque @ torque) - w["action_rate"] * float(np.sum((a - self.prev_action) ** 2)))
