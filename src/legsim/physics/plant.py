"""The plant: a compiled MuJoCo model stepped with our contact layer and DC motors.

One physics step is split around MuJoCo's own pipeline:

1. ``begin_step()``: mj_step1 (kinematics, M(q), bias C q̇ + G, passive forces) and the contact
   geometry of every contact point: penetration, local frame, Jacobian.
2. the loop reads ``observe()`` and, on control ticks, computes a torque command.
3. ``finish_step(torque_cmd)``: drivers and motors turn the command into joint torques; the
   contact layer solves for the contact forces that make the Kelvin-Voigt/stiction laws hold at the
   end of the step given everything else (W = J M⁻¹ Jᵀ); Jᵀ F goes into qfrc_applied; mj_step2
   (actuation, MuJoCo's own constraints for trunk/leg collisions and joint limits, Euler).
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from legsim.core.errors import SimulationDiverged
from legsim.physics.actuator import MotorBank, MotorOutput, MotorParams
from legsim.physics.contact import NONE, ContactLayer, ContactParams
from legsim.physics.terrain import PlaneTerrain

UNSTABLE_WARNINGS = (
    mujoco.mjtWarning.mjWARN_BADQACC,
    mujoco.mjtWarning.mjWARN_BADQVEL,
    mujoco.mjtWarning.mjWARN_BADQPOS,
)


@dataclass
class RobotState:
    """What the loop hands to the task and control layers (all numpy, copies).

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
        self.site_ids = np.array([model.site(s).id for s in contact_sites], dtype=int)
        self.site_body = model.site_bodyid[self.site_ids].copy()
        self.radius = np.asarray(contact_radius, dtype=float)
        self.contact = ContactLayer(contact, len(contact_sites), self.dt)
        self.qpos_idx = np.array([model.jnt_qposadr[model.joint(j).id] for j in joints], dtype=int)
        self.dof_idx = np.array([model.jnt_dofadr[model.joint(j).id] for j in joints], dtype=int)
        self.actuator_ids = np.array([model.actuator(j).id for j in joints], dtype=int)
        self.motors = MotorBank(motor, len(joints), self.dt) if motor is not None else None
        n, nv = len(contact_sites), model.nv
        self._jac_w = np.zeros((n, 3, nv))
        self._jac_l = np.zeros((3 * n, nv))
        self._minv_jt = np.zeros((3 * n, nv))
        self._qacc_smooth = np.zeros((1, nv))
        self.contact_force_l = np.zeros((n, 3))
        self.contact_force_w = np.zeros((n, 3))
        self.tangential_speed = np.zeros(n)  # sliding speed of points in contact [m/s]
        self.last_motor: MotorOutput | None = None
        self.mass_matrix = np.zeros((nv, nv))

    # -- state ---------------------------------------------------------------------------------
    @property
    def time(self) -> float:
        return float(self.data.time)

    def set_state(self, qpos: np.ndarray, qvel: np.ndarray | None = None) -> None:
        """Reset to a configuration (nq,) and velocity (nv,); contacts and currents restart."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[:] = qpos
        if qvel is not None:
            self.data.qvel[:] = qvel
        self.contact.reset()
        if self.motors is not None:
            self.motors.reset()
        mujoco.mj_forward(self.model, self.data)

    # -- the split step ------------------------------------------------------------------------
    def begin_step(self) -> None:
        """mj_step1 and the contact geometry at the current state."""
        m, d = self.model, self.data
        mujoco.mj_step1(m, d)
        center = d.site_xpos[self.site_ids]
        self.normal_w = self.terrain.normal(center[:, :2])
        self.point_w = center - self.radius[:, None] * self.normal_w
        self.depth = self.radius - self.terrain.signed_distance(center)
        self.frames = _contact_frames(self.normal_w)
        for i, body in enumerate(self.site_body):
            mujoco.mj_jac(m, d, self._jac_w[i], None, self.point_w[i], int(body))
        np.matmul(self.frames, self._jac_w, out=self._jac_l.reshape(self._jac_w.shape))

    def observe(self) -> RobotState:
        """The state at the start of this step (after ``begin_step``)."""
        m, d = self.model, self.data
        mujoco.mj_fullM(m, d, self.mass_matrix)
        return RobotState(
            time_s=float(d.time),
            q=d.qpos[self.qpos_idx].copy(),
            qd=d.qvel[self.dof_idx].copy(),
            base_pos_w=d.qpos[0:3].copy(),
            base_quat=d.qpos[3:7].copy(),
            base_linvel_w=d.qvel[0:3].copy(),
            base_angvel_b=d.qvel[3:6].copy(),
            mass_matrix=self.mass_matrix.copy(),
            bias=d.qfrc_bias.copy(),
            foot_pos_w=d.site_xpos[self.site_ids].copy(),
            foot_jac_w=self._jac_w.copy(),
            foot_contact=self.contact.mode != NONE,
            foot_force_w=self.contact_force_w.copy(),
        )

    def finish_step(self, torque_cmd: np.ndarray | None = None) -> None:
        """Motors, contact solve and mj_step2. torque_cmd: (nj,) joint torque command [N·m]."""
        m, d = self.model, self.data
        if self.motors is not None:
            self.last_motor = self.motors.step(torque_cmd, d.qvel[self.dof_idx])
            d.ctrl[self.actuator_ids] = self.last_motor.torque
        self.contact_force_l = self._solve_contact()
        d.qfrc_applied[:] = self._jac_l.T @ self.contact_force_l.reshape(-1)
        self.contact_force_w = np.einsum("nji,nj->ni", self.frames, self.contact_force_l)
        mujoco.mj_step2(m, d)
        self._check_finite()

    def step(self, torque_cmd: np.ndarray | None = None) -> None:
        """One physics step with a torque command held over it."""
        self.begin_step()
        self.finish_step(torque_cmd)

    # -- internals -----------------------------------------------------------------------------
    def _solve_contact(self) -> np.ndarray:
        m, d, h = self.model, self.data, self.dt
        n = len(self.site_ids)
        if not np.any(self.depth > 0.0):
            self.contact.reset()
            self.tangential_speed[:] = 0.0
            return np.zeros((n, 3))
        smooth_force = d.qfrc_passive - d.qfrc_bias
        if self.motors is not None:
            smooth_force[self.dof_idx] += self.last_motor.torque
        mujoco.mj_solveM(m, d, self._minv_jt, self._jac_l)
        mujoco.mj_solveM(m, d, self._qacc_smooth, smooth_force.reshape(1, -1))
        delassus = self._jac_l @ self._minv_jt.T
        v_now = (self._jac_l @ d.qvel).reshape(n, 3)
        v_free = v_now + h * (self._jac_l @ self._qacc_smooth[0]).reshape(n, 3)
        force = self.contact.solve(self.depth, self.point_w, self.frames, v_now, v_free, delassus)
        self.tangential_speed = np.linalg.norm(v_now[:, :2], axis=1) * (self.contact.mode != NONE)
        return force

    def _check_finite(self) -> None:
        d = self.data
        for warning in UNSTABLE_WARNINGS:
            if d.warning[warning].number > 0:
                raise SimulationDiverged(
                    d.time, f"MuJoCo warning {warning.name}", "reduce sim.physics_dt or soften the contact"
                )
        if not (np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()):
            bad = "qpos" if not np.isfinite(d.qpos).all() else "qvel"
            raise SimulationDiverged(d.time, f"{bad} is not finite", "reduce sim.physics_dt or the gains")


def _contact_frames(normal_w: np.ndarray) -> np.ndarray:
    """normal_w: (n, 3) unit normals -> (n, 3, 3) frames with rows t1, t2, n (t1 in the x-z plane)."""
    helper = np.where(np.abs(normal_w[:, [1]]) < 0.9, np.array([0.0, 1.0, 0.0]), np.array([1.0, 0.0, 0.0]))
    t1 = np.cross(helper, normal_w)
    t1 /= np.linalg.norm(t1, axis=1, keepdims=True)
    t2 = np.cross(normal_w, t1)
    return np.stack([t1, t2, normal_w], axis=1)
