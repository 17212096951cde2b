"""Fault-injection campaigns: every fault kind (or those chosen) × N seeds, one random fault per run,
and the survival rate of each kind with its Wilson 95 % interval.

Each run replaces the scenario's own faults by one fault that starts at a uniformly random time in
FAULT_WINDOW (fractions of the run's duration), on a random leg or joint, with a random size;
pushes have a random direction. A run *survives* when it ends without falling; runs that failed
(raised, diverged, over their time limit) are counted apart and not in the rate. The fault of
(kind, seed i) is drawn from its own generator ``default_rng([base seed, kind index, i])``, so a
campaign is reproducible and a subset of kinds draws the same faults.
"""

from pathlib import Path

import numpy as np
from scipy.stats import binomtest

from legsim.app import campaign_plots as plots
from legsim.core.config_faults import FAULT_KINDS
from legsim.core.errors import LegsimInputError
from legsim.core.layout import JOINT_NAMES, LEGS

FAULT_WINDOW = (0.2, 0.6)  # faults start between these fractions of the run duration
CONFIDENCE = 0.95
FAILED = ("error", "diverged")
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


def parse_kinds(text: str | None) -> list[str]:
    """``a,b,...`` of FAULT_KINDS (None: all of them)."""
    if text is None:
        return list(FAULT_KINDS)
    kinds = [k.strip() for k in text.split(",") if k.strip()]
    bad = [k for k in kinds if k not in FAULT_KINDS]
    if bad or not kinds or len(set(kinds)) != len(kinds):
        raise LegsimInputError(f"--kinds {text!r}: expected distinct fault kinds from {', '.join(FAULT_KINDS)}")
    return kinds


def random_fault(kind: str, duration_s: float, rng: np.random.Generator) -> dict:
    """One fault table of ``kind`` (config_faults.FaultConfig keys) for a run of ``duration_s``."""
    fault = {"kind": kind, "at_s": round(float(rng.uniform(*FAULT_WINDOW)) * duration_s, 3)}
    values, durations = SIZES[kind]
    if kind == "encoder_dropout":
        fault["joint"] = JOINT_NAMES[int(rng.integers(len(JOINT_NAMES)))]
    elif kind in ("leg_failure", "motor_weakening", "overheating"):
        fault["leg"] = LEGS[int(rng.integers(len(LEGS)))]
    if values is not None:
        fault["value"] = float(rng.uniform(*values))
    if durations is not None:
        fault["duration_s"] = float(rng.uniform(*durations))
    if kind == "push":
        fault["force_N"], fault["direction_deg"] = float(rng.uniform(*PUSH_FORCE_N)), float(rng.uniform(0.0, 360.0))
    return fault


def fault_lists(kinds: list[str], seeds: list[int], duration_s: float, base_seed: int) -> list[list[dict]]:
    """Per run (kind-major, then seed), its single-fault list."""
    return [[random_fault(kind, duration_s, np.random.default_rng([base_seed, FAULT_KINDS.index(kind), i]))]
            for kind in kinds for i in range(len(seeds))]


def wilson_interval(survived: int, runs: int) -> tuple[float, float]:
    """The Wilson score interval of survived/runs at CONFIDENCE (scipy's binomtest)."""
    ci = binomtest(survived, runs).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return float(ci.low), float(ci.high)


def survival_table(rows: list[dict]) -> list[dict]:
    """Per fault kind: runs (not failed), survived, failed, survival rate and its interval,
    sorted worst first (lowest rate, then lowest upper bound)."""
    table = []
    for kind in dict.fromkeys(r["fault.kind"] for r in rows):
        group = [r for r in rows if r["fault.kind"] == kind]
        counted = [r for r in group if r["status"] not in FAILED]
        survived = sum(r["status"] == "ok" for r in counted)
        entry = {"kind": kind, "runs": len(counted), "survived": survived, "failed": len(group) - len(counted)}
        if counted:
            low, high = wilson_interval(survived, len(counted))
            entry |= {"survival": survived / len(counted), "ci_low": low, "ci_high": high}
        table.append(entry)
    rated = sorted((t for t in table if "survival" in t), key=lambda t: (t["survival"], t["ci_high"]))
    return rated + [t for t in table if "survival" not in t]


def faults_section(folder: Path, rows: list[dict]) -> list[str]:
    """The survival table, the worst fault named, and the survival plot."""
    table = survival_table(rows)
    rated = [t for t in table if "survival" in t]
    lines = [f"## Survival per fault ({CONFIDENCE:.0%} Wilson intervals)", ""]
    if rated and rated[0]["survival"] == 1.0:
        lines += ["Every counted run survived its fault: no worst fault.", ""]
    elif rated:
        worst = rated[0]
        lines += [f"Worst fault: **{worst['kind']}** (survival {worst['survival']:.0%}, "
                  f"{CONFIDENCE:.0%} interval {worst['ci_low']:.0%} to {worst['ci_high']:.0%}).", ""]
    lines += ["| fault | runs | survived | survival | 95 % interval | failed runs |", "|---|---|---|---|---|---|"]
    for t in table:
        rate = f"{t['survival']:.1%}" if "survival" in t else "—"
        interval = f"{t['ci_low']:.1%} – {t['ci_high']:.1%}" if "survival" in t else "—"
        lines.append(f"| {t['kind']} | {t['runs']} | {t['survived']} | {rate} | {interval} | {t['failed']} |")
    lines.append("")
    if rated:
        plots.survival_by_fault(folder / "plots" / "survival.png", rated)
        lines += ["![survival per fault](plots/survival.png)", ""]
    return lines
