"""Identification of the motor hysteresis from a synthetic torque-current record: the default
config's Prandtl–Ishlinskii table and Kt·N generate 12 current periods decaying from 3 to 0.6 A
(2000 samples each) measured with 1 mA and 0.01 N·m of Gaussian noise; `legsim analyze
hysteresis` fits it (the weights on the true radii and on 8 radii from 0 to 0.3 A), and this
prints the weight errors and the identified loop's error against the noise-free one:

    .venv/bin/python benchmarks/hysteresis_fit.py [--csv runs/hysteresis_loop.csv] [--seed 0]

The CSV is kept for `legsim analyze hysteresis runs/hysteresis_loop.csv`.
"""

import argparse
from pathlib import Path

import numpy as np

from legsim.analysis.hysteresis_fit import fit_hysteresis
from legsim.core.config import Config
from legsim.physics.actuation.hysteresis import HysteresisParams, torque_current_response

AMPLITUDES_A = (3.0, 3.0, 2.5, 2.5, 2.0, 2.0, 1.5, 1.5, 1.0, 1.0, 0.6, 0.6)
SAMPLES_PER_PERIOD = 2000
CURRENT_NOISE_A, TORQUE_NOISE_NM = 1e-3, 0.01


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--csv", type=Path, default=Path("runs/hysteresis_loop.csv"))
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    cfg = Config()
    true = HysteresisParams(cfg.actuator.hysteresis.radii_a, cfg.actuator.hysteresis.weights)
    torque_per_amp = cfg.motor.kt * cfg.robot.gear_ratio
    amplitude = np.repeat(AMPLITUDES_A, SAMPLES_PER_PERIOD)
    current = amplitude * np.sin(2 * np.pi * np.arange(amplitude.size) / SAMPLES_PER_PERIOD)
    clean = torque_per_amp * torque_current_response(true.table(), current)
    rng = np.random.default_rng(args.seed)
    measured_current = current + rng.normal(0.0, CURRENT_NOISE_A, current.size)
    measured = clean + rng.normal(0.0, TORQUE_NOISE_NM, current.size)
    args.csv.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(args.csv, np.column_stack([measured_current, measured]), delimiter=",", header="current_a,torque_nm",
               comments="", fmt="%.6f")
    true_weights = np.asarray(true.table().weights)
    print(f"true: radii {list(true.radii_a)} A, weights {np.round(true_weights, 4).tolist()}, Kt*N {torque_per_amp:g}")
    for label, radii in (("true radii", np.asarray(true.radii_a)), ("8 radii 0-0.3 A", np.linspace(0.0, 0.3, 8))):
        fit = fit_hysteresis(measured_current, measured, radii)
        identified = HysteresisParams(tuple(fit.radii_a), tuple(fit.weights)).table()
        error = fit.torque_per_amp * torque_current_response(identified, current) - clean
        print(f"{label}: weights {np.round(fit.weights, 4).tolist()}")
        if label == "true radii":
            print(f"  largest weight error {np.max(np.abs(fit.weights - true_weights)):.4f}")
        print(f"  Kt*N {fit.torque_per_amp:.5f} ({100 * (fit.torque_per_amp / torque_per_amp - 1):+.3f} %), "
              f"loop error vs noise-free: rms {1e3 * np.sqrt(np.mean(error**2)):.2f} mN*m, "
              f"max {1e3 * np.max(np.abs(error)):.1f} mN*m; residual rms {1e3 * fit.rms_error_nm:.2f} mN*m")
    print(f"record: {args.csv}")


if __name__ == "__main__":
    main()
