"""The linear model of one joint loop at the control rate, built with python-control.

Plant of a joint, torque command u [N·m] -> joint angle q [rad]:

    P(s) = 1/(J s² + b s) · 1/(τ_e s + 1) · 1/(τ_d s + 1)

J [kg·m²] the joint's nominal inertia (JointModel.inertia: the diagonal of M at the standing pose,
link inertia plus the rotor inertia reflected through the gearing), b [N·m·s/rad] viscous friction
(0 by default), τ_e = L/R [s] the motor's electrical lag: the driver commands the current with
back-EMF compensation (physics/actuation/motor.py), so the delivered torque follows the command through
1/(τ_e s + 1); τ_d the driver's current-loop lag (actuator.driver.current_lag_s, 0 when the
driver model is off). A zero time constant leaves its lag out. Left out as nonlinear: the torque limit Kt·N·I_max
(step_response.py reports when it is hit), the supply-voltage limit, contact and gravity.

The loop samples q at tick k and holds the torque over [k dt, (k+1) dt), so P is discretised
exactly for a zero-order-held input (control.c2d, 'zoh') at dt = sim.control_dt, then delayed by
z^(−d) for a transport delay of d control samples. The loop response at z = exp(j ω dt) is

    L(ω) = C(ω) · P_d(ω)

with C the controller's own ``frequency_response`` (the implemented discrete feedback path e -> u).
"""

from dataclasses import dataclass
from functools import cached_property

import control
import numpy as np

from legsim.control.base import JointController
from legsim.core.config import Config
from legsim.core.errors import LegsimInputError
from legsim.core.layout import QUADRUPED, RobotLayout
from legsim.sim.controllers import JointModel, driver_lag_s

KIND_ALIASES = {"hip": "hip_pitch", "ankle": "ankle_pitch"}  # the biped's pitch joints by the quadruped's words


def joint_plant(
    inertia_kgm2: float, tau_e_s: float, dt_s: float, damping_nms_rad: float = 0.0, delay_steps: int = 0,
    tau_d_s: float = 0.0,
) -> control.StateSpace:
    """P_d(z): the ZOH discretisation of 1/(J s² + b s)·1/(τ_e s + 1)·1/(τ_d s + 1) at period dt_s
    [s], times z^(−delay_steps); a SISO discrete StateSpace, input torque [N·m], output angle [rad]."""
    continuous = control.tf([1.0], [inertia_kgm2, damping_nms_rad, 0.0])
    for lag_s in (tau_e_s, tau_d_s):
        if lag_s > 0.0:
            continuous = continuous * control.tf([1.0], [lag_s, 1.0])
    discrete = control.c2d(control.ss(continuous), dt_s, method="zoh")
    if delay_steps:
        discrete = discrete * control.ss(control.tf([1.0], [1.0] + [0.0] * delay_steps, dt_s))
    return discrete


def joint_index(joint: str, layout: RobotLayout = QUADRUPED) -> int:
    """Index of a joint of the robot's layout named like ``FL_hip`` (``R_knee``), or of the first
    leg's joint of a kind (``abad``, ``hip``, ``knee``; the biped's ``hip_roll``, ... and ``hip`` =
    hip_pitch, ``ankle`` = ankle_pitch). Anything else is a LegsimInputError listing the choices."""
    kinds = layout.joint_kinds
    kind = joint if joint in kinds else KIND_ALIASES.get(joint, joint)
    name = f"{layout.legs[0]}_{kind}" if kind in kinds else joint
    if name not in layout.joint_names:
        example = ", ".join(layout.joint_names[i] for i in (1, len(layout.joint_names) - 1))
        raise LegsimInputError(
            f"unknown joint {joint!r}: give a kind ({', '.join(kinds)}) or a joint name such as {example}"
        )
    return layout.joint_names.index(name)


@dataclass(frozen=True)
class JointLoop:
    """A controller over n joints closed around n independent joint plants (n,), one per joint
    with its inertia inertia_kgm2 (n,) [kg·m²]; ``joint`` is the index of the joint analysed;
    dt_s the control period [s]."""

    controller: JointController
    inertia_kgm2: np.ndarray
    plants: tuple[control.StateSpace, ...]
    joint: int
    dt_s: float

    @property
    def plant(self) -> control.StateSpace:
        """P_d of the analysed joint."""
        return self.plants[self.joint]

    @cached_property
    def _plant_polynomials(self) -> tuple[np.ndarray, np.ndarray]:
        """Numerator and denominator coefficients of P_d(z), descending powers of z."""
        tf = control.ss2tf(self.plant)
        return tf.num[0][0], tf.den[0][0]

    def plant_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """P_d(exp(j ω dt)) (m,) complex [rad/(N·m)] for omega (m,) [rad/s]."""
        z = np.exp(1j * np.atleast_1d(np.asarray(omega_rad_s, dtype=float)) * self.dt_s)
        num, den = self._plant_polynomials
        return np.polyval(num, z) / np.polyval(den, z)

    def controller_response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """C(exp(j ω dt)) (m,) complex [N·m/rad] of the analysed joint."""
        omega = np.atleast_1d(np.asarray(omega_rad_s, dtype=float))
        return self.controller.frequency_response(omega)[self.joint]

    def response(self, omega_rad_s: np.ndarray) -> np.ndarray:
        """L = C·P_d (m,) complex, dimensionless, for omega (m,) [rad/s]."""
        return self.controller_response(omega_rad_s) * self.plant_response(omega_rad_s)


def build_joint_loop(
    cfg: Config, model: JointModel, controller: JointController, joint: int,
    delay_steps: int = 0, damping_nms_rad: float = 0.0, inertia_scale: float = 1.0,
) -> JointLoop:
    """The loop of ``controller`` around one plant per joint with the model's inertias (n,) [kg·m²]
    (times inertia_scale), its motor's τ_e = L/R, the driver's lag and the control period
    sim.control_dt."""
    inertia, tau_d_s, dt_s = model.inertia * inertia_scale, driver_lag_s(cfg), cfg.sim.control_dt
    plants = tuple(joint_plant(j, model.electrical_lag_s, dt_s, damping_nms_rad, delay_steps, tau_d_s) for j in inertia)
    return JointLoop(controller, inertia, plants, joint, dt_s)
