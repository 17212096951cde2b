"""What each scheduled fault does to the run while it is active (realism/faults.py holds the
schedule). Every effect is undone when a fault with a duration ends.

- leg_failure: the leg's motors deliver no torque (a driver fault, reported by the driver): the
  robot lies down in a controlled way (``control.safety.leg_failure_response``).
- motor_weakening: the motors' torque scaled by ``value``.
- imu_failure: the gyro outputs noise (seed 002 §5.3); sensor_freeze: every sensor holds its
  last reading; encoder_dropout: the encoders of the target hold their last reading.
- can_loss: the joint-state and command buses lose ``value`` of their messages.
- bus_delay_spike: ``value`` seconds of extra delay on every bus.
- overheating: the target's windings ``value`` kelvin hotter (higher resistance, lower torque
  at the voltage limit; the thermal model warns above its rating).
- push: a horizontal force ``force_N`` at the trunk centre towards ``direction_deg``.
"""

import numpy as np


def fault_joints(spec, layout) -> np.ndarray:
    """(n_joints,) bool: the joints a fault's leg or joint names, in the robot's layout."""
    return layout.joints_of(spec.leg, spec.joint)


def push_force_w(force_N: float, direction_deg: float) -> np.ndarray:
    """(3,) world force [N] of a push: horizontal, towards direction_deg (0 = +x, 90 = +y)."""
    angle = np.deg2rad(direction_deg)
    return force_N * np.array([np.cos(angle), np.sin(angle), 0.0])


def apply_fault(loop, record, active: bool, t_s: float) -> None:
    """Start (active) or end a fault's effect, through the public methods of the loop, its robot
    side and its plant."""
    spec, robot, plant = record.spec, loop.robot, loop.plant
    joints = fault_joints(spec, loop.layout)
    kind = spec.kind
    if kind == "leg_failure":
        loop.scale_motors(joints, 0.0 if active else 1.0)
        if active:
            loop.leg_failed(t_s, joints)
    elif kind == "motor_weakening":
        loop.scale_motors(joints, spec.value if active else 1.0)
    elif kind == "imu_failure":
        robot.set_imu_failed(active)
    elif kind == "sensor_freeze":
        robot.set_frozen(active)
    elif kind == "encoder_dropout":
        if active:
            robot.start_dropout(joints)
        else:
            robot.end_dropout(joints)
    elif kind == "can_loss":
        for bus in (robot.joint_bus, robot.command_bus):
            bus.set_loss(spec.value if active else bus.configured_loss_prob)
    elif kind == "bus_delay_spike":
        for bus in robot.buses():
            bus.set_extra_delay(spec.value if active else 0.0)
    elif kind == "overheating":
        plant.heat_windings(joints, spec.value if active else -spec.value)
    elif kind == "push":
        plant.set_trunk_force(push_force_w(spec.force_N, spec.direction_deg) if active else np.zeros(3))
