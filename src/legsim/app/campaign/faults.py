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

from legsim.app.plots import campaign as plots
from legsim.core.config.faults import FAULT_KINDS, applicable_kinds, fault_inapplicable
from legsim.core.errors import LegsimInputError
from legsim.core.config.fault_draws import draw_fault
from legsim.core.layout import QUADRUPED, RobotLayout

FAULT_WINDOW = (0.2, 0.6)  # faults start between these fractions of the run duration
CONFIDENCE = 0.95
FAILED = ("error", "diverged")


def parse_kinds(text: str | None, option: str = "--kinds", cfg=None) -> list[str]:
    """``a,b,...`` of FAULT_KINDS (None: all of them that act on ``cfg``'s run, every one without
    a cfg); ``option`` names the flag in the error, a kind that would not act on ``cfg`` is one."""
    if text is None:
        return list(FAULT_KINDS) if cfg is None else applicable_kinds(cfg)
    kinds = [k.strip() for k in text.split(",") if k.strip()]
    bad = [k for k in kinds if k not in FAULT_KINDS]
    if bad or not kinds or len(set(kinds)) != len(kinds):
        raise LegsimInputError(f"{option} {text!r}: expected distinct fault kinds from {', '.join(FAULT_KINDS)}")
    for kind in kinds if cfg is not None else ():
        why = fault_inapplicable(kind, cfg)
        if why:
            raise LegsimInputError(f"{option}: a {kind} fault {why}")
    return kinds


def random_fault(kind: str, duration_s: float, rng: np.random.Generator, layout: RobotLayout = QUADRUPED) -> dict:
    """One fault table of ``kind`` (core/config/faults.py's FaultConfig keys) for a run of
    ``duration_s``: its start uniform in FAULT_WINDOW, target (of the robot's ``layout``) and
    size as core/config/fault_draws.py draws them."""
    return draw_fault(kind, round(float(rng.uniform(*FAULT_WINDOW)) * duration_s, 3), rng, layout=layout)


def fault_lists(kinds: list[str], seeds: list[int], duration_s: float, base_seed: int,
                layout: RobotLayout = QUADRUPED) -> list[list[dict]]:
    """Per run (kind-major, then seed), its single-fault list on a robot of ``layout``."""
    return [[random_fault(kind, duration_s, np.random.default_rng([base_seed, FAULT_KINDS.index(kind), i]), layout)]
            for kind in kinds for i in range(len(seeds))]


def wilson_interval(survived: int, runs: int) -> tuple[float, float]:
    """The Wilson score interval of survived/runs at CONFIDENCE (scipy's binomtest)."""
    ci = binomtest(survived, runs).proportion_ci(confidence_level=CONFIDENCE, method="wilson")
    return float(ci.low), float(ci.high)


def survival_table(rows: list[dict], keys: tuple[str, ...] = ("fault.kind",)) -> list[dict]:
    """Per cell (each distinct value of the ``keys`` columns, e.g. the fault kind): the keys'
    values, runs (not failed), survived, failed, survival rate and its interval, sorted worst
    first (lowest rate, then lowest upper bound); cells without a counted run last."""
    table = []
    for cell in dict.fromkeys(tuple(r.get(k) for k in keys) for r in rows):
        group = [r for r in rows if tuple(r.get(k) for k in keys) == cell]
        counted = [r for r in group if r["status"] not in FAILED]
        survived = sum(r["status"] == "ok" for r in counted)
        entry = dict(zip(keys, cell)) | {"runs": len(counted), "survived": survived, "failed": len(group) - len(counted)}
        if counted:
            low, high = wilson_interval(survived, len(counted))
            entry |= {"survival": survived / len(counted), "ci_low": low, "ci_high": high}
        table.append(entry)
    rated = sorted((t for t in table if "survival" in t), key=lambda t: (t["survival"], t["ci_high"]))
    return rated + [t for t in table if "survival" not in t]


def worst_line(table: list[dict], keys: tuple[str, ...], what: str, mark: str = "**") -> str | None:
    """The sentence naming the worst ``what`` (a fault, a cell) of a ``survival_table``, its name
    between ``mark`` (Markdown bold); None without a counted run."""
    rated = [t for t in table if "survival" in t]
    if not rated:
        return None
    worst = rated[0]
    if worst["survival"] == 1.0:
        return f"Every counted run survived its fault: no worst {what}."
    return (f"Worst {what}: {mark}{' × '.join(str(worst[k]) for k in keys)}{mark} (survival {worst['survival']:.0%}, "
            f"{CONFIDENCE:.0%} interval {worst['ci_low']:.0%} to {worst['ci_high']:.0%}).")


def survival_lines(table: list[dict], keys: tuple[str, ...], headers: tuple[str, ...], what: str) -> list[str]:
    """Markdown: the worst ``what`` named, then the table of ``survival_table`` entries with one
    column per key (titled ``headers``)."""
    worst = worst_line(table, keys, what)
    columns = [*headers, "runs", "survived", "survival", "95 % interval", "failed runs"]
    lines = ([worst, ""] if worst else []) + ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for t in table:
        rate = f"{t['survival']:.1%}" if "survival" in t else "—"
        interval = f"{t['ci_low']:.1%} – {t['ci_high']:.1%}" if "survival" in t else "—"
        cells = [*(str(t[k]) for k in keys), str(t["runs"]), str(t["survived"]), rate, interval, str(t["failed"])]
        lines.append("| " + " | ".join(cells) + " |")
    return lines + [""]


def faults_section(folder: Path, rows: list[dict]) -> list[str]:
    """The survival table, the worst fault named, and the survival plot."""
    table = survival_table(rows)
    lines = [f"## Survival per fault ({CONFIDENCE:.0%} Wilson intervals)", "",
             *survival_lines(table, ("fault.kind",), ("fault",), "fault")]
    rated = [t for t in table if "survival" in t]
    if rated:
        plots.survival_by_fault(folder / "plots" / "survival.png", rated)
        lines += ["![survival per fault](plots/survival.png)", ""]
    return lines
