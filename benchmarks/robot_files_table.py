"""docs/robots.md's table of the pybullet wheel's quadruped files: for each, `legsim check-model FILE`
(exit code, IK kind) and `legsim run --robot FILE --duration 8 --set command.vx=0.3` (status,
mean speed against the ramped command, roll and pitch max), seed 0, the default scenario with
every realism model on; files legsim cannot walk get the first words of their one-line error.

    .venv/bin/python benchmarks/robot_files_table.py [--duration 8] [--vx 0.3] [FILE ...]

FILE is relative to pybullet_data's folder (default: every file of the table). Prints a
markdown table (about 1 min for all of them).
"""

import argparse
import json
from pathlib import Path

import numpy as np
import pybullet_data

from legsim.app.check_model import check_model
from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError
from legsim.sim.loop import run

SERIAL = (
    "a1/a1.urdf", "aliengo/aliengo.urdf", "laikago/laikago.urdf", "laikago/laikago_toes.urdf",
    "laikago/laikago_toes_limits.urdf", "laikago/laikago_toes_zup.urdf", "laikago/laikago_toes_zup_lores.urdf",
    "mini_cheetah/mini_cheetah.urdf", "quadruped/spirit40.urdf", "quadruped/spirit40newer.urdf",
    "quadruped/vision60.urdf",
)
REFUSED = (
    "quadruped/minitaur.urdf", "quadruped/minitaur_v1.urdf", "quadruped/minitaur_derpy.urdf",
    "quadruped/minitaur_rainbow_dash.urdf", "quadruped/minitaur_rainbow_dash_v1.urdf",
    "quadruped/minitaur_fixed_knees.urdf", "quadruped/minitaur_fixed_all.urdf", "quadruped/minitaur_single_motor.urdf",
    "quadruped/quadruped.urdf", "quadruped/microtaur/microtaur.urdf",
)
WORDS_OF_ERROR = 16  # of a refused file's one-line message, after the file name


def row(name: str, duration_s: float, vx: float) -> str:
    """One markdown row for the file ``name`` (relative to pybullet_data)."""
    path = str(Path(pybullet_data.getDataPath()) / name)
    sets = [f"robot.source={json.dumps(path)}", f"command.vx={vx}", f"sim.duration_s={duration_s}"]
    try:
        _, cfg = load_config("default", sets, None, None)
        checked = check_model(cfg)
    except LegsimInputError as err:
        why = " ".join(str(err).removeprefix(path + ": ").split()[:WORDS_OF_ERROR])
        return f"| `{name}` | 2: {why} … | – | – | – |"
    ik = "analytic" if checked.report["ik"].startswith("analytic") else "numeric"
    outcome = run(cfg, np.random.default_rng(cfg.sim.seed))
    s = outcome.summary
    return (f"| `{name}` | {0 if checked.ok else 1} ({ik} IK) | {outcome.status} | "
            f"{s['mean_speed_mps']:.3f} / {s['commanded_speed_mps']:.3f} m/s | "
            f"{s['roll_max_deg']:.1f} / {s['pitch_max_deg']:.1f}° |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", default=[*SERIAL, *REFUSED])
    parser.add_argument("--duration", type=float, default=8.0)
    parser.add_argument("--vx", type=float, default=0.3)
    args = parser.parse_args()
    print(f"| file | check-model | run {args.duration:g} s at {args.vx:g} m/s | mean speed / command | "
          f"roll / pitch max |")
    print("|---|---|---|---|---|")
    for name in args.files:
        print(row(name, args.duration, args.vx), flush=True)


if __name__ == "__main__":
    main()
