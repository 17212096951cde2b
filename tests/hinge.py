"""A one-link test rig: a vertical hinge (gravity off) carrying 1 kg at 0.1 m, so the link's
inertia about the axis is J_l = 1e-3 + 1·0.1² = 0.011 kg·m² (plus any armature), with a motor
actuator on the joint. Euler integration at the given step."""

import mujoco

LINK_INERTIA = 1e-3 + 1.0 * 0.1**2  # [kg·m²] about the hinge axis, without armature


def hinge_spec(dt: float, armature: float = 0.0) -> tuple[mujoco.MjSpec, mujoco.MjsJoint]:
    """(spec, its joint ``j``) of the rig at time step dt [s] with joint armature [kg·m²]."""
    spec = mujoco.MjSpec()
    spec.option.timestep = dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.gravity = [0.0, 0.0, 0.0]
    link = spec.worldbody.add_body(name="link")
    link.explicitinertial = True
    link.mass, link.ipos, link.inertia = 1.0, [0.1, 0.0, 0.0], [1e-4, 1e-3, 1e-3]
    joint = link.add_joint(name="j", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 0.0, 1.0], armature=armature)
    spec.add_actuator(name="j", target="j", trntype=mujoco.mjtTrn.mjTRN_JOINT).set_to_motor()
    return spec, joint
