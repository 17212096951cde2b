"""The plant: a compiled MuJoCo model stepped with our contact layer and DC motors.

One physics step is split around MuJoCo's own pipeline:

1. ``begin_step()``: mj_step1 (kinematics, M(q), bias C q̇ + G, passive forces) and the contact
   geometry of every contact point: penetration, local frame, Jacobian.
2. the loop reads ``observe()`` and, on control ticks, computes a torque command.
3. ``finish_step(torque_cmd)``: drivers and motors turn the command into joint torques; the
   contact layer solves for the contact forces that make the Kelvin-Voigt/stiction laws hold at the
   end of the step given everything else (W = J M⁻¹ Jᵀ); Jᵀ F goes into qfrc_applied; mj_step2
   (actuation, MuJoCo's own constraints for trunk/leg collisions and joint limits, Euler).

The plant also keeps running totals over all steps since ``set_state``: electrical energy drawn
(positive power only) [J], voltage-saturated motor samples, and sliding distance of points in
contact [m].
"""

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from legsim.core.errors import SimulationDiverged
from legsim.physics.actuator import MotorBank, MotorOutput, MotorParams
from legsim.physics.contact import NONE, ContactLayer, ContactParams
from legsim.physics.contact_dynamics import contact_geometry, contact_step
from legsim.physics.terrain import PlaneTerrain

UNSTABLE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
)


@dataclass
class RobotState:
    """What the loop hands to the task and control layers (numpy arrays).

    The plant refreshes one RobotState in place at every ``observe()``: copy what you keep.

    time_s: simulation time [s]
    q, qd: (nj,) joint angles [rad] and rates [rad/s]
    base_pos_w: (3,) trunk position [m]; base_quat: (4,) trunk orientation (w, x, y, z)
    base_linvel_w: (3,) trunk linear velocity, world [m/s]; base_angvel_b: (3,) body rates [rad/s]
    mass_matrix: (nv, nv) M(q) [kg, kg·m]; bias: (nv,) C(q, q̇)q̇ + G(q) [N, N·m]
    foot_pos_w: (n, 3) foot centres [m]; foot_jac_w: (n, 3, nv) contact-point Jacobians
    foot_contact: (n,) bool, in contact during the last step; foot_force_w: (n, 3) last contact
    force on the robot, world [N]
    """

    time_s: float
    q: np.ndarray
    qd: np.ndarray
    base_pos_w: np.ndarray
    base_quat: np.ndarray
    base_linvel_w: np.ndarray
    base_angvel_b: np.ndarray
    mass_matrix: np.ndarray
    bias: np.ndarray
    foot_pos_w: np.ndarray
    foot_jac_w: np.ndarray
    foot_contact: np.ndarray
    foot_force_w: np.ndarray


class Plant:
    """MuJoCo model + contact layer at named sites + DC motors on named joints."""

    def __init__(
        self,
        model: mujoco.MjModel,
        terrain: PlaneTerrain,
        contact: ContactParams,
        contact_sites: list[str],
        contact_radius: np.ndarray,
        joints: list[str] = (),
        motor: MotorParams | None = None,
    ):
        self.model, self.data = model, mujoco.MjData(model)
        self.terrain = terrain
        self.dt = model.opt.timestep
        n, nv = len(contact_sites), model.nv
        self.site_ids = np.array([model.site(s).id for s in contact_sites], dtype=np.int64)
        self.site_body = model.site_bodyid[self.site_ids].astype(np.int64)
        self.radius = np.asarray(contact_radius, dtype=float)
        self.contact = ContactLayer(contact, n, self.dt)
        self.qpos_idx = np.array([model.jnt_qposadr[model.joint(j).id] for j in joints], dtype=np.int64)
        self.dof_idx = np.array([model.jnt_dofadr[model.joint(j).id] for j in joints], dtype=np.int64)
        self.actuator_ids = np.array([model.actuator(j).id for j in joints], dtype=np.int64)
        self.motors = MotorBank(motor, len(joints), self.dt) if motor is not None else None
        self.last_motor: MotorOutput | None = self.motors.output if self.motors is not None else None
        self.normal_w = terrain.normal_w
        self.frames = _contact_frames(np.tile(self.normal_w, (n, 1)))
        d = self.data
        self._kinematics = (
            d.subtree_com, model.body_rootid.astype(np.int64), model.body_dofadr.astype(np.int64),
            model.body_dofnum.astype(np.int64), model.dof_parentid.astype(np.int64), d.cdof,
        )
        self.point_w, self.depth = np.zeros((n, 3)), np.zeros(n)
        self._jac_l = np.zeros((3 * n, nv))
        self._rhs, self._solved = np.zeros((3 * n + 1, nv)), np.zeros((3 * n + 1, nv))
        self.contact_force_l, self.contact_force_w = np.zeros((n, 3)), np.zeros((n, 3))
        self.tangential_speed = np.zeros(n)  # sliding speed of points in contact [m/s]
        self._contact_qfrc = np.zeros(nv)
        self.state = _empty_state(len(joints), n, nv)
        self.reset_totals()

    # -- state ---------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray | None = None) -> None:
        """Reset to a configuration (nq,) and velocity (nv,); contacts, currents, totals restart."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        if qvel is not None:
            self.data.qvel[:] = qvel
        self.contact.reset()
        if self.motors is not None:
            self.motors.reset()
        self.reset_totals()
        mujoco.mj_forward(self.model, self.data)

    def reset_totals(self) -> None:
        self.energy_J = 0.0
        self.saturated_samples = 0
        self.slip_m = 0.0

    # -- the split step ------------------------------------------------------------------------
    def begin_step(self) -> None:
        """mj_step1 and the contact geometry at the current state."""
        mujoco.mj_step1(self.model, self.data)
        contact_geometry(
            self.data.site_xpos, self.site_ids, self.radius, self.normal_w, 0.0, self.frames, self.site_body,
            self._kinematics, self.point_w, self.depth, self.state.foot_jac_w, self._jac_l,
        )

    def observe(self) -> RobotState:
        """The state at the start of this step (after ``begin_step``), refreshed in place."""
        m, d, s = self.model, self.data, self.state
        mujoco.mj_fullM(m, d, s.mass_matrix)
        s.time_s = float(d.time)
        s.q[:], s.qd[:] = d.qpos[self.qpos_idx], d.qvel[self.dof_idx]
        s.base_pos_w[:], s.base_quat[:] = d.qpos[0:3], d.qpos[3:7]
        s.base_linvel_w[:], s.base_angvel_b[:] = d.qvel[0:3], d.qvel[3:6]
        s.bias[:] = d.qfrc_bias
        s.foot_pos_w[:] = d.site_xpos[self.site_ids]
        s.foot_contact[:] = self.contact.mode != NONE
        s.foot_force_w[:] = self.contact_force_w
        return s

    def finish_step(self, torque_cmd: np.ndarray | None = None) -> None:
        """Motors, contact solve and mj_step2. torque_cmd: (nj,) joint torque command [N·m]."""
        m, d = self.model, self.data
        smooth = self._rhs[-1]
        np.subtract(d.qfrc_passive, d.qfrc_bias, out=smooth)
        if self.motors is not None:
            motor = self.motors.step(torque_cmd, d.qvel[self.dof_idx])
            d.ctrl[self.actuator_ids] = motor.torque
            smooth[self.dof_idx] += motor.torque
            self.energy_J += motor.positive_energy(self.dt)
            self.saturated_samples += int(motor.voltage_saturated.sum())
        self._solve_contact()
        d.qfrc_applied[:] = self._contact_qfrc
        time_before = d.time
        mujoco.mj_step2(m, d)
        self._check_finite(time_before)

    def step(self, torque_cmd: np.ndarray | None = None) -> None:
        """One physics step with a torque command held over it."""
        self.begin_step()
        self.finish_step(torque_cmd)

    # -- internals -----------------------------------------------------------------------------
    def _solve_contact(self) -> None:
        if not (self.depth > 0.0).any():
            self.contact.reset()
            for array in (self.contact_force_l, self.contact_force_w, self.tangential_speed, self._contact_qfrc):
                array[:] = 0.0
            return
        self._rhs[:-1] = self._jac_l
        mujoco.mj_solveM(self.model, self.data, self._solved, self._rhs)
        layer = self.contact
        self.slip_m += contact_step(
            self._solved, self._jac_l, self.data.qvel, self.depth, self.point_w, self.frames,
            (layer.mode, layer.anchor_w, layer.slip_dir), layer.param_array, self.dt,
            self.contact_force_l, self.contact_force_w, self._contact_qfrc, self.tangential_speed,
        )

    def _check_finite(self, time_before: float) -> None:
        """MuJoCo resets the state (time included) when it finds bad accelerations: a clock that
        did not advance, or a non-finite state, is a divergence."""
        d = self.data
        if d.time < time_before + 0.5 * self.dt:
            warned = [w.name for w in UNSTABLE_WARNINGS if d.warning[w].number > 0]
            what = f"MuJoCo warning {', '.join(warned) or 'and state reset'}"
            raise SimulationDiverged(time_before, what, "reduce sim.physics_dt or soften the contact or gains")
        if not math.isfinite(d.qvel @ d.qvel + d.qpos @ d.qpos):
            bad = "qpos" if not np.isfinite(d.qpos).all() else "qvel"
            raise SimulationDiverged(time_before, f"{bad} is not finite", "reduce sim.physics_dt or the gains")


def _empty_state(n_joints: int, n_points: int, nv: int) -> RobotState:
    zeros = np.zeros
    return RobotState(
        0.0, zeros(n_joints), zeros(n_joints), zeros(3), zeros(4), zeros(3), zeros(3), zeros((nv, nv)),
        zeros(nv), zeros((n_points, 3)), zeros((n_points, 3, nv)), zeros(n_points, dtype=bool),
        zeros((n_points, 3)),
    )


def _contact_frames(normal_w: np.ndarray) -> np.ndarray:
    """normal_w: (n, 3) unit normals -> (n, 3, 3) frames with rows t1, t2, n (t1 in the x-z plane)."""
    helper = np.where(np.abs(normal_w[:, [1]]) < 0.9, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    t1 = np.cross(helper, normal_w)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(normal_w, t1)
    return np.stack([t1, t2, normal_w], axis=1)
