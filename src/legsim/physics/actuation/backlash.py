"""Gear backlash: a dead band of total width b between the rotor and the link (seed 003 §6.4).

The rotor has its own angle θ and speed ω (joint units: motor angle / N) and the reflected inertia
J_m = I_rotor·N². With δ = θ − q (q the link angle) the gear is in one of three modes:

- free (|δ| < b/2): the rotor turns under the motor torque alone, J_m ω̇ = τ_m; the link gets no
  motor torque and its joint no armature;
- engaged on side s = ±1 (δ = s·b/2): teeth in contact and rigid; rotor and link move together,
  so the joint carries the armature J_m and the motor torque τ_m (as without backlash).
- Engagement (a free rotor reaches δ = ±b/2) is a plastic impact: in the first engaged step the
  joint also gets the impulse torque J_m (ω − q̇)/dt, so that MuJoCo's step with the armature
  restored, (M + J_m) q̇⁺ = M q̇ + J_m ω + dt·(τ_m + f), conserves the momentum of rotor and
  link through the full M(q). Separation: after an engaged step the tooth force the link received
  was T = τ_applied − J_m·q̈ (the rotor's Newton law, q̈ the link's measured acceleration over the
  step); if s·T < 0 the teeth would have had to pull, and they separate.

This is the stiff gear's limit (no elastic wind-up): an elastic tooth contact k·(|δ| − b/2) stepped
at 1 ms either rings at a 50-300 Hz gear resonance inside the joint loops or, made stiff, goes
unstable against the contact layer's explicit coupling. The mode decisions happen before mj_step1
(``prepare``), where the joint armature (which enters M(q) in mj_step1) is set for the coming
step; the motor kernel (actuator.py) then applies τ_m (+ impulse) or integrates the free rotor.
"""

from dataclasses import dataclass

from numba import njit


@dataclass(frozen=True)
class BacklashParams:
    """Dead band b [rad] (total width) and reflected rotor inertia J_m = I_rotor·N² [kg·m²]."""

    width_rad: float
    rotor_inertia: float


@njit(cache=True)
def engage_or_separate(
    side: float, rotor_angle: float, rotor_speed: float, link_angle: float, link_speed: float,
    link_speed_prev: float, applied_prev: float, half_width: float, rotor_inertia: float, dt: float,
) -> tuple[float, float, float, float]:
    """The gear's mode for the coming step. side: 0 free, ±1 engaged (previous step); angles
    [rad], speeds [rad/s] at the start of the coming step, link_speed_prev at the start of the
    previous one, applied_prev: joint torque the motor applied over it [N·m]. Returns (side,
    rotor angle, rotor speed, impulse torque to add in the coming step [N·m])."""
    if side != 0.0:  # the rotor sat on the tooth at q + s·b/2 and moved with the link
        tooth_torque = applied_prev - rotor_inertia * (link_speed - link_speed_prev) / dt
        on_tooth = link_angle + side * half_width
        return (side if tooth_torque * side >= 0.0 else 0.0), on_tooth, link_speed, 0.0
    deflection = rotor_angle - link_angle
    if abs(deflection) < half_width:
        return 0.0, rotor_angle, rotor_speed, 0.0
    side = 1.0 if deflection > 0.0 else -1.0
    closing = max(side * (rotor_speed - link_speed), 0.0)
    return side, link_angle + side * half_width, link_speed, side * rotor_inertia * closing / dt

