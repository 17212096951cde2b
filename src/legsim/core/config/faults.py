"""Scheduled faults and pushes (`faults = [...]` in a scenario), validated per kind.

    faults = [
      { at_s = 3.0, kind = "leg_failure", leg = "RL" },
      { at_s = 4.0, kind = "can_loss", value = 0.1 },
      { at_s = 5.0, kind = "push", force_N = 60.0, direction_deg = 90.0, duration_s = 0.1 },
    ]

and random ones drawn from the run's seed (`faults_random`, core/config/fault_draws.py):

    [faults_random]
    per_minute = 10.0                        # one fault in each 6 s slot of the window
    kinds = ["push", "imu_failure", "can_loss"]
    start_s = 5.0                            # the window: start_s to end_s (unset: the run's end)
    push_force_N = [40.0, 100.0]
"""

from typing import Literal

from pydantic import model_validator

from legsim.core.config.base import Num, Range, Section, field
from legsim.core.config.fault_draws import PUSH_FORCE_N, longest_duration_s
from legsim.core.layout import RobotLayout

FAULT_KINDS = (
    "leg_failure", "motor_weakening", "imu_failure", "sensor_freeze", "encoder_dropout", "can_loss",
    "bus_delay_spike", "overheating", "push",
)
# what `value` means for each kind (None: not used) and the range it must lie in
VALUE_MEANING = {
    "motor_weakening": ("torque factor of the motors", 0.0, 1.0),
    "can_loss": ("message loss probability of the CAN buses", 0.0, 1.0),
    "bus_delay_spike": ("extra transport delay [s] on every bus", 0.0, 1.0),
    "overheating": ("winding temperature rise [K]", 0.0, 300.0),
}
NEEDS_TARGET = ("leg_failure", "motor_weakening", "encoder_dropout", "overheating")


class FaultConfig(Section):
    at_s: Num = field(0.0, "s", "when the fault starts", ge=0)
    kind: Literal[FAULT_KINDS] = field("push", "-", "what fails: " + ", ".join(FAULT_KINDS))
    duration_s: Num | None = field(None, "s", "how long it lasts; unset: to the end of the run", gt=0)
    leg: str | None = field(None, "-", "leg it affects (leg_failure, motor_weakening, ...): FL, FR, RL, RR; the biped's L, R")
    joint: str | None = field(None, "-", "single joint it affects instead of a whole leg, e.g. FL_knee, L_ankle_pitch")
    value: Num | None = field(None, "-", "size of the fault: " + "; ".join(f"{k}: {v[0]}" for k, v in VALUE_MEANING.items()))
    force_N: Num = field(0.0, "N", "push: force magnitude on the trunk centre", ge=0, le=1e4)
    direction_deg: Num = field(90.0, "deg", "push: direction in the horizontal plane, 0 = +x (forward), 90 = +y (left)")

    @model_validator(mode="after")
    def _fields_of_kind(self):
        if self.kind in NEEDS_TARGET and self.leg is None and self.joint is None:
            raise ValueError(f"a {self.kind} fault needs leg or joint")
        if self.kind in VALUE_MEANING:
            meaning, low, high = VALUE_MEANING[self.kind]
            if self.value is None or not low <= self.value <= high:
                raise ValueError(f"a {self.kind} fault needs value = {meaning} in [{low:g}, {high:g}], got {self.value}")
        if self.kind == "push" and (self.force_N <= 0 or self.duration_s is None):
            raise ValueError("a push needs force_N > 0 and duration_s (e.g. 0.1)")
        return self


RECOVERABLE_KINDS = tuple(k for k in FAULT_KINDS if k != "leg_failure")  # a failed leg lies the robot down


class RandomFaultsConfig(Section):
    per_minute: Num = field(0.0, "1/min", "random faults drawn from sim.seed: one per slot of 60/per_minute s "
                            "of the window, starting in its first half; 0: none", ge=0, le=6000)
    kinds: tuple[Literal[FAULT_KINDS], ...] = field(RECOVERABLE_KINDS, "-", "kinds drawn from, uniformly")
    start_s: Num = field(2.0, "s", "start of the window the faults start in", ge=0)
    end_s: Num | None = field(None, "s", "end of the window; unset: the end of the run", gt=0)
    hold_s: Range = field((0.2, 2.0), "s", "duration range of kinds that would last to the end of the run "
                          "(motor_weakening, can_loss, overheating, leg_failure)")
    push_force_N: Range = field(PUSH_FORCE_N, "N", "push force range (0.1 s pushes, random direction)")

    @model_validator(mode="after")
    def _ranges(self):
        if not self.kinds or len(set(self.kinds)) != len(self.kinds):
            raise ValueError(f"faults_random.kinds = {list(self.kinds)}: expected distinct kinds from "
                             f"{', '.join(FAULT_KINDS)}")
        for name, (low, high) in (("hold_s", self.hold_s), ("push_force_N", self.push_force_N)):
            if not 0 < low <= high:
                raise ValueError(f"faults_random.{name} = {[low, high]} must be [low, high] with 0 < low <= high")
        if self.end_s is not None and self.end_s <= self.start_s:
            raise ValueError(f"faults_random.end_s = {self.end_s:g} s must be after start_s = {self.start_s:g} s")
        longest_s = longest_duration_s(self.kinds, self.hold_s)
        if self.per_minute > 0 and longest_s > 30.0 / self.per_minute:
            raise ValueError(
                f"faults_random.per_minute = {self.per_minute:g} leaves {30.0 / self.per_minute:.3g} s per fault, less "
                f"than the longest fault ({longest_s:g} s): fewer faults per minute or a shorter hold_s"
            )
        return self


def check_fault_target(fault: FaultConfig, layout: RobotLayout, where: str) -> None:
    """ValueError when ``fault`` names a leg or joint the robot of ``layout`` does not have."""
    if fault.leg is not None and fault.leg not in layout.legs:
        raise ValueError(f"{where}.leg = {fault.leg!r}: the {layout.name} has the legs {', '.join(layout.legs)}")
    if fault.joint is not None and fault.joint not in layout.joint_names:
        raise ValueError(f"{where}.joint = {fault.joint!r}: the {layout.name}'s joints are "
                         f"{', '.join(layout.joint_names)}")


def fault_inapplicable(kind: str, cfg) -> str | None:
    """Why a fault of ``kind`` would not act on the run ``cfg`` (a Config), or None when it does:
    each kind needs the model it acts on."""
    b = cfg.buses
    command_buses = b.enabled and (b.joint_state.enabled or b.command.enabled)
    any_bus = b.enabled and (b.imu.enabled or b.joint_state.enabled or b.command.enabled)
    if kind == "can_loss" and not command_buses:
        return ("acts on the joint-state and command buses, which are off (buses.enabled, "
                "buses.joint_state.enabled, buses.command.enabled)")
    if kind == "bus_delay_spike" and not any_bus:
        return "acts on the buses, which are all off (buses.enabled, buses.<name>.enabled)"
    if kind == "imu_failure" and cfg.estimation.estimator == "ground_truth":
        return 'acts on the IMU the estimator reads; estimation.estimator = "ground_truth" reads none'
    if kind == "overheating" and not cfg.actuator.thermal.enabled:
        return "acts on the winding temperature: actuator.thermal.enabled is false"
    return None


def applicable_kinds(cfg) -> list[str]:
    """The fault kinds that act on the run ``cfg``, in FAULT_KINDS order."""
    return [kind for kind in FAULT_KINDS if fault_inapplicable(kind, cfg) is None]
