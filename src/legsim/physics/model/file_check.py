"""Read a robot file (URDF or MJCF) into the XML text MuJoCo compiles, with every problem found
up front as one clear line: a file that is missing (or a folder), not XML, not a robot, that
names a mesh that is not there (URDF meshes and MJCF <mesh file=...> assets), that writes a
number as nan or inf (MuJoCo would print warnings and carry on), or a URDF joint whose lower
limit is above its upper limit (MuJoCo's URDF import would silently drop the limits).

URDF meshes resolve relative to the file; ``package://NAME/rest`` resolves to ``DIR/rest`` through
``package_paths`` (NAME -> DIR). The rewritten URDF carries a ``<mujoco><compiler/></mujoco>``
element: keep mesh paths as written (strippath off), drop visual-only geoms (discardvisual), keep
fixed-joint links as bodies (fusestatic off: the foot links stay where the file put them) and leave
inertias for our own repair (balanceinertia off). Joint effort [N·m] and velocity [rad/s] limits
are read from the URDF ``<limit>``, or from an MJCF joint's actuatorfrcrange / actuator forcerange.
"""

import math
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

from legsim.core.errors import LegsimInputError

NAMED_OWNERS = ("link", "joint", "body")  # what a bad number's message names it by
SINGLE_JOINT_ELEMENTS = ("origin", "parent", "child", "axis", "limit", "dynamics", "calibration", "mimic",
                         "safety_controller")
NAME_KEYS = {"name", "link", "joint", "body", "mesh", "material", "class", "childclass", "filename", "file", "type"}
MUJOCO_COMPILER = {"strippath": "false", "discardvisual": "true", "fusestatic": "false", "balanceinertia": "false"}


@dataclass(frozen=True)
class RobotFile:
    """label: the path as given; kind: 'urdf' or 'mjcf'; text: the XML MuJoCo compiles; path: the
    file; effort_nm / velocity_rad_s: file joint name -> limit, where the file gives one."""

    label: str
    kind: str
    path: Path
    text: str
    effort_nm: dict[str, float] = field(default_factory=dict)
    velocity_rad_s: dict[str, float] = field(default_factory=dict)


def read_robot_file(source: str, package_paths: dict[str, str]) -> RobotFile:
    """Check and read ``source`` (.urdf or .xml); LegsimInputError on any problem."""
    path = Path(source)
    if path.is_dir():
        raise LegsimInputError(f"robot.source {source!r}: is a directory; expected a .urdf or an .xml (MJCF) file "
                               f"in it, or builtin:<name> (see legsim robots)")
    if path.suffix.lower() not in (".urdf", ".xml"):
        raise LegsimInputError(
            f"robot.source {source!r}: expected builtin:<name> (see legsim robots), a .urdf or an .xml (MJCF) file"
        )
    if not path.is_file():
        raise LegsimInputError(f"robot.source {source!r}: file not found")
    try:
        text = path.read_text(encoding="utf-8")
        root = ET.fromstring(text)
    except (OSError, UnicodeDecodeError) as err:
        raise LegsimInputError(f"{source}: cannot read robot file: {err}") from None
    except ET.ParseError as err:
        raise LegsimInputError(f"{source}: malformed XML: {err}") from None
    _check_numbers(source, root)
    if path.suffix.lower() == ".urdf":
        return _read_urdf(source, path, root, package_paths)
    if root.tag != "mujoco":
        raise LegsimInputError(f"{source}: an .xml robot must be MJCF (root element <mujoco>), found <{root.tag}>")
    _check_mjcf_meshes(source, path, root)
    return RobotFile(source, "mjcf", path, text, *_mjcf_limits(root))


def _check_mjcf_meshes(source: str, path: Path, root: ET.Element) -> None:
    """Every <mesh file=...> of an MJCF must exist (relative to meshdir, else assetdir, else the
    file's folder, as MuJoCo resolves it)."""
    compiler = root.find("compiler")
    folder = "" if compiler is None else compiler.get("meshdir", compiler.get("assetdir", ""))
    for mesh in root.iter("mesh"):
        name = mesh.get("file")
        if name is None:
            continue
        resolved = path.parent / folder / name
        if not resolved.is_file():
            raise LegsimInputError(f"{source}: mesh {mesh.get('name', '?')!r}: file {name!r} not found "
                                   f"(looked for {resolved})")


def _read_urdf(source: str, path: Path, root: ET.Element, package_paths: dict[str, str]) -> RobotFile:
    if root.tag != "robot":
        raise LegsimInputError(f"{source}: a URDF must have the root element <robot>, found <{root.tag}>")
    for link in root.iter("link"):
        for mesh in link.iter("mesh"):
            mesh.set("filename", str(_resolve_mesh(source, path, link.get("name", "?"), mesh, package_paths)))
    effort, velocity = {}, {}
    for joint in root.iter("joint"):
        _drop_repeated(source, joint)
        limit = joint.find("limit")
        name = joint.get("name", "")
        _check_limit_order(source, name, joint.get("type"), limit)
        for key, table in (("effort", effort), ("velocity", velocity)):
            value = _positive_float(limit.get(key) if limit is not None else None)
            if value is not None:
                table[name] = value
    for old in root.findall("mujoco"):
        root.remove(old)
    extension = ET.Element("mujoco")
    ET.SubElement(extension, "compiler", MUJOCO_COMPILER)
    root.insert(0, extension)
    return RobotFile(source, "urdf", path, ET.tostring(root, encoding="unicode"), effort, velocity)


def _check_numbers(source: str, root: ET.Element) -> None:
    """LegsimInputError naming the element, and the link, joint or body it is in, whose attribute
    holds nan or inf."""
    parent = {child: node for node in root.iter() for child in node}
    for element in root.iter():
        for key, value in element.attrib.items():
            if key in NAME_KEYS:
                continue
            if any(_not_finite(token) for token in value.replace(",", " ").split()):
                owner = element
                while owner is not None and owner.tag not in NAMED_OWNERS:
                    owner = parent.get(owner)
                where = "" if owner is None else f"{owner.tag} {owner.get('name', '?')!r}: "
                raise LegsimInputError(f"{source}: {where}<{element.tag} {key}={value!r}>: not a finite number")


def _not_finite(token: str) -> bool:
    try:
        return not math.isfinite(float(token))
    except ValueError:
        return False


def _drop_repeated(source: str, joint: ET.Element) -> None:
    """A URDF joint has at most one of each of its elements (urdfdom and pybullet read the first);
    identical repeats are dropped (MuJoCo's parser refuses them: spirit40newer.urdf repeats
    <axis>), differing ones are an error naming the joint."""
    for tag in SINGLE_JOINT_ELEMENTS:
        found = joint.findall(tag)
        if len(found) < 2:
            continue
        first, *repeats = found
        for repeat in repeats:
            if repeat.attrib != first.attrib or len(repeat):
                raise LegsimInputError(f"{source}: joint {joint.get('name', '?')!r} has {1 + len(repeats)} <{tag}> "
                                       f"elements that differ; a URDF joint has one")
            joint.remove(repeat)


def _check_limit_order(source: str, joint: str, kind: str | None, limit: ET.Element | None) -> None:
    """LegsimInputError when a revolute or prismatic joint's <limit> has lower > upper."""
    if limit is None or kind not in ("revolute", "prismatic"):
        return
    try:
        lower, upper = float(limit.get("lower", "0")), float(limit.get("upper", "0"))
    except ValueError:
        return  # MuJoCo's parser names the bad number
    if lower > upper:
        raise LegsimInputError(reversed_range(source, joint, lower, upper))


def reversed_range(label: str, joint: str, lower: float, upper: float) -> str:
    """The one line for a joint range whose lower end is above its upper end."""
    return f"{label}: joint {joint!r}: lower limit {lower:g} is above upper limit {upper:g}; expected lower <= upper"


def _resolve_mesh(source: str, path: Path, link: str, mesh: ET.Element, package_paths: dict[str, str]) -> Path:
    """The absolute path of a <mesh filename=...>; LegsimInputError naming a missing one."""
    name = mesh.get("filename", "")
    if name.startswith("package://"):
        package, _, rest = name.removeprefix("package://").partition("/")
        if package not in package_paths:
            raise LegsimInputError(
                f"{source}: link {link!r}: mesh {name!r} needs the folder of package {package!r}: "
                f"give --package-path {package}=DIR (or robot_file.package_paths)"
            )
        resolved = Path(package_paths[package]) / rest
    elif name.startswith("file://"):
        resolved = Path(name.removeprefix("file://"))
    else:
        resolved = path.parent / name
    if not name or not resolved.is_file():
        raise LegsimInputError(f"{source}: link {link!r}: mesh file {name!r} not found (looked for {resolved})")
    return resolved.resolve()


def _positive_float(text: str | None) -> float | None:
    try:
        value = float(text) if text is not None else None
    except ValueError:
        return None
    return value if value is not None and value > 0 else None


def _mjcf_limits(root: ET.Element) -> tuple[dict[str, float], dict[str, float]]:
    """Effort limits of an MJCF's joints: actuatorfrcrange, else the forcerange or ctrlrange of a
    motor on the joint (gear 1). MJCF has no joint velocity limit."""
    effort: dict[str, float] = {}
    for joint in root.iter("joint"):
        bound = _range_bound(joint.get("actuatorfrcrange"))
        if bound is not None:
            effort[joint.get("name", "")] = bound
    for actuator in root.iter():
        name = actuator.get("joint")
        if actuator.tag not in ("motor", "general") or name is None or name in effort:
            continue
        bound = _range_bound(actuator.get("forcerange")) or _range_bound(actuator.get("ctrlrange"))
        if bound is not None:
            effort[name] = bound * abs(float((actuator.get("gear") or "1").split()[0]))
    return effort, {}


def _range_bound(text: str | None) -> float | None:
    """'-33.5 33.5' -> 33.5 (the smaller magnitude of the two ends); None when unset or empty."""
    try:
        low, high = (float(v) for v in (text or "").split())
    except ValueError:
        return None
    bound = min(abs(low), abs(high))
    return bound if bound > 0 else None
