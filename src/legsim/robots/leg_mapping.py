"""Map a robot file's joints onto the FL, FR, RL, RR × (abad, hip, knee) layout.

The kinematic tree decides the joint kind: each leg is a chain of three revolute joints from the
trunk to a leaf, in the order abad, hip, knee. The joint names decide the leg: the first name
token (or the first two) says which leg, in the common conventions: ``FR_hip_joint`` /
``FR_thigh_joint`` / ``FR_calf_joint`` (Unitree), ``lf_haa`` / ``lf_hfe`` / ``lf_kfe`` (ANYmal:
left-front, h = hind), ``front_left_hip``, ``FL_abad``. ``robot_file.joint_map`` maps any joint
explicitly (our name -> the file's name) and wins over the names.
"""

import re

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
EXPECTED = (
    "4 legs of 3 revolute joints each (abad, hip, knee from the trunk out), named by leg like "
    "FR_hip_joint / lf_haa / FL_abad, or mapped in robot_file.joint_map"
)


def leg_of(joint_name: str) -> str | None:
    """'FR_thigh_joint' -> 'FR', 'lf_haa' -> 'FL', 'front_left_knee' -> 'FL'; None if no leg token."""
    tokens = [t for t in re.split(r"[^a-z0-9]+", joint_name.lower()) if t]
    for candidate in (tokens[:1], tokens[:2]):
        leg = LEG_TOKENS.get("".join(candidate))
        if leg is not None:
            return leg
    return None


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


def map_legs(parents: dict[str, str | None], joint_map: dict[str, str], source: str) -> dict[str, str]:
    """Our joint name (JOINT_NAMES) -> the file's joint name, or LegsimInputError listing the
    joints found and the mapping expected. ``source`` names the file in the message."""
    found = ", ".join(parents) or "none"
    unknown = sorted(set(joint_map.values()) - set(parents))
    if unknown:
        raise LegsimInputError(
            f"{source}: robot_file.joint_map names joints that are not revolute joints of the file: "
            f"{', '.join(unknown)}; revolute joints found: {found}"
        )
    mapping = dict(joint_map)
    taken = set(joint_map.values())
    legs: dict[str, list[str]] = {}
    for chain in leaf_chains(parents):
        free = [j for j in chain if j not in taken]
        if not free:
            continue
        named = {leg_of(j) for j in free} - {None}
        if len(named) != 1:
            raise LegsimInputError(
                f"{source}: cannot tell which leg the joints {', '.join(free)} belong to; joints found: {found}; "
                f"expected {EXPECTED}"
            )
        legs.setdefault(named.pop(), []).extend(free)
    for leg, joints in legs.items():
        missing = [f"{leg}_{kind}" for kind in JOINT_KINDS if f"{leg}_{kind}" not in mapping]
        if len(joints) != len(missing):
            raise LegsimInputError(
                f"{source}: leg {leg} has {len(joints)} unmapped revolute joints ({', '.join(joints)}) for "
                f"{len(missing)} places ({', '.join(missing) or 'none'}); expected {EXPECTED}"
            )
        mapping.update(zip(missing, joints))
    absent = [leg for leg in LEGS if not all(f"{leg}_{k}" in mapping for k in JOINT_KINDS)]
    if absent:
        have = [leg for leg in LEGS if leg not in absent]
        raise LegsimInputError(
            f"{source}: found {len(have)} legs ({', '.join(have) or 'none'}), missing {', '.join(absent)}; "
            f"joints found: {found}; expected {EXPECTED}"
        )
    return {name: mapping[name] for name in JOINT_NAMES}
