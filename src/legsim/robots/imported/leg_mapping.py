"""Map a robot file's joints onto the FL, FR, RL, RR × (abad, hip, knee) layout by geometry.

The kinematic tree gives the legs: the chains of revolute joints from the trunk to a leaf, and a
chain's joints are abad, hip, knee in that order from the trunk out. Where a chain's first joint
sits on the trunk at the written pose (in legsim's trunk frame, robots/imported/trunk_frame.py) gives its
leg: front or rear of the middle of the hips along x, left or right of it along y. Joint names
are not needed (``8``, ``j0``, ``joint3`` work); when they do name a leg (``FR_hip_joint``,
``lf_haa``, ``front_left_knee``, ``torso_to_abduct_hr_j``: h = hind = rear) they only confirm:
where they name another leg than the position says, the position wins and a warning names both
(a mislabelled or mirrored file is likelier than geometry that lies; robot_file.joint_map fixes
either). ``robot_file.joint_map`` (our name -> the file's name) wins over both; joints it leaves
out keep the leg and place the geometry gives them.
"""

import re

import numpy as np

from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_KINDS, JOINT_NAMES, LEGS

LEG_TOKENS = {
    "fl": "FL", "lf": "FL", "frontleft": "FL", "leftfront": "FL",
    "fr": "FR", "rf": "FR", "frontright": "FR", "rightfront": "FR",
    "rl": "RL", "lr": "RL", "hl": "RL", "lh": "RL", "bl": "RL", "lb": "RL",
    "rearleft": "RL", "hindleft": "RL", "backleft": "RL", "leftrear": "RL", "lefthind": "RL", "leftback": "RL",
    "rr": "RR", "rh": "RR", "hr": "RR", "br": "RR", "rb": "RR",
    "rearright": "RR", "hindright": "RR", "backright": "RR", "rightrear": "RR", "righthind": "RR", "rightback": "RR",
}
MIN_OFFSET_M = 1e-3  # [m] a hip this close to the middle along x or y cannot be told front/rear, left/right
EXPECTED = (
    "4 legs of 3 revolute joints each (abad, hip, knee from the trunk out), the legs told apart by where they "
    "leave the trunk; or map them in robot_file.joint_map"
)


def leg_of(joint_name: str) -> str | None:
    """The leg a joint name names, from any of its word tokens or two neighbouring ones:
    'FR_thigh_joint' -> 'FR', 'lf_haa' -> 'FL', 'front_left_knee' -> 'FL', 'torso_to_abduct_hr_j'
    -> 'RR'; None when it names no leg or several."""
    tokens = re.findall(r"[a-z]+|[0-9]+", joint_name.lower())
    words = tokens + ["".join(pair) for pair in zip(tokens, tokens[1:])]
    legs = {LEG_TOKENS[w] for w in words if w in LEG_TOKENS}
    return legs.pop() if len(legs) == 1 else None


def leaf_chains(parents: dict[str, str | None]) -> list[list[str]]:
    """parents: revolute joint -> the nearest revolute joint above it (None under the trunk), in
    file order. Returns every chain from the trunk to a leaf joint, trunk side first."""
    has_child = {p for p in parents.values() if p is not None}
    chains = []
    for joint in parents:
        if joint in has_child:
            continue
        chain = [joint]
        while parents[chain[-1]] is not None:
            chain.append(parents[chain[-1]])
        chains.append(chain[::-1])
    return chains


def map_legs(chains: list[list[str]], hips_b: np.ndarray, joint_map: dict[str, str],
             source: str) -> tuple[dict[str, str], list[str]]:
    """Our joint name (JOINT_NAMES) -> the file's joint name, and warnings (names that contradict
    the positions). chains: leaf_chains; hips_b (n, 3): each chain's first joint anchor in
    legsim's trunk frame [m]; ``source`` names the file in the messages (LegsimInputError)."""
    found = ", ".join(j for chain in chains for j in chain) or "none"
    unknown = sorted(set(joint_map.values()) - {j for chain in chains for j in chain})
    if unknown:
        raise LegsimInputError(
            f"{source}: robot_file.joint_map names joints that are not revolute joints of the file: "
            f"{', '.join(unknown)}; revolute joints found: {found}"
        )
    if set(joint_map) == set(JOINT_NAMES):
        mapping, warnings = {name: joint_map[name] for name in JOINT_NAMES}, []
    else:
        legs = classify_chains(chains, hips_b, source)
        by_geometry = {f"{leg}_{kind}": joint for leg, chain in zip(legs, chains)
                       for kind, joint in zip(JOINT_KINDS, chain)}
        mapping = _override(by_geometry, joint_map, source)
        mapped = set(joint_map.values())
        warnings = [w for leg, chain in zip(legs, chains)
                    if not mapped & set(chain) and (w := _name_warning(leg, chain))]
    for leg in LEGS:
        joints = [mapping[f"{leg}_{kind}"] for kind in JOINT_KINDS]
        if joints not in [chain[:len(JOINT_KINDS)] for chain in chains]:
            raise LegsimInputError(
                f"{source}: robot_file.joint_map gives leg {leg} the joints {', '.join(joints)}, which are not the "
                f"first three of one chain from the trunk out (abad, hip, knee); chains found: "
                f"{'; '.join(', '.join(chain) for chain in chains)}"
            )
    return mapping, warnings


def classify_chains(chains: list[list[str]], hips_b: np.ndarray, source: str) -> list[str]:
    """The leg of each chain from its first joint's position (module docstring); LegsimInputError
    unless there are four chains of three joints, one in each quarter of the trunk."""
    hips_b = np.asarray(hips_b, dtype=float).reshape(-1, 3)
    middle = 0.5 * (hips_b.min(axis=0) + hips_b.max(axis=0)) if len(hips_b) else np.zeros(3)
    offset = hips_b[:, :2] - middle[:2]
    legs = [("F" if dx > 0 else "R") + ("L" if dy > 0 else "R") for dx, dy in offset]
    unclear = [chain[0] for chain, off in zip(chains, offset) if np.abs(off).min() < MIN_OFFSET_M]
    where = "; ".join(f"{chain[0]} at {_xy(hip)}" for chain, hip in zip(chains, hips_b))
    joints = ", ".join(j for chain in chains for j in chain) or "none"
    if len(chains) > len(LEGS):
        per_leg = {legs.count(leg) for leg in LEGS}
        pairs = (f", {per_leg.pop()} in each quarter of the trunk: a leg driven by several motors through a closed "
                 f"linkage (like the Minitaur's) is not a serial leg" if len(per_leg) == 1 and 0 not in per_leg else "")
        raise LegsimInputError(f"{source}: found {len(chains)} chains of revolute joints leaving the trunk{pairs} "
                               f"({where}); expected {EXPECTED}")
    if unclear or len(set(legs)) != len(legs):
        raise LegsimInputError(
            f"{source}: cannot tell the legs apart by where they leave the trunk (x forward, y left, relative to "
            f"the middle of the hips): {where}; expected {EXPECTED}"
        )
    if len(chains) < len(LEGS):
        missing = [leg for leg in LEGS if leg not in legs]
        raise LegsimInputError(f"{source}: found {len(chains)} legs ({', '.join(legs) or 'none'}), missing "
                               f"{', '.join(missing)}; joints found: {joints}; expected {EXPECTED}")
    for leg, chain in zip(legs, chains):
        if len(chain) != len(JOINT_KINDS):
            lacks = "a leg with no knee, " if len(chain) < len(JOINT_KINDS) else ""
            raise LegsimInputError(
                f"{source}: leg {leg} has {len(chain)} revolute joints ({', '.join(chain)}): {lacks}expected 3 "
                f"from the trunk out (abad, hip, knee); map the legs in robot_file.joint_map if the file has more"
            )
    return legs


def _override(by_geometry: dict[str, str], joint_map: dict[str, str], source: str) -> dict[str, str]:
    """by_geometry with joint_map's entries put in; a joint that joint_map moved leaves its place
    to the one joint of the same kind that is left over (else LegsimInputError)."""
    mapping = dict(joint_map)
    for name in JOINT_NAMES:
        if name not in mapping and by_geometry[name] not in joint_map.values():
            mapping[name] = by_geometry[name]
    kind_of = {joint: name.split("_")[1] for name, joint in by_geometry.items()}
    left = [j for j in by_geometry.values() if j not in mapping.values()]
    for name in [n for n in JOINT_NAMES if n not in mapping]:
        same_kind = [j for j in left if kind_of[j] == name.split("_")[1]]
        if len(same_kind) != 1:
            raise LegsimInputError(
                f"{source}: robot_file.joint_map leaves {name} without a joint (joints left over: "
                f"{', '.join(left) or 'none'}); map {name} too"
            )
        mapping[name] = same_kind[0]
        left.remove(same_kind[0])
    return {name: mapping[name] for name in JOINT_NAMES}


def _name_warning(leg: str, chain: list[str]) -> str:
    """A warning when the chain's joint names agree on another leg than its position; else ''."""
    named = {leg_of(j) for j in chain} - {None}
    if len(named) != 1 or named == {leg}:
        return ""
    return (f"joints {', '.join(chain)}: the names say leg {named.pop()}, their position on the trunk says {leg}; "
            f"mapped by position (robot_file.joint_map overrides)")


def _xy(point: np.ndarray) -> str:
    return f"x = {point[0]:+.3f}, y = {point[1]:+.3f} m"
