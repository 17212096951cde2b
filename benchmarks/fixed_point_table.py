"""The default trot with the PID and the FOPID in every control.numeric format, against float64.

For each controller: a float64 run records every signal's peak per joint (the ranges the Q formats
are sized from); then float32, Q31 and Q15 runs, the fixed-point ones twice: with the formats the
build chooses from the signals' bounds (control.numeric alone) and with the formats chosen from the
recorded peaks (one bit of headroom). Printed per run: status, fell, joint RMSE and its change
against float64, electrical energy, and for the Q runs each signal's format and headroom and the
steps it spent at full scale (overflow). The figures of docs/fixed-point.md:

    .venv/bin/python benchmarks/fixed_point_table.py [--duration 10] [--controllers pid fopid] [--set KEY=VALUE ...]

(--set as for ``legsim run``, e.g. ``--set control.pid.ki=20`` to put the integrator to work.)
``--cost`` prints instead each format's cost of one 12-joint control step [µs] (the controller
alone, the fastest of 5 repeats of 20000 steps on a recorded-like input).
"""

import argparse
import time

import numpy as np

from legsim.control.base import JointFeedback, JointReference
from legsim.control.fopid import D_FILTERED, D_OPERATOR, I_FREE, INTEGRAL_TERM, WINDUP, FractionalPid
from legsim.control.numeric_fopid import FOPID_SIGNALS, QFopid, fopid_scaling_from_peaks
from legsim.control.numeric_pid import PID_SIGNALS, QPid, scaling_from_peaks
from legsim.control.pid import JointPid
from legsim.core.config.io import apply_override, build_config, parse_override
from legsim.sim.controllers import find_wrapped, make_controller
from legsim.sim.loop import Loop
from legsim.sim.rig import assemble


NUMERIC = ("float64", "float32", "q31", "q15")


def pid_probe(pid: JointPid, peaks: np.ndarray):
    """Wraps pid.step to raise peaks (7, n) to the |x| of PID_SIGNALS each step."""
    step, (kp, _, kd) = pid.step, pid.current_gains
    weight = 1.0 if pid.gains.derivative_on == "error" else 0.0

    def probed(ref, fb, tau_ff):
        integral_before = pid.integral.copy()
        torque = step(ref, fb, tau_ff)
        rate = fb.qd if pid.rate_filter is None else pid.rate_filter.output
        e = ref.q - fb.q
        p, d = kp * e, kd * (weight * ref.qd - rate)
        values = (np.maximum(np.abs(ref.q), np.abs(fb.q)), np.maximum(np.abs(fb.qd), np.abs(rate)), e, p, d,
                  pid.integral, p + integral_before + d + tau_ff)
        for row, value in enumerate(values):
            np.maximum(peaks[row], np.abs(value), out=peaks[row])
        return torque

    pid.step = probed


def fopid_probe(fopid: FractionalPid, peaks: np.ndarray):
    """Wraps fopid.step to raise peaks (9, n) to the |x| of FOPID_SIGNALS each step."""
    step, g, dt = fopid.step, fopid.gains, fopid.dt
    kd = np.broadcast_to(np.asarray(g.kd, dtype=float), (fopid.n,))
    weight = 1.0 if g.derivative_on == "error" else 0.0

    def probed(ref, fb, tau_ff):
        torque = step(ref, fb, tau_ff)
        s, integral = fopid._state, fopid._integral
        v = integral.history[integral.head[0]]
        values = (np.maximum(np.abs(ref.q), np.abs(fb.q)), ref.q - fb.q, weight * ref.q - fb.q,
                  s[D_OPERATOR] * dt ** g.mu, kd * s[D_FILTERED], v, (s[I_FREE] + integral.coeffs[0] * v) / dt ** g.lam,
                  s[INTEGRAL_TERM], torque - s[WINDUP])
        for row, value in enumerate(values):
            np.maximum(peaks[row], np.abs(value), out=peaks[row])
        return torque

    fopid.step = probed


def run(controller: str, numeric: str, duration_s: float, overrides: list[str], peaks: np.ndarray | None = None):
    """One default-scenario run with the ``--set`` overrides; float64 fills ``peaks`` (recorded),
    Q runs take formats from ``peaks`` when given. Returns (summary, signal report or None)."""
    raw = {"control": {"joint": controller, "numeric": numeric}, "sim": {"duration_s": duration_s}}
    for assignment in overrides:
        apply_override(raw, *parse_override(assignment))
    cfg = build_config(raw)
    rig = assemble(cfg)
    loop = Loop(rig, np.random.default_rng(cfg.sim.seed))
    q_controller = find_wrapped(rig.controller, (QPid, QFopid))
    bits = {"q15": 16, "q31": 32}.get(numeric)
    if numeric == "float64" and peaks is not None:
        inner = find_wrapped(rig.controller, (JointPid, FractionalPid))
        (pid_probe if controller == "pid" else fopid_probe)(inner, peaks)
    elif q_controller is not None and peaks is not None:
        choose = scaling_from_peaks if controller == "pid" else fopid_scaling_from_peaks
        q_controller.set_scaling(choose(peaks, bits))
    result = loop.advance(duration_s)
    status, message = result if result is not None else ("ok", None)
    summary = loop.outcome(status, message, 0.0).summary
    return summary, None if q_controller is None else q_controller.signal_report()


def step_cost_us(controller: str, numeric: str, steps: int = 20000, repeats: int = 5) -> float:
    """Fastest mean wall time of one 12-joint step of the controller alone [µs]."""
    cfg = build_config({"control": {"joint": controller, "numeric": numeric, "safety": {"enabled": False}}})
    rig = assemble(cfg)
    c = make_controller(cfg, rig.joint_model)
    n = len(rig.joint_model.inertia)
    ref, fb, tau_ff = JointReference.zeros(n), JointFeedback.zeros(n), np.zeros(n)
    t = np.arange(steps)[:, None] * cfg.sim.control_dt
    phase = np.linspace(0.0, np.pi, n)[None, :]
    refs, measured = 0.2 * np.sin(2 * np.pi * 2.5 * t + phase), 0.2 * np.sin(2 * np.pi * 2.5 * (t - 0.01) + phase)
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        for k in range(steps):
            ref.q[:] = refs[k]
            fb.q[:] = measured[k]
            c.step(ref, fb, tau_ff)
        best = min(best, (time.perf_counter() - start) / steps * 1e6)
    return best


def print_row(label: str, summary: dict, rmse_ref: float) -> None:
    rmse = summary["joint_rmse_rad"]
    print(f"| {label} | {summary['status']} | {'yes' if summary['fell'] else 'no'} "
          f"({summary['fell_at_s'] or '-'}) | {rmse:.4f} | {100 * (rmse / rmse_ref - 1):+.1f} % | "
          f"{summary['energy_J']:.0f} | {summary['distance_m']:.2f} |")


def print_signals(label: str, report: list[dict]) -> None:
    print(f"\n{label}\n\n| signal | frac bits (over the joints) | peak | least headroom [bits] | steps at full scale |"
          "\n|---|---|---|---|---|")
    for row in report:
        print(f"| {row['signal']} | {min(row['frac_bits'])}..{max(row['frac_bits'])} | {row['peak']:.4g} | {row['headroom_bits']:.2f} | "
              f"{row['full_scale_steps']} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0, help="simulated time per run [s]")
    parser.add_argument("--controllers", nargs="+", default=["pid", "fopid"])
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config override")
    parser.add_argument("--cost", action="store_true", help="print each format's cost per control step")
    args = parser.parse_args()
    if args.cost:
        print("| controller | " + " | ".join(NUMERIC) + " |\n|---|" + "---|" * len(NUMERIC))
        for controller in args.controllers:
            print(f"| {controller} | " + " | ".join(f"{step_cost_us(controller, numeric):.1f} µs"
                                                  for numeric in NUMERIC) + " |")
        return
    for controller in args.controllers:
        n_signals = len(PID_SIGNALS if controller == "pid" else FOPID_SIGNALS)
        peaks = np.zeros((n_signals, 12))
        base, _ = run(controller, "float64", args.duration, args.set, peaks)
        reports = {}
        print(f"\n## {controller}, {args.duration:g} s {' '.join(args.set)}\n\n| numeric | status | fell (at s) | joint RMSE [rad] | "
              "vs float64 | energy [J] | distance [m] |\n|---|---|---|---|---|---|---|")
        print_row("float64", base, base["joint_rmse_rad"])
        summary, _ = run(controller, "float32", args.duration, args.set)
        print_row("float32", summary, base["joint_rmse_rad"])
        for numeric in ("q31", "q15"):
            for scaling, given in (("bounds", None), ("recorded", peaks)):
                summary, reports[numeric, scaling] = run(controller, numeric, args.duration, args.set, given)
                print_row(f"{numeric}, {scaling} scaling", summary, base["joint_rmse_rad"])
        for (numeric, scaling), report in reports.items():
            print_signals(f"{controller} {numeric} {scaling}", report)


if __name__ == "__main__":
    main()
