"""The biped's joints for ``legsim analyze joint --robot biped``: joint names, the nominal joint
model (inertias: the diagonal of M at the standing pose, i.e. each joint moving alone with the
torso held, plus the reflected rotor inertia) and the config whose ``motor`` carries the biped's
electrical lag τ_e = L/R (biped.inductance / biped.resistance)."""

from legsim.core.biped_layout import BIPED_JOINT_KINDS, BIPED_JOINT_NAMES, BIPED_LEGS
from legsim.core.config import Config
from legsim.core.errors import LegsimInputError
from legsim.sim.biped_assemble import assemble_biped
from legsim.sim.controllers import JointModel

KIND_ALIASES = {"hip": "hip_pitch", "ankle": "ankle_pitch"}


def biped_joint_index(joint: str) -> int:
    """Index (0..11) of a biped joint name (``R_knee``) or of the left joint of a kind (``hip``
    = hip_pitch, ``knee``, ``ankle`` = ankle_pitch, or any kind name)."""
    kind = KIND_ALIASES.get(joint, joint)
    name = f"{BIPED_LEGS[0]}_{kind}" if kind in BIPED_JOINT_KINDS else joint
    if name not in BIPED_JOINT_NAMES:
        raise LegsimInputError(
            f"unknown biped joint {joint!r}: give hip, knee, ankle, a kind ({', '.join(BIPED_JOINT_KINDS)}) "
            "or a name such as L_hip_pitch"
        )
    return BIPED_JOINT_NAMES.index(name)


def biped_joint_setup(cfg: Config) -> tuple[Config, JointModel, tuple[str, ...]]:
    """(cfg with the biped's motor R and L, the biped's JointModel, its joint names)."""
    b = cfg.biped
    motor = cfg.motor.model_copy(update={"resistance": b.resistance, "inductance": b.inductance})
    cfg = cfg.model_copy(update={"motor": motor})
    return cfg, assemble_biped(cfg).joint_model, BIPED_JOINT_NAMES
