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

from dataclasses import dataclass

import mujoco
import numpy as np
from numba import njit

from legsim.core.errors import SimulationDiverged
from legsim.core.rotations import quat_to_rpy_kernel
from legsim.physics.actuator import MotorBank, MotorOutput, MotorParams
from legsim.physics.contact import NONE, ContactLayer, ContactParams
from legsim.physics.contact_dynamics import contact_geometry, contact_step
from legsim.physics.terrain import PlaneTerrain

MUJOCO_WARNINGS: list[str] = []  # MuJoCo's warning texts, newest last (see _collect_warning)


def _collect_warning(message: str) -> None:
    """MuJoCo prints warnings and appends them to MUJOCO_LOG.TXT in the working directory; we keep
    them instead, and a divergence error quotes the latest."""
    MUJOCO_WARNINGS.append(message)
    del MUJOCO_WARNINGS[:-20]


mujoco.set_mju_user_warning(_collect_warning)


@dataclass
class RobotState:
    """What the loop hands to the task and control layers (numpy arrays).

    The plant refreshes one RobotState in place at every ``observe()``: copy what you keep.

    time_s: simulation time [s]
    q, qd: (nj,) joint angles [rad] and rates [rad/s]
    base_pos_w: (3,) trunk position [m]; base_quat: (4,) trunk orientation (w, x, y, z) (both
    stay at their initial values for a model without a free root joint);
    base_rpy: (3,) the same as roll, pitch, yaw [rad] (ZYX)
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
    base_rpy: np.ndarray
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
        self.floating = model.njnt > 0 and model.jnt_type[0] == mujoco.mjtJoint.mjJNT_FREE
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
        self._rhs, self._solved = np.zeros((3 * n + 1, nv)), np.zeros((3 * n + 1, nv))
        self._jac_l = self._rhs[:-1]  # (3n, nv) contact Jacobians in the contact frames
        self.contact_force_l, self.contact_force_w = np.zeros((n, 3)), np.zeros((n, 3))
        self.tangential_speed = np.zeros(n)  # sliding speed of points in contact [m/s]
        self.touching = False  # any contact point penetrating at this step
        self.state = _empty_state(len(joints), n, nv)
        self.reset_totals()
        self._bind_kernel_arguments()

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
    def _bind_kernel_arguments(self) -> None:
        """The kernels' array arguments, gathered once: MuJoCo's buffers and ours never move, and
        looking them up every step costs more than the kernels' own work."""
        d, s, layer = self.data, self.state, self.contact
        self._sense_args = (
            self.floating, d.qpos, d.qvel, d.qfrc_bias, d.site_xpos, self.qpos_idx, self.dof_idx, self.site_ids,
            self.radius, self.normal_w, self.frames, self.site_body, self._kinematics, layer.mode,
            self.contact_force_w, self.point_w, self.depth, self._jac_l, s.q, s.qd, s.base_pos_w, s.base_quat,
            s.base_rpy, s.base_linvel_w, s.base_angvel_b, s.bias, s.foot_pos_w, s.foot_jac_w, s.foot_contact,
            s.foot_force_w,
        )
        self._drive_args = (d.qvel, self.dof_idx, d.ctrl, self.actuator_ids, d.qfrc_passive, d.qfrc_bias, self._rhs[-1])
        self._contact_args = (
            self._solved, self._jac_l, d.qvel, self.depth, self.point_w, self.frames, layer.mode, layer.anchor_w,
            layer.slip_dir, layer.param_array, self.dt, self.contact_force_l, self.contact_force_w,
            d.qfrc_applied, self.tangential_speed,
        )

    def begin_step(self) -> None:
        """mj_step1, the contact geometry and the sensed state at the current configuration."""
        mujoco.mj_step1(self.model, self.data)
        self.touching, finite = _sense(*self._sense_args)
        if not finite:
            raise SimulationDiverged(self.data.time, "qpos or qvel is not finite", "reduce sim.physics_dt or the gains")

    def observe(self) -> RobotState:
        """The state at the start of this step (after ``begin_step``), refreshed in place."""
        mujoco.mj_fullM(self.model, self.data, self.state.mass_matrix)
        self.state.time_s = float(self.data.time)
        return self.state

    def finish_step(self, torque_cmd: np.ndarray | None = None) -> None:
        """Motors, contact solve and mj_step2. torque_cmd: (nj,) joint torque command [N·m]."""
        m, d = self.model, self.data
        # the last row of _rhs: passive - bias + actuation, the generalized force without contact
        if self.motors is not None:
            energy, saturated = self.motors.drive(torque_cmd, *self._drive_args)
            self.energy_J += energy
            self.saturated_samples += saturated
        else:
            np.subtract(d.qfrc_passive, d.qfrc_bias, out=self._rhs[-1])
        self._solve_contact()
        time_before = d.time
        mujoco.mj_step2(m, d)
        if d.time < time_before + 0.5 * self.dt:  # MuJoCo found bad accelerations and reset
            what = f"MuJoCo reset the state ({MUJOCO_WARNINGS[-1] if MUJOCO_WARNINGS else 'no warning text'})"
            raise SimulationDiverged(time_before, what, "reduce sim.physics_dt or soften the contact or gains")

    def step(self, torque_cmd: np.ndarray | None = None) -> None:
        """One physics step with a torque command held over it."""
        self.begin_step()
        self.finish_step(torque_cmd)

    # -- internals -----------------------------------------------------------------------------
    def _solve_contact(self) -> None:
        """Contact forces into qfrc_applied (which holds nothing else)."""
        if not self.touching:
            self.contact.reset()
            for array in (self.contact_force_l, self.contact_force_w, self.tangential_speed, self.data.qfrc_applied):
                array[:] = 0.0
            return
        mujoco.mj_solveM(self.model, self.data, self._solved, self._rhs)
        self.slip_m += contact_step(*self._contact_args)


@njit(cache=True)
def _sense(
    floating, qpos, qvel, qfrc_bias, site_xpos, qpos_idx, dof_idx, site_ids, radius, normal, frames, site_body, kinematics,
    mode, force_w, point, depth, jac_l, q, qd, base_pos, base_quat, base_rpy, base_linvel, base_angvel, bias,
    foot_pos, foot_jac, foot_contact, foot_force,
):
    """Contact geometry and the state copy in one call; returns (any point touching, state finite)."""
    touching = contact_geometry(
        site_xpos, site_ids, radius, normal, 0.0, frames, site_body, kinematics, point, depth, foot_jac, jac_l
    )
    _fill_state(
        floating, qpos, qvel, qfrc_bias, site_xpos, qpos_idx, dof_idx, site_ids, mode, force_w,
        q, qd, base_pos, base_quat, base_linvel, base_angvel, bias, foot_pos, foot_contact, foot_force,
    )
    base_rpy[:] = quat_to_rpy_kernel(base_quat)
    return touching, np.isfinite(qpos).all() and np.isfinite(qvel).all()


@njit(cache=True)
def _fill_state(
    floating, qpos, qvel, qfrc_bias, site_xpos, qpos_idx, dof_idx, site_ids, mode, force_w,
    q, qd, base_pos, base_quat, base_linvel, base_angvel, bias, foot_pos, foot_contact, foot_force,
):
    """Copy the sensed quantities from MuJoCo's arrays into a RobotState's arrays."""
    for j in range(q.shape[0]):
        q[j], qd[j] = qpos[qpos_idx[j]], qvel[dof_idx[j]]
    if floating:
        base_pos[:], base_quat[:] = qpos[0:3], qpos[3:7]
        base_linvel[:], base_angvel[:] = qvel[0:3], qvel[3:6]
    bias[:] = qfrc_bias
    for i in range(site_ids.shape[0]):
        foot_pos[i] = site_xpos[site_ids[i]]
        foot_contact[i] = mode[i] != 0
        foot_force[i] = force_w[i]


def _empty_state(n_joints: int, n_points: int, nv: int) -> RobotState:
    zeros = np.zeros
    return RobotState(
        0.0, zeros(n_joints), zeros(n_joints), zeros(3), np.array([1.0, 0.0, 0.0, 0.0]), zeros(3), zeros(3), zeros(3), zeros((nv, nv)),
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
