"""Random faults: one fault of a kind with a random target and size, and the draws of a
scenario's ``faults_random`` table (N faults over a window of the run, from the run's seed).

Sizes per kind (SIZES): the value range and the duration range [s] of the fault, the duration
None where the fault lasts to the end of the run; a push lasts 0.1 s with a force in
``push_force_N`` towards a uniformly random direction; leg faults hit a random leg, an encoder
dropout a random joint. Fault campaigns (app/campaign/faults.py) draw one fault per run;
``faults_random`` cuts its window into slots of 60/per_minute s and draws one fault per slot,
starting in the slot's first half, its kind uniformly from ``kinds``, faults that would last to
the end lasting ``hold_s`` instead, so that one fault ends before the next begins. Its draws
come from their own stream of ``sim.seed`` (``default_rng([seed, STREAM])``): the same seed,
the same faults, and the run's own Generator (sensor noise, buses) is not touched.
"""

import numpy as np

from legsim.core.layout import QUADRUPED, RobotLayout

# kind -> (value range or None, duration range [s] or None: to the end of the run)
SIZES = {
    "leg_failure": (None, None),
    "motor_weakening": ((0.2, 0.6), None),  # torque factor
    "imu_failure": (None, (0.2, 1.0)),
    "sensor_freeze": (None, (0.05, 0.3)),
    "encoder_dropout": (None, (0.2, 1.0)),
    "can_loss": ((0.05, 0.3), None),  # message loss probability
    "bus_delay_spike": ((0.002, 0.02), (0.2, 1.0)),  # extra delay [s]
    "overheating": ((40.0, 120.0), None),  # winding temperature rise [K]
    "push": (None, (0.1, 0.1)),
}
PUSH_FORCE_N = (40.0, 200.0)
STREAM = 2  # faults_random's stream of the run's seed


def draw_fault(kind: str, at_s: float, rng: np.random.Generator, push_force_N: tuple[float, float] = PUSH_FORCE_N,
               hold_s: tuple[float, float] | None = None, layout: RobotLayout = QUADRUPED) -> dict:
    """One fault table of ``kind`` (core/config/faults.py's FaultConfig keys) starting at ``at_s`` [s];
    ``hold_s``: the duration range [s] of kinds that would otherwise last to the end (None: they do);
    a target leg or joint is drawn from the robot's ``layout``."""
    fault = {"kind": kind, "at_s": at_s}
    values, durations = SIZES[kind]
    if kind == "encoder_dropout":
        fault["joint"] = layout.joint_names[int(rng.integers(layout.n_joints))]
    elif kind in ("leg_failure", "motor_weakening", "overheating"):
        fault["leg"] = layout.legs[int(rng.integers(len(layout.legs)))]
    if values is not None:
        fault["value"] = float(rng.uniform(*values))
    durations = hold_s if durations is None else durations
    if durations is not None:
        fault["duration_s"] = float(rng.uniform(*durations))
    if kind == "push":
        fault["force_N"], fault["direction_deg"] = float(rng.uniform(*push_force_N)), float(rng.uniform(0.0, 360.0))
    return fault


def longest_duration_s(kinds: tuple[str, ...], hold_s: tuple[float, float]) -> float:
    """The longest a fault of ``kinds`` can last [s] when faults to the end last ``hold_s``."""
    return max((SIZES[k][1] or hold_s)[1] for k in kinds)


def random_faults(table, seed: int, run_end_s: float, layout: RobotLayout = QUADRUPED) -> list[dict]:
    """The fault tables of a ``faults_random`` table (core/config/faults.py's RandomFaultsConfig)
    for a run of seed ``seed`` ending at ``run_end_s`` [s] on a robot of ``layout``, in start
    order: one per whole slot of 60/per_minute s between start_s and end_s (or the run's end, if
    sooner)."""
    if table.per_minute <= 0:
        return []
    rng = np.random.default_rng([seed, STREAM])
    slot_s = 60.0 / table.per_minute
    end_s = run_end_s if table.end_s is None else min(table.end_s, run_end_s)
    faults = []
    for i in range(int(np.floor((end_s - table.start_s) / slot_s + 1e-9))):
        kind = table.kinds[int(rng.integers(len(table.kinds)))]
        at_s = round(table.start_s + slot_s * (i + 0.5 * float(rng.uniform())), 3)
        faults.append(draw_fault(kind, at_s, rng, table.push_force_N, table.hold_s, layout))
    return faults
