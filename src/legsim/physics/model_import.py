"""A robot file as an MjSpec our loop can step: what MuJoCo's import leaves out is added here.

- Inertias MuJoCo rejects are repaired, each with a warning naming the link: principal moments
  that are not positive are raised to ``MIN_MOMENT``; moments violating the triangle inequality
  (I1 + I2 >= I3) get the two smaller ones raised by half the deficit each (the smallest change
  that makes the body physical); a link with joints but no mass gets ``REPAIR_MASS_KG``.
- The root link (the trunk) gets a free joint ``root``; the 12 leg joints are renamed to our
  layout (``FL_abad`` ...), carry the motors' reflected rotor inertia as armature, and get torque
  actuators of the same names (the file's own actuators are removed: our DC motors drive them).
- Each foot link gets a site ``<leg>_foot`` at the foot centre (its collision sphere, else its
  origin); the foot's own geoms stop colliding, because foot-ground contact is the contact
  layer's job; every other collision geom collides with the ground through MuJoCo's contacts.
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.build import (
    GROUND_CONAFFINITY,
    GROUND_CONTYPE,
    ROBOT_CONAFFINITY,
    ROBOT_CONTYPE,
    new_spec_options,
)
from legsim.physics.model_file import RobotFile
from legsim.physics.terrain import Terrain
from legsim.physics.terrain_geoms import add_ground

MIN_MOMENT = 1e-6  # [kg·m²] smallest principal moment a repaired link gets
REPAIR_MASS_KG = 0.01  # [kg] mass given to a moving link that has none
HINGE = mujoco.mjtJoint.mjJNT_HINGE
FREE = mujoco.mjtJoint.mjJNT_FREE
SPHERE = mujoco.mjtGeom.mjGEOM_SPHERE


@dataclass(frozen=True)
class JointTree:
    """trunk: the root link's name; parents: revolute joint -> nearest revolute joint above it
    (None under the trunk), in file order; body_of: joint -> its link."""

    trunk: str
    parents: dict[str, str | None]
    body_of: dict[str, str]


def load_spec(robot: RobotFile) -> tuple[mujoco.MjSpec, list[str]]:
    """The file's MjSpec with its inertias repaired, and one warning per repaired link."""
    try:
        if robot.kind == "urdf":
            spec = mujoco.MjSpec.from_string(robot.text)
        else:
            spec = mujoco.MjSpec.from_file(str(robot.path))
        spec.compiler.balanceinertia = False
    except ValueError as err:
        raise LegsimInputError(f"{robot.label}: MuJoCo cannot read it: {_first_line(err)}") from None
    return spec, repair_inertias(spec)


def repair_inertias(spec: mujoco.MjSpec) -> list[str]:
    """Fix in place what MuJoCo would reject; returns a warning per link, naming it and the change."""
    warnings = []
    for body in spec.bodies:
        if body.name == "world" or body is spec.worldbody:
            continue
        if body.mass <= 0 and len(body.joints) > 0:
            warnings.append(f"link {body.name!r}: zero mass on a moving link, set to {REPAIR_MASS_KG:g} kg "
                            f"with inertia {MIN_MOMENT:g} kg·m²")
            body.mass, body.fullinertia = REPAIR_MASS_KG, [np.nan] * 6
            body.inertia, body.explicitinertial = [MIN_MOMENT] * 3, True
            continue
        if body.mass <= 0:
            continue
        moments, axes = _principal(body)
        fixed = balanced_moments(moments)
        if not np.allclose(fixed, moments, rtol=0, atol=0):
            warnings.append(f"link {body.name!r}: principal inertia {_fmt(moments)} kg·m² "
                            f"{'violates the triangle inequality' if moments.min() > 0 else 'is not positive'}, "
                            f"repaired to {_fmt(fixed)}")
            full = axes @ np.diag(fixed) @ axes.T
            body.fullinertia = [full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]]
    return warnings


def balanced_moments(moments: np.ndarray) -> np.ndarray:
    """(3,) principal moments [kg·m²] made physical: each >= MIN_MOMENT, and the two smaller ones
    raised by half the deficit d = I3 − I1 − I2 (> 0) each, so that I1 + I2 >= I3 holds."""
    out = np.maximum(np.asarray(moments, dtype=float), MIN_MOMENT)
    order = np.argsort(out)
    deficit = out[order[2]] - out[order[0]] - out[order[1]]
    if deficit > 0:
        out[order[:2]] += 0.5 * deficit * (1 + 1e-9) + 1e-12
    return out


def _principal(body) -> tuple[np.ndarray, np.ndarray]:
    """Principal moments (3,) and axes (3, 3) of a spec body's inertia (full or diagonal)."""
    full = np.asarray(body.fullinertia, dtype=float)
    if np.all(np.isfinite(full)):
        xx, yy, zz, xy, xz, yz = full
        moments, axes = np.linalg.eigh(np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]]))
        return moments, axes
    return np.asarray(body.inertia, dtype=float).copy(), np.eye(3)


def joint_tree(spec: mujoco.MjSpec, label: str) -> JointTree:
    """The revolute joints of the robot's tree; LegsimInputError for other moving joints."""
    roots = [b for b in spec.worldbody.bodies]
    if len(roots) != 1:
        names = ", ".join(b.name for b in roots) or "none"
        raise LegsimInputError(f"{label}: expected one root link (the trunk) under the world, found: {names}")
    trunk = roots[0]
    parents: dict[str, str | None] = {}
    body_of: dict[str, str] = {}

    def visit(body, above: str | None) -> None:
        for joint in body.joints:
            if joint.type == FREE and body is trunk:
                continue
            if joint.type != HINGE:
                raise LegsimInputError(f"{label}: joint {joint.name!r} is not revolute: legs must be revolute joints")
            parents[joint.name], body_of[joint.name] = above, body.name
            above = joint.name
        for child in body.bodies:
            visit(child, above)

    for child in trunk.bodies:
        visit(child, None)
    if trunk.joints and any(j.type != FREE for j in trunk.joints):
        raise LegsimInputError(f"{label}: the root link {trunk.name!r} has joints other than a free joint")
    return JointTree(trunk.name, parents, body_of)


def foot_links(spec: mujoco.MjSpec, tree: JointTree, mapping: dict[str, str], feet: dict[str, str],
               label: str) -> dict[str, str]:
    """Leg -> foot link: robot_file.feet, else the leaf link below the knee (the first child
    chain without joints, followed to its end), else the knee's own link."""
    out = {}
    for leg in LEGS:
        if leg in feet:
            if spec.body(feet[leg]) is None:
                raise LegsimInputError(f"{label}: robot_file.feet.{leg} = {feet[leg]!r}: no such link")
            out[leg] = feet[leg]
            continue
        body = spec.body(tree.body_of[mapping[f"{leg}_knee"]])
        while True:
            children = [c for c in body.bodies if not c.joints]
            if not children:
                break
            body = children[-1] if len(children) == 1 else _foot_like_body(children)
        out[leg] = body.name
    return out


def _foot_like_body(bodies):
    """Of several fixed child links, the one carrying a sphere (a foot), else the last."""
    with_sphere = [b for b in bodies if any(g.type == SPHERE for g in b.geoms)]
    return (with_sphere or bodies)[-1]


def foot_point(spec: mujoco.MjSpec, link: str, default_radius: float) -> tuple[np.ndarray, float]:
    """Foot centre in the link frame (3,) [m] and radius [m]: the link's largest collision
    sphere, else the link origin with ``default_radius``."""
    spheres = [g for g in spec.body(link).geoms if g.type == SPHERE and (g.contype or g.conaffinity)]
    if not spheres:
        return np.zeros(3), default_radius
    geom = max(spheres, key=lambda g: g.size[0])
    return np.array(geom.pos, dtype=float), float(geom.size[0])


def build_imported_spec(robot: RobotFile, mapping: dict[str, str], feet: dict[str, str], physics_dt: float,
                        terrain: Terrain, armature: float, default_radius: float) -> tuple[mujoco.MjSpec, np.ndarray]:
    """The file's robot on our terrain, ready for the Plant (see the module docstring).
    Returns the spec and the (4,) foot radii [m]."""
    spec, _ = load_spec(robot)
    tree = joint_tree(spec, robot.label)
    links = foot_links(spec, tree, mapping, feet, robot.label)
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for geom in list(spec.worldbody.geoms):  # a file's own floor: ours replaces it
        spec.delete(geom)
    new_spec_options(spec, physics_dt)
    add_ground(spec, terrain, GROUND_CONTYPE, GROUND_CONAFFINITY)
    trunk = spec.body(tree.trunk)
    if not trunk.joints:
        trunk.add_freejoint(name="root")
    trunk.pos = [0.0, 0.0, 0.5]
    if tree.trunk != "trunk" and spec.body("trunk") is None:
        trunk.name = "trunk"
    for body in spec.bodies:
        for geom in body.geoms:
            if geom.contype or geom.conaffinity:
                geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    radii = np.zeros(len(LEGS))
    for i, leg in enumerate(LEGS):
        centre, radii[i] = foot_point(spec, links[leg], default_radius)
        for geom in spec.body(links[leg]).geoms:
            geom.contype, geom.conaffinity = 0, 0
        spec.body(links[leg]).add_site(name=f"{leg}_foot", pos=centre)
    for ours in JOINT_NAMES:
        joint = spec.joint(mapping[ours])
        joint.name, joint.armature = ours, armature
        if joint.limited == mujoco.mjtLimited.mjLIMITED_AUTO and joint.range[0] < joint.range[1]:
            joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        actuator = spec.add_actuator(name=ours, target=ours, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_motor()
    return spec, radii


def compile_spec(spec: mujoco.MjSpec, label: str) -> mujoco.MjModel:
    """Compile, turning MuJoCo's complaint into one line naming the file."""
    try:
        return spec.compile()
    except ValueError as err:
        raise LegsimInputError(f"{label}: MuJoCo cannot compile it: {_first_line(err)}") from None


def _first_line(err: Exception) -> str:
    lines = [line.strip() for line in str(err).splitlines() if line.strip()]
    return "; ".join(lines[:2]) if lines else type(err).__name__


def _fmt(values: np.ndarray) -> str:
    return "(" + ", ".join(f"{v:.3g}" for v in values) + ")"


@dataclass(frozen=True)
class ZeroPose:
    """The robot at q = 0 with the trunk frame at the world origin, trunk frame throughout:
    anchor_b, axis_b (12, 3) joint positions [m] and unit axes in JOINT_NAMES order; foot_b (4, 3)
    foot centres [m]; q_lower, q_upper (12,) joint ranges [rad] (±inf when unlimited); link_mass
    link name -> mass [kg]; total_mass [kg]."""

    anchor_b: np.ndarray
    axis_b: np.ndarray
    foot_b: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    link_mass: dict[str, float]
    total_mass: float


def zero_pose(model: mujoco.MjModel) -> ZeroPose:
    """Measure a built model (build_imported_spec) at q = 0."""
    data = mujoco.MjData(model)
    data.qpos[:] = 0.0
    data.qpos[3] = 1.0  # the free joint: trunk frame = world frame
    mujoco.mj_kinematics(model, data)
    ids = [model.joint(name).id for name in JOINT_NAMES]
    sites = [model.site(f"{leg}_foot").id for leg in LEGS]
    limited = model.jnt_limited[ids].astype(bool)
    q_lower = np.where(limited, model.jnt_range[ids, 0], -np.inf)
    q_upper = np.where(limited, model.jnt_range[ids, 1], np.inf)
    masses = {model.body(b).name: float(model.body_mass[b]) for b in range(1, model.nbody)}
    return ZeroPose(data.xanchor[ids].copy(), data.xaxis[ids].copy(), data.site_xpos[sites].copy(), q_lower,
                    q_upper, masses, float(model.body_subtreemass[0]))
