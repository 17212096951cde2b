"""A robot file as an MjSpec our loop can step: what MuJoCo's import leaves out is added here.

- A mass that is not a finite number, or negative, is an error naming the link (MuJoCo would
  print warnings, or compile a body of negative mass).
- Inertias MuJoCo rejects are repaired, each with a warning naming the link: principal moments
  that are not positive are raised to ``MIN_MOMENT``; moments violating the triangle inequality
  (I1 + I2 >= I3) get the two smaller ones raised by half the deficit each (the smallest change
  that makes the body physical); a link with joints but zero mass gets ``REPAIR_MASS_KG``.
- The build follows an ImportPlan (robots/imported/description.py): the trunk's contents turn into legsim's
  trunk frame (x forward, z up; robots/imported/trunk_frame.py) inside a frame, and the root link gets a
  free joint ``root``; the 12 leg joints are renamed to our layout (``FL_abad`` ...), turned to
  our sign and zero (axis flipped, ``ref`` and range set: robots/imported/leg_convention.py), carry the
  motors' reflected rotor inertia as armature, and get torque actuators of the same names (the
  file's own actuators are removed: our DC motors drive them).
- Each foot link gets a site ``<leg>_foot`` at the foot centre the plan gives; the foot's own
  geoms stop colliding, because foot-ground contact is the contact layer's job; every other
  collision geom collides with the ground through MuJoCo's contacts.
"""

from dataclasses import dataclass

import mujoco
import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_NAMES, LEGS
from legsim.physics.model.build import (
    GROUND_CONAFFINITY,
    GROUND_CONTYPE,
    ROBOT_CONAFFINITY,
    ROBOT_CONTYPE,
    new_spec_options,
)
from legsim.physics.model.geom_bounds import body_boxes
from legsim.physics.model.file_check import RobotFile, reversed_range
from legsim.physics.model.mujoco_log import route_mujoco_warnings
from legsim.physics.terrain.surfaces import Terrain
from legsim.physics.terrain.geoms import add_ground
from legsim.robots.imported.description import ImportPlan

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
    """The file's MjSpec with its inertias repaired, and one warning per repaired link;
    LegsimInputError for a mass that is not a finite number or negative, or a joint range whose
    lower end is above its upper end."""
    route_mujoco_warnings()  # MuJoCo's parser warns too: into logging, never into MUJOCO_LOG.TXT
    try:
        if robot.kind == "urdf":
            spec = mujoco.MjSpec.from_string(robot.text)
        else:
            spec = mujoco.MjSpec.from_file(str(robot.path))
        spec.compiler.balanceinertia = False
    except ValueError as err:
        raise LegsimInputError(f"{robot.label}: MuJoCo cannot read it: {_first_line(err)}") from None
    check_masses_and_ranges(spec, robot.label)
    return spec, repair_inertias(spec, robot.label)


def check_masses_and_ranges(spec: mujoco.MjSpec, label: str) -> None:
    """LegsimInputError naming the link or joint: a mass or inertia that is not finite, a
    negative mass, a limited joint whose range is reversed."""
    for body in spec.bodies:
        if body is spec.worldbody:
            continue
        moments = np.concatenate([body.inertia, [v for v in body.fullinertia if not np.isnan(v)]
                                  if np.isfinite(body.fullinertia[0]) else []])
        if not np.isfinite(body.mass) or not np.all(np.isfinite(moments)):
            raise LegsimInputError(f"{label}: link {body.name!r}: mass {body.mass:g} kg, inertia {_fmt(moments)}: "
                                   f"not a finite number")
        if body.mass < 0:
            raise LegsimInputError(f"{label}: link {body.name!r}: negative mass {body.mass:g} kg; a mass must be >= 0")
    for joint in spec.joints:
        limited = joint.limited != mujoco.mjtLimited.mjLIMITED_FALSE
        if joint.type == HINGE and limited and joint.range[0] > joint.range[1]:
            raise LegsimInputError(reversed_range(label, joint.name, *joint.range))


def repair_inertias(spec: mujoco.MjSpec, label: str) -> list[str]:
    """Fix in place what MuJoCo would reject; returns a warning per link, naming it and the change.
    Moments that are not positive (a file that gives only masses: pybullet's laikago.urdf) become
    those of a solid box of the link's mass filling the bounds of its collision geometry, about
    the file's centre of mass (MIN_MOMENT each for a link without collision geometry)."""
    warnings, unknown = [], []
    for body in spec.bodies:
        if body is spec.worldbody:
            continue
        if body.mass <= 0 and len(body.joints) > 0:
            warnings.append(f"link {body.name!r}: zero mass on a moving link, set to {REPAIR_MASS_KG:g} kg "
                            f"with inertia {MIN_MOMENT:g} kg·m²")
            body.mass = REPAIR_MASS_KG
            _set_moments(body, np.full(3, MIN_MOMENT))
            continue
        if body.mass <= 0:
            continue
        moments, axes = _principal(body)
        if moments.min() <= 0:
            unknown.append((body, moments))
            _set_moments(body, np.full(3, MIN_MOMENT))  # compiles; the box below replaces it
            continue
        fixed = balanced_moments(moments)
        if not np.allclose(fixed, moments, rtol=0, atol=0):
            warnings.append(f"link {body.name!r}: principal inertia {_fmt(moments)} kg·m² violates the triangle "
                            f"inequality, repaired to {_fmt(fixed)}")
            full = axes @ np.diag(fixed) @ axes.T
            body.fullinertia = [full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]]
    boxes = body_boxes(compile_spec(spec.copy(), label)) if unknown else {}
    for body, moments in unknown:
        size = boxes.get(body.name)
        fixed = np.full(3, MIN_MOMENT) if size is None else balanced_moments(_box_moments(body.mass, size))
        how = (f"a solid box of its {body.mass:g} kg filling its collision geometry's bounds "
               f"({' × '.join(f'{v:.3g}' for v in size)} m)" if size is not None else "it has no collision geometry")
        warnings.append(f"link {body.name!r}: principal inertia {_fmt(moments)} kg·m² is not positive, repaired to "
                        f"{_fmt(fixed)} ({how})")
        _set_moments(body, fixed)
    return warnings


def _set_moments(body, moments: np.ndarray) -> None:
    """Give a spec body these principal moments [kg·m²] along its own axes."""
    body.fullinertia, body.inertia, body.iquat = [np.nan] * 6, list(moments), [1.0, 0.0, 0.0, 0.0]
    body.explicitinertial = True


def _box_moments(mass: float, size: np.ndarray) -> np.ndarray:
    """Principal moments [kg·m²] of a solid box of ``mass`` [kg] and extents ``size`` (3,) [m]:
    I_x = m (b² + c²) / 12 and the like."""
    sq = np.asarray(size, dtype=float) ** 2
    return mass / 12.0 * np.array([sq[1] + sq[2], sq[0] + sq[2], sq[0] + sq[1]])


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


def leaf_link(spec: mujoco.MjSpec, link: str) -> str:
    """The link at the end of the jointless links below ``link`` (followed to the end; of several
    children the one carrying a sphere, else the last), or ``link`` itself."""
    body = spec.body(link)
    while True:
        children = [c for c in body.bodies if not c.joints]
        if not children:
            return body.name
        body = children[-1] if len(children) == 1 else _foot_like_body(children)


def _foot_like_body(bodies):
    """Of several fixed child links, the one carrying a sphere (a foot), else the last."""
    with_sphere = [b for b in bodies if any(g.type == SPHERE for g in b.geoms)]
    return (with_sphere or bodies)[-1]


def build_imported_spec(robot: RobotFile, plan: ImportPlan, physics_dt: float, terrain: Terrain,
                        armature: float) -> mujoco.MjSpec:
    """The file's robot on our terrain, built as ``plan`` says (module docstring)."""
    spec, _ = load_spec(robot)
    tree = joint_tree(spec, robot.label)
    for actuator in list(spec.actuators):
        spec.delete(actuator)
    for geom in list(spec.worldbody.geoms):  # a file's own floor: ours replaces it
        spec.delete(geom)
    new_spec_options(spec, physics_dt)
    add_ground(spec, terrain, GROUND_CONTYPE, GROUND_CONAFFINITY)
    trunk = spec.body(tree.trunk)
    turn_trunk(trunk, plan.trunk_rot)
    if not trunk.joints:
        trunk.add_freejoint(name="root")
    trunk.pos, trunk.quat = [0.0, 0.0, 0.5], [1.0, 0.0, 0.0, 0.0]
    if tree.trunk != "trunk" and spec.body("trunk") is None:
        trunk.name = "trunk"
    for body in spec.bodies:
        for geom in body.geoms:
            if geom.contype or geom.conaffinity:
                geom.contype, geom.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
    for i, leg in enumerate(LEGS):
        foot = spec.body(plan.feet[leg])
        for geom in foot.geoms:
            geom.contype, geom.conaffinity = 0, 0
        foot.add_site(name=f"{leg}_foot", pos=plan.foot_pos_link[i])
    conv = plan.convention
    for i, ours in enumerate(JOINT_NAMES):
        joint = spec.joint(plan.mapping[ours])
        joint.name, joint.armature = ours, armature
        joint.axis = conv.sign[i] * np.asarray(joint.axis, dtype=float)
        joint.ref = conv.zero[i]
        limited = bool(np.isfinite(conv.lower[i]) and np.isfinite(conv.upper[i]))
        joint.limited = mujoco.mjtLimited.mjLIMITED_TRUE if limited else mujoco.mjtLimited.mjLIMITED_FALSE
        if limited:
            joint.range = [conv.lower[i], conv.upper[i]]
        actuator = spec.add_actuator(name=ours, target=ours, trntype=mujoco.mjtTrn.mjTRN_JOINT)
        actuator.set_to_motor()
    return spec


def turn_trunk(trunk, rot: np.ndarray) -> None:
    """Express the trunk link in legsim's trunk frame, v_legsim = rot·v_file: everything on it
    (links, geoms, sites, frames ...) moves into a frame turned by ``rot``, and its inertia turns."""
    if np.allclose(rot, np.eye(3)):
        return
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, np.ascontiguousarray(rot, dtype=float).reshape(-1))
    top = [e for kind in ("bodies", "geoms", "sites", "cameras", "lights", "frames") for e in getattr(trunk, kind)
           if e.frame is None]
    frame = trunk.add_frame(quat=quat)
    for element in top:
        element.set_frame(frame)
    trunk.ipos = rot @ np.asarray(trunk.ipos, dtype=float)
    if np.all(np.isfinite(trunk.fullinertia)):
        moments, axes = _principal(trunk)
        full = rot @ axes @ np.diag(moments) @ axes.T @ rot.T
        trunk.fullinertia = [full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2]]
    else:
        turned = np.empty(4)
        mujoco.mju_mulQuat(turned, quat, np.asarray(trunk.iquat, dtype=float))
        trunk.iquat = turned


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
