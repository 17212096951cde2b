"""The joints a run's overview panels follow (the replay's joint tracking, the controller
comparison's overlays): the first leg's hip pitch and knee, the joints that swing a leg fore and aft
(the quadruped's FL_hip and FL_knee, the biped's L_hip_pitch and L_knee)."""

from legsim.core.layout import RobotLayout

SWING_KINDS = ("hip", "hip_pitch", "knee")  # the joint kinds, of every layout, that pitch a leg


def tracked_joints(layout: RobotLayout) -> tuple[str, ...]:
    """The first leg's joints of the SWING_KINDS, from the trunk out."""
    return tuple(f"{layout.legs[0]}_{kind}" for kind in layout.joint_kinds if kind in SWING_KINDS)
