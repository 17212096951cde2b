"""Put an outside source in the loop's place for the joint commands or the joint references (the
bridge, an FMU, a Gymnasium policy, a replayed robot log): ``external_torques`` and
``external_references`` swap the rig's controller or planner before the Loop is made and return
the handle the outside writes into between ``Loop.advance`` calls."""

from legsim.control.external import ExternalTorques
from legsim.sim.controllers import make_safety_monitor
from legsim.sim.rig import Rig
from legsim.task.external import ExternalReferences


def external_torques(rig: Rig) -> ExternalTorques:
    """The rig's joint controller becomes an ExternalTorques (inside the safety monitor when
    control.safety.enabled: its stop still acts on the outside's commands)."""
    torques = ExternalTorques(rig.joint_model.torque_limit, rig.cfg.sim.control_dt)
    rig.controller = make_safety_monitor(rig.cfg, rig.joint_model, torques) if rig.cfg.control.safety.enabled else torques
    return torques


def external_references(rig: Rig) -> ExternalReferences:
    """The rig's planner becomes an ExternalReferences, starting at the standing pose's joints;
    the scenario's joint controller tracks what the outside writes."""
    references = ExternalReferences(rig.qpos0[rig.plant.qpos_idx], len(rig.robot.layout.legs))
    rig.planner = references
    return references
