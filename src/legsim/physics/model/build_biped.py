"""MjSpec of the biped (robots/biped.py) on a terrain.

Torso on a free joint ``root`` (body ``trunk``, so the plant's pushes and the fall check find it),
twelve hinge joints with torque actuators of the same names (core/biped_layout.py), four contact
sites per sole corner ``<leg>_foot_<corner>`` for the contact layer. The torso and the shanks collide
with the ground through MuJoCo's contacts (a fall); the feet are visual, since foot-ground contact is
the contact layer's job.
"""

import mujoco
import numpy as np

from legsim.core.biped_geometry import BIPED_JOINT_AXES, CORNERS
from legsim.core.layout import BIPED
from legsim.physics.model.build import FOOT_RGBA, LEG_RGBA, TRUNK_RGBA, _collision_geom, add_inertial, new_spec
from legsim.physics.terrain.surfaces import Terrain
from legsim.robots.biped import TORSO_BOX_LIFT, BipedDescription

STAND_HEIGHT = 0.4  # [m] torso origin at build time (the loop sets the initial pose)


def build_biped_spec(desc: BipedDescription, physics_dt: float, terrain: Terrain) -> mujoco.MjSpec:
    spec = new_spec(physics_dt, terrain)
    torso = spec.worldbody.add_body(name="trunk", pos=[0.0, 0.0, STAND_HEIGHT])
    torso.add_freejoint(name="root")
    add_inertial(torso, desc.torso)
    _collision_geom(torso, name="trunk", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0.0, 0.0, TORSO_BOX_LIFT],
                    size=desc.torso_size / 2, rgba=TRUNK_RGBA)
    for i, leg in enumerate(BIPED.legs):
        _add_leg(spec, torso, desc, i, leg)
    return spec


def _add_leg(spec, torso, desc: BipedDescription, i: int, leg: str) -> None:
    g = desc.legs
    links = (desc.hip_yaw_link, desc.hip_roll_link, desc.thigh, desc.shank, desc.ankle_link, desc.foot)
    offsets = ([0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, -g.thigh_length],
               [0.0, 0.0, -g.shank_length], [0.0, 0.0, 0.0])
    parent, pos = torso, g.hip_pos_b[i]
    for j, (kind, link) in enumerate(zip(BIPED.joint_kinds, links)):
        body = parent.add_body(name=f"{leg}_{kind}_link", pos=pos if j == 0 else offsets[j])
        add_inertial(body, link)
        name = f"{leg}_{kind}"
        axis = np.zeros(3)
        axis[BIPED_JOINT_AXES[kind]] = 1.0
        body.add_joint(name=name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis, range=[g.q_lower[i, j], g.q_upper[i, j]],
                       limited=mujoco.mjtLimited.mjLIMITED_TRUE, armature=desc.armature)
        spec.add_actuator(name=name, target=name, trntype=mujoco.mjtTrn.mjTRN_JOINT).set_to_motor()
        parent = body
        if kind in ("hip_pitch", "knee"):
            length = g.thigh_length if kind == "hip_pitch" else g.shank_length
            geom = _collision_geom(body, type=mujoco.mjtGeom.mjGEOM_CAPSULE, fromto=[0, 0, 0, 0, 0, -length],
                                   size=[desc.link_radius * 0.6, 0, 0], rgba=LEG_RGBA)
            if kind == "hip_pitch":
                geom.contype = geom.conaffinity = 0  # the thighs never touch the ground before the torso does
    sole = parent.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, pos=[0.0, 0.0, -g.ankle_height + 0.005],
                           size=[g.foot_length / 2, g.foot_width / 2, 0.005], rgba=FOOT_RGBA)
    sole.contype, sole.conaffinity, sole.mass = 0, 0, 0.0
    for corner, point in zip(CORNERS, desc.sole_corners()):
        parent.add_site(name=f"{leg}_foot_{corner}", pos=point)
