"""Build MuJoCo models in code (MjSpec): the parametric quadruped on a terrain.

Collision groups: the ground (plane, stair boxes or hfield: physics/terrain/geoms.py) collides with the trunk, abad links, thighs and shanks through
MuJoCo's own contacts (contype 2 / conaffinity 1 against the ground's 1 / 2); legs do not collide
with each other; the feet are visual only, because foot-ground contact is the contact layer's job.
Each foot centre carries a site ``<leg>_foot``.
"""

import mujoco
import numpy as np

from legsim.core.constants import GRAVITY
from legsim.core.layout import JOINT_KINDS, LEGS
from legsim.physics.terrain.surfaces import Terrain
from legsim.physics.terrain.geoms import add_ground
from legsim.robots.quadruped import LinkMass, QuadrupedDescription

ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
GROUND_CONTYPE, GROUND_CONAFFINITY = 1, 2
JOINT_AXES = {"abad": (1.0, 0.0, 0.0), "hip": (0.0, 1.0, 0.0), "knee": (0.0, 1.0, 0.0)}
TRUNK_RGBA = (0.25, 0.35, 0.55, 1.0)
LEG_RGBA = (0.75, 0.75, 0.78, 1.0)
FOOT_RGBA = (0.1, 0.1, 0.1, 1.0)


def new_spec(physics_dt: float, terrain: Terrain) -> mujoco.MjSpec:
    """An empty world with gravity, the Euler integrator at ``physics_dt`` [s] and the ground."""
    spec = mujoco.MjSpec()
    spec.compiler.degree = False  # joint ranges are in radians
    new_spec_options(spec, physics_dt)
    add_ground(spec, terrain, GROUND_CONTYPE, GROUND_CONAFFINITY)
    return spec


def new_spec_options(spec: mujoco.MjSpec, physics_dt: float) -> None:
    """Our solver options on any spec (also an imported robot's): Euler at ``physics_dt`` [s],
    gravity, no silent auto-reset; and a light."""
    spec.option.timestep = physics_dt
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_EULER
    spec.option.gravity = [0.0, 0.0, -GRAVITY]
    # a blow-up must stop the run with a message, not restart it silently from the initial pose
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET
    spec.worldbody.add_light(pos=[0.0, 0.0, 3.0], dir=[0.0, 0.0, -1.0])


def add_inertial(body, link: LinkMass, mirror_y: bool = False) -> None:
    """Set a body's mass, centre of mass and diagonal inertia explicitly (not from geoms)."""
    com = link.com * np.array([1.0, -1.0 if mirror_y else 1.0, 1.0])
    body.explicitinertial = True
    body.mass = link.mass
    body.ipos = com
    body.iquat = [1.0, 0.0, 0.0, 0.0]
    body.inertia = link.inertia


def _collision_geom(body, **kwargs):
    geom = body.add_geom(**kwargs)
    geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    geom.mass = 0.0  # inertia is explicit
    return geom


def build_quadruped_spec(
    desc: QuadrupedDescription, physics_dt: float, terrain: Terrain, fixed_base: bool = False
) -> mujoco.MjSpec:
    """MjSpec of the quadruped: trunk on a free joint ``root`` (or welded to the world 0.5 m up
    when ``fixed_base``), 12 hinge joints with torque actuators of the same names."""
    spec = new_spec(physics_dt, terrain)
    trunk = spec.worldbody.add_body(name="trunk", pos=[0.0, 0.0, 0.5])
    if not fixed_base:
        trunk.add_freejoint(name="root")
    add_inertial(trunk, desc.trunk)
    _collision_geom(trunk, name="trunk", type=mujoco.mjtGeom.mjGEOM_BOX, size=desc.body_size / 2, rgba=TRUNK_RGBA)
    for leg_index, leg in enumerate(LEGS):
        _add_leg(spec, trunk, desc, leg_index, leg)
    return spec


def _add_leg(spec, trunk, desc: QuadrupedDescription, i: int, leg: str) -> None:
    geo = desc.legs
    side = geo.side[i]
    r_abad, r_thigh, r_shank = desc.link_radius
    abad = trunk.add_body(name=f"{leg}_abad_link", pos=geo.hip_pos_b[i])
    add_inertial(abad, desc.abad_link, mirror_y=side < 0)
    _collision_geom(
        abad,
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        fromto=[0.0, 0.0, 0.0, 0.0, side * geo.abad_offset, 0.0],
        size=[r_abad, 0.0, 0.0],
        rgba=LEG_RGBA,
    )
    thigh = abad.add_body(name=f"{leg}_thigh", pos=[0.0, side * geo.abad_offset, 0.0])
    add_inertial(thigh, desc.thigh)
    _collision_geom(
        thigh,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, 0.0, 0.0, 0.0, -geo.thigh_length],
        size=[r_thigh, 0.0, 0.0],
        rgba=LEG_RGBA,
    )
    shank = thigh.add_body(name=f"{leg}_shank", pos=[0.0, 0.0, -geo.thigh_length])
    add_inertial(shank, desc.shank)
    _collision_geom(
        shank,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, 0.0, 0.0, 0.0, -(geo.shank_length - geo.foot_radius)],
        size=[r_shank, 0.0, 0.0],
        rgba=LEG_RGBA,
    )
    foot = shank.add_geom(
        name=f"{leg}_foot",
        type=mujoco.mjtGeom.mjGEOM_SPHERE,
        pos=[0.0, 0.0, -geo.shank_length],
        size=[geo.foot_radius, 0.0, 0.0],
        rgba=FOOT_RGBA,
    )
    foot.contype, foot.conaffinity, foot.mass = 0, 0, 0.0
    shank.add_site(name=f"{leg}_foot", pos=[0.0, 0.0, -geo.shank_length])
    for kind, body, j in zip(JOINT_KINDS, (abad, thigh, shank), range(3)):
        name = f"{leg}_{kind}"
        body.add_joint(
            name=name,
            type=mujoco.mjtJoint.mjJNT_HINGE,
            axis=JOINT_AXES[kind],
            range=[geo.q_lower[i, j], geo.q_upper[i, j]],
            limited=mujoco.mjtLimited.mjLIMITED_TRUE,
            armature=desc.armature,
        )
        actuator = spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_motor()
