"""``legsim study delay-compensation``: the plain PID and each ``control.delay_compensation`` on a
scenario's buses (seed 003 §6.2's slow CAN, `slow_bus`, by default), measured two ways:

1. the linear joint loop (``legsim analyze joint``, the compensation part of the analysed
   controller) of the hip and the knee with the plant delayed by the buses' mean delay (the mean
   age of their data, rounded to control steps: what the compensations are told) and by their
   worst case (each bus's delay + jitter rounded up, sim/controllers.bus_delay_steps): gain and
   phase margin, gain crossover, and the 0.2 rad step's overshoot and 2 % settling time (none:
   it does not settle within the 1.5 s horizon, the loop is unstable or rings on);
2. the closed-loop trot over ``seeds`` seeds of ``duration_s``: falls, and the means over the
   runs of joint RMSE, roll and pitch (RMS and max), electrical energy, torque variation.
"""

import numpy as np

from legsim.analysis.joint_analysis import analyze_joint
from legsim.app.scenarios import load_config
from legsim.sim.controllers import bus_delay_steps, bus_mean_delay_s
from legsim.sim.loop import run

COMPENSATIONS = ("none", "predict", "lead", "smith")
JOINTS = ("hip", "knee")
MARGIN_KEYS = ("gain_margin_db", "phase_margin_deg", "crossover_hz", "overshoot_pct", "settling_time_s")
TROT_KEYS = ("joint_rmse_rad", "roll_rms_deg", "roll_max_deg", "pitch_rms_deg", "pitch_max_deg", "energy_J",
             "torque_variation_Nm_per_s", "mean_speed_mps")


def study(scenario: str, seeds: int, duration_s: float, sets: list[str] | None = None, progress=None) -> dict:
    """The two sections above as a JSON-ready dict; sets: --set overrides for every case;
    progress(text) is told what runs."""
    say = progress or (lambda text: None)
    _, cfg = load_config(scenario, list(sets or []), None, None)
    delays = {"mean": round(bus_mean_delay_s(cfg) / cfg.sim.control_dt), "worst": bus_delay_steps(cfg)}
    out = {"scenario": scenario, "seeds": seeds, "duration_s": duration_s, "delay_steps": delays, "cases": {}}
    for kind in COMPENSATIONS:
        _, case_cfg = load_config(scenario, [*(sets or []), f"control.delay_compensation=\"{kind}\""], None, duration_s)
        say(f"analysis, {kind}")
        margins = {f"{joint}, {label}": _margins(case_cfg, joint, steps) for joint in JOINTS
                   for label, steps in delays.items()}
        trots = []
        for seed in range(seeds):
            say(f"trot, {kind}, seed {seed}")
            _, seeded = load_config(scenario, [*(sets or []), f"control.delay_compensation=\"{kind}\""], seed, duration_s)
            trots.append(run(seeded, np.random.default_rng(seed)).summary)
        out["cases"][kind] = {"margins": margins, "trot": _trot_means(trots)}
    return out


def _margins(cfg, joint: str, delay_steps: int) -> dict:
    report = analyze_joint(cfg, "pid", joint, delay_steps=delay_steps)
    return {key: report[key] for key in MARGIN_KEYS}


def _trot_means(summaries: list[dict]) -> dict:
    means = {key: float(np.mean([s[key] for s in summaries])) for key in TROT_KEYS}
    falls = [s["fell_at_s"] for s in summaries if s["status"] == "fell"]
    return means | {"runs": len(summaries), "falls": len(falls), "fell_at_s": falls,
                    "statuses": [s["status"] for s in summaries]}


HEADER = ["compensation", "hip GM / PM (mean delay)", "knee GM / PM (mean delay)", "knee step (worst delay)",
          "trot: falls", "joint RMSE", "roll RMS / max", "pitch RMS / max", "energy", "torque TV"]


def table_rows(result: dict) -> list[list[str]]:
    """One row per compensation: margins, then the trot means."""
    rows = []
    for kind, case in result["cases"].items():
        m, t = case["margins"], case["trot"]
        rows.append([kind, _gm_pm(m["hip, mean"]), _gm_pm(m["knee, mean"]), _step(m["knee, worst"]),
                     f"{t['falls']}/{t['runs']}" + (f" (at {', '.join(f'{s:.1f}' for s in t['fell_at_s'])} s)" if t["falls"] else ""),
                     f"{t['joint_rmse_rad']:.4f} rad", f"{t['roll_rms_deg']:.2f} / {t['roll_max_deg']:.1f}°",
                     f"{t['pitch_rms_deg']:.2f} / {t['pitch_max_deg']:.1f}°", f"{t['energy_J']:.0f} J",
                     f"{t['torque_variation_Nm_per_s']:.0f} N·m/s"])
    return rows


def _gm_pm(margins: dict) -> str:
    gm, pm = margins["gain_margin_db"], margins["phase_margin_deg"]
    return f"{gm:.1f} dB / {pm:.1f}°" if np.isfinite(gm) and np.isfinite(pm) else f"{gm} / {pm}"


def _step(margins: dict) -> str:
    settling_s = margins["settling_time_s"]
    if not np.isfinite(settling_s):
        return "does not settle"
    return f"settles in {1e3 * settling_s:.0f} ms, overshoot {margins['overshoot_pct']:.0f} %"


def markdown_table(result: dict) -> str:
    """The table of :func:`table_rows` as GitHub markdown (study.md, docs/control.md's table)."""
    lines = ["| " + " | ".join(HEADER) + " |", "|" + " --- |" * len(HEADER)]
    lines += ["| " + " | ".join(row) + " |" for row in table_rows(result)]
    return "\n".join(lines) + "\n"
