"""Cost of each joint controller per control step, and the FOPID's effect on the real-time factor.

For every ``control.joint`` kind the 12-joint controller of the default robot is stepped on a
recorded-like input (a slow sinusoidal reference and a lagging measurement), and its mean cost
per control step is printed in µs, with the ratio to the PID's cost measured in the same process.
Then the default scenario runs with the PID and with the FOPID (N = 100 Grünwald-Letnikov terms);
the issue's target is that the FOPID does not halve the real-time factor (ratio ≥ 0.5):

    .venv/bin/python benchmarks/bench_controllers.py [--steps 20000] [--duration 5]
"""

import argparse
import time

import numpy as np

from legsim.control.base import JointFeedback, JointReference
from legsim.core.config.control import CONTROLLERS
from legsim.core.config.io import build_config
from legsim.sim.rig import assemble
from legsim.sim.controllers import make_controller
from legsim.sim.loop import run

REPEATS = 5  # timing repeats; the fastest is kept (the machine is shared and noisy)


def controller_cost_us(kind: str, steps: int) -> float:
    """Mean wall time of one 12-joint control step [µs] (after a warm-up)."""
    cfg = build_config({"control": {"joint": kind, "safety": {"enabled": False}}})
    rig = assemble(cfg)
    controller = make_controller(cfg, rig.joint_model)
    n = len(rig.joint_model.inertia)
    ref, fb = JointReference.zeros(n), JointFeedback.zeros(n)
    rig.plant.begin_step()
    state = rig.plant.observe(mass_matrix=True)
    fb.mass_matrix[:] = state.mass_matrix[np.ix_(rig.plant.dof_idx, rig.plant.dof_idx)]
    fb.foot_pos_b, fb.foot_jac_b = np.zeros((4, 3)), np.tile(np.eye(3) * 0.2, (4, 1, 1))
    ref.foot_pos_b, ref.foot_vel_b = np.zeros((4, 3)), np.zeros((4, 3))
    tau_ff, t = np.zeros(n), np.arange(steps)[:, None] * cfg.sim.control_dt
    phase = np.linspace(0.0, np.pi, n)[None, :]
    refs = 0.2 * np.sin(2 * np.pi * 2.5 * t + phase)  # (steps, n) [rad]
    measured = 0.2 * np.sin(2 * np.pi * 2.5 * (t - 0.01) + phase)  # lagging 10 ms

    def loop(with_controller: bool) -> float:
        start = time.perf_counter()
        for k in range(steps):
            ref.q[:] = refs[k]
            fb.q[:] = measured[k]
            if with_controller:
                controller.step(ref, fb, tau_ff)
        return time.perf_counter() - start

    loop(True)  # warm-up (numba dispatch, caches)
    cost = min(loop(True) for _ in range(REPEATS)) - min(loop(False) for _ in range(REPEATS))
    return cost / steps * 1e6


def scenario_rtf(kind: str, duration_s: float) -> float:
    outcome = run(build_config({"sim": {"duration_s": duration_s}, "control": {"joint": kind}}), np.random.default_rng(0))
    assert outcome.status == "ok", f"{kind}: {outcome.message or outcome.status}"
    return outcome.summary["realtime_factor"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20000, help="control steps timed per controller")
    parser.add_argument("--duration", type=float, default=5.0, help="simulated seconds per scenario run")
    args = parser.parse_args()
    costs = {kind: controller_cost_us(kind, args.steps) for kind in CONTROLLERS}
    print(f"{'controller':<10} {'µs/step':>8} {'vs pid':>7}")
    for kind, cost in costs.items():
        print(f"{kind:<10} {cost:8.1f} {cost / costs['pid']:7.2f}")
    for kind in ("pid", "fopid"):
        scenario_rtf(kind, 0.5)  # warm-up
    pid_rtf = max(scenario_rtf("pid", args.duration) for _ in range(2))
    fopid_rtf = max(scenario_rtf("fopid", args.duration) for _ in range(2))
    print(f"default scenario, pid   : {pid_rtf:6.1f}x real time")
    print(f"default scenario, fopid : {fopid_rtf:6.1f}x real time")
    print(f"ratio fopid / pid       : {fopid_rtf / pid_rtf:6.3f} (target >= 0.5)")


if __name__ == "__main__":
    main()
