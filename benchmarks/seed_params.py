"""What the seeds' own parameter sets cost against legsim's defaults: the table of
docs/seeds.md. Per case, the closed loop over seeds 0..N-1 at the scenario's duration (falls; means
of energy, torque and voltage saturation, joint tracking RMSE, roll and pitch RMS) and the
joint-loop margins of `legsim analyze joint` (hip and knee; the quadruped's knee also with the
buses' 3 control steps of delay, `--delay-steps 3`):

    .venv/bin/python benchmarks/seed_params.py [--seeds 5] [--workers 2]

Each figure is re-measured by `legsim run SCENARIO --seed N [--set ...]` (the summary) and
`legsim analyze joint SCENARIO --joint hip|knee [--delay-steps 3] [--set ...]` (the margins).
"""

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np

from legsim.analysis.joint_analysis import analyze_joint
from legsim.app.scenarios import load_config
from legsim.sim.loop import run

LEGSIM_GAINS = ["control.pid.kp=[80.0,80.0,60.0]", "control.pid.kd=[2.0,2.0,1.0]",
                "control.pid.derivative_filter_hz=400.0"]
CASES = (  # (label, scenario, --set overrides)
    ("legsim defaults", "default", []),
    ("legsim defaults + seed 000's 5 ms driver lag", "default", ["actuator.driver.current_lag_s=0.005"]),
    ("seed 000, legsim's PID gains", "seed000", LEGSIM_GAINS),
    ("seed 000, re-tuned gains (`seed000`)", "seed000", []),
    ("legsim biped (`biped`)", "biped", []),
    ("seed 001 (`seed001`)", "seed001", []),
)
RUN_METRICS = (("energy_J", "energy [J]", ".0f", 1.0), ("torque_saturation_frac", "torque sat. [%]", ".2f", 100.0),
               ("voltage_saturation_frac", "voltage sat. [%]", ".2f", 100.0),
               ("joint_rmse_rad", "joint RMSE [mrad]", ".1f", 1000.0), ("roll_rms_deg", "roll RMS [°]", ".2f", 1.0),
               ("pitch_rms_deg", "pitch RMS [°]", ".2f", 1.0))
MARGINS = (("hip", 0), ("knee", 0), ("knee", 3))  # (joint, delay steps)


def run_summary(scenario: str, sets: list[str], seed: int) -> dict:
    _, cfg = load_config(scenario, sets, seed, None)
    return run(cfg, np.random.default_rng(cfg.sim.seed)).summary


def margins(scenario: str, sets: list[str], joint: str, delay_steps: int) -> str:
    _, cfg = load_config(scenario, sets, None, None)
    if delay_steps and cfg.robot.source == "builtin:biped":
        return "—"  # the biped's joints have no buses
    report = analyze_joint(cfg, cfg.control.joint, joint, delay_steps=delay_steps)
    return f"{report['gain_margin_db']:.1f} dB / {report['phase_margin_deg']:.1f}°"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5, help="seeds 0..N-1 per case")
    parser.add_argument("--workers", type=int, default=2, help="processes running the closed loops")
    args = parser.parse_args()
    jobs = [(label, scenario, sets, seed) for label, scenario, sets in CASES for seed in range(args.seeds)]
    with ProcessPoolExecutor(args.workers) as pool:
        summaries = list(pool.map(run_summary, *zip(*[(s, sets, seed) for _, s, sets, seed in jobs])))
    header = ["case", "falls", *(title for _, title, _, _ in RUN_METRICS),
              *(f"{joint} GM / PM" + (f", {steps}-step delay" if steps else "") for joint, steps in MARGINS)]
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for label, scenario, sets in CASES:
        group = [s for (case, *_), s in zip(jobs, summaries) if case == label]
        cells = [label, f"{sum(bool(s['fell']) for s in group)}/{len(group)}"]
        for key, _, fmt, scale in RUN_METRICS:
            values = [s[key] for s in group if isinstance(s.get(key), (int, float))]
            cells.append(format(scale * float(np.mean(values)), fmt) if values else "—")
        cells += [margins(scenario, sets, joint, steps) for joint, steps in MARGINS]
        print("| " + " | ".join(cells) + " |")
    print(f"\n(closed loop: means over seeds 0-{args.seeds - 1} at each scenario's duration, fallen runs up to "
          "their fall; margins: `legsim analyze joint` of the scenario's controller)")


if __name__ == "__main__":
    main()
