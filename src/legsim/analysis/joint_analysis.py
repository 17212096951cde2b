"""``legsim analyze joint``: margins, step metrics and plots of one joint loop, optionally with the
FOPID tuned for a phase margin next to the integer PID of the same bandwidth (fopid_tuning.py).

The report (JSON-ready dict) holds the analysed controller's gain_margin_db, phase_margin_deg,
crossover_hz, phase_crossover_hz (margins.py), rise_time_s, settling_time_s, overshoot_pct,
peak_torque_nm, torque_saturated, saturated_s (step_response.py) and its ``parameters()``, plus
the loop's controller, joint, inertia_kgm2, motor_tau_e_s, delay_steps, delay_compensation (the
config's control.delay_compensation, part of the analysed controller) and the compensated_delay_s
it compensates (null without), control_dt_s, step_rad.
With tuning, the top level is the tuned FOPID's, ``tuning`` the chosen numbers, ``fopid`` and
``pid_same_bandwidth`` (the integer-order PID tuned by the same conditions, fopid_tuning.py) the
two loops side by side, and ``inertia_scan`` both loops' margins and step metrics with the joint
inertia scaled by INERTIA_SCALES (the damping's robustness, the FOPID's claimed advantage). Non-finite numbers (no crossing: infinite
margin, NaN frequency; not settled within the horizon) are written as null in JSON.
"""

import math
from dataclasses import dataclass

import numpy as np

from legsim.analysis.fopid_tuning import integer_order_pid, tune_fopid
from legsim.analysis.joint_loop import JointLoop, build_joint_loop, joint_index
from legsim.analysis.margins import Margins, frequency_grid, loop_margins
from legsim.analysis.step_response import DEFAULT_HORIZON_S, StepResponse, simulate_step
from legsim.core.config import Config
from legsim.core.config.control import CONTROLLERS
from legsim.core.errors import LegsimInputError
from legsim.core.layout import layout_of
from legsim.sim.rig import assemble
from legsim.sim.controllers import (
    JointModel,
    compensated_delay_s,
    driver_lag_s,
    make_controller,
    with_delay_compensation,
)

MAX_DELAY_STEPS = 100
SAME_BANDWIDTH = ("the same controller with integer orders (lambda = mu = 1), kp and kd from the same conditions "
                  "|L| = 1 and the target phase margin at the FOPID's crossover (fopid_tuning.py)")
INERTIA_SCALES = (0.5, 1.0, 2.0, 3.0)  # joint inertia factors of the robustness scan (seed 001 §1: > 300 %)
@dataclass(frozen=True)
class LoopCase:
    """One analysed loop: its label, the loop, its margins and its closed-loop step."""

    label: str
    loop: JointLoop
    margins: Margins
    step: StepResponse

    def summary(self) -> dict:
        """Margins, step metrics, torque limit and the controller's parameters()."""
        return self.margins.as_dict() | self.step.metrics() | {
            "torque_limit_nm": self.step.torque_limit_nm, "parameters": self.loop.controller.parameters(),
        }


@dataclass(frozen=True)
class JointAnalysis:
    """The report (JSON-ready dict), the analysed loops, the frequency grid omega_rad_s (m,) [rad/s]."""

    report: dict
    cases: tuple[LoopCase, ...]
    omega_rad_s: np.ndarray


def analyze_joint(
    cfg: Config, controller_kind: str, joint_kind: str, tune_pm: float | None = None, step_rad: float = 0.2,
    delay_steps: int = 0, crossover_hz: float | None = None,
) -> dict:
    """The report of :func:`joint_analysis` (module docstring)."""
    return joint_analysis(cfg, controller_kind, joint_kind, tune_pm, step_rad, delay_steps, crossover_hz).report


def joint_analysis(
    cfg: Config, controller_kind: str, joint_kind: str, tune_pm: float | None = None, step_rad: float = 0.2,
    delay_steps: int = 0, crossover_hz: float | None = None,
) -> JointAnalysis:
    """Analyse controller_kind on joint_kind (a kind: abad, hip, knee -> the FL joint; or a joint
    name) for a step of step_rad [rad] with a delay of delay_steps control samples. tune_pm [deg]:
    tune the FOPID for this phase margin at crossover_hz [Hz] (default: the configured PID's
    crossover on the same joint) and compare it with the PID of the same bandwidth. Bad input is
    a LegsimInputError, raised before anything is built."""
    joint = joint_index(joint_kind, layout_of(cfg.robot.source))
    _check_inputs(cfg, controller_kind, tune_pm, step_rad, delay_steps, crossover_hz)
    model = assemble(cfg).joint_model  # the joints held in the air (trunk fixed: M's diagonal), the robot's motors
    joint_names = model.joint_names
    omega = frequency_grid(cfg.sim.control_dt)

    def loop_of(case_cfg: Config, kind: str) -> JointLoop:
        return build_joint_loop(case_cfg, model, _linear_controller(case_cfg, model, kind), joint, delay_steps)

    def case(label: str, case_cfg: Config, kind: str) -> LoopCase:
        loop = loop_of(case_cfg, kind)
        return LoopCase(label, loop, loop_margins(loop.response, omega), simulate_step(loop, step_rad))

    header = {
        "controller": controller_kind, "joint": joint_names[joint], "inertia_kgm2": float(model.inertia[joint]),
        "motor_tau_e_s": model.electrical_lag_s, "driver_lag_s": driver_lag_s(cfg),
        "delay_steps": delay_steps, "delay_compensation": cfg.control.delay_compensation,
        "compensated_delay_s": compensated_delay_s(cfg) if cfg.control.delay_compensation != "none" else None,
        "control_dt_s": cfg.sim.control_dt, "step_rad": step_rad, "horizon_s": DEFAULT_HORIZON_S,
    }
    if tune_pm is None:
        analysed = case(controller_kind, cfg, controller_kind)
        return JointAnalysis(header | analysed.summary(), (analysed,), omega)
    pid_loop = loop_of(cfg, "pid")
    target_rad_s = _target_crossover(pid_loop, omega, crossover_hz)
    tuning = tune_fopid(cfg, model, pid_loop, tune_pm, target_rad_s)
    fopid = case("fopid (tuned)", tuning.cfg, "fopid")
    pid_cfg, kp, kd = integer_order_pid(cfg, model, pid_loop, tune_pm, target_rad_s)
    pid = case("pid (same bandwidth)", pid_cfg, "fopid")
    scan = {
        label: [_scaled_case(case_cfg, model, joint, delay_steps, scale, omega, step_rad) for scale in INERTIA_SCALES]
        for label, case_cfg in (("fopid", tuning.cfg), ("pid_same_bandwidth", pid_cfg))
    }
    report = header | fopid.summary() | {
        "tune_pm_deg": tune_pm, "tuning": tuning.as_dict(), "fopid": fopid.summary(),
        "pid_same_bandwidth": pid.summary() | {"kp": kp, "kd": kd, "definition": SAME_BANDWIDTH},
        "inertia_scan": {"inertia_scale": list(INERTIA_SCALES)} | scan,
    }
    return JointAnalysis(report, (fopid, pid), omega)


def _scaled_case(case_cfg: Config, model: JointModel, joint: int, delay_steps: int, scale: float,
                 omega: np.ndarray, step_rad: float) -> dict:
    """Margins and step metrics of the FOPID-class controller of case_cfg on the joint inertia × scale."""
    controller = _linear_controller(case_cfg, model, "fopid")
    loop = build_joint_loop(case_cfg, model, controller, joint, delay_steps, inertia_scale=scale)
    return loop_margins(loop.response, omega).as_dict() | simulate_step(loop, step_rad).metrics()


def _target_crossover(pid_loop: JointLoop, omega: np.ndarray, crossover_hz: float | None) -> float:
    """The tuning's gain crossover [rad/s]: crossover_hz, or the configured PID loop's crossover."""
    if crossover_hz is not None:
        return 2 * math.pi * crossover_hz
    target_rad_s = loop_margins(pid_loop.response, omega).crossover_rad_s
    if not math.isfinite(target_rad_s):
        raise LegsimInputError("the configured PID loop has no gain crossover to tune for: give --crossover-hz")
    return target_rad_s


def linear_controllers(cfg: Config, model: JointModel) -> list[str]:
    """The controller kinds with a linear model (frequency_response) that run on joint feedback."""
    return [kind for kind in CONTROLLERS if not _no_linear_model(make_controller(cfg, model, kind))]


def _linear_controller(cfg: Config, model: JointModel, kind: str):
    """The controller ``kind`` with the config's delay compensation (the analysed loop includes it)."""
    controller = with_delay_compensation(cfg, model, make_controller(cfg, model, kind))
    reason = _no_linear_model(controller)
    if reason:
        supported = ", ".join(linear_controllers(cfg, model))
        raise LegsimInputError(f"controller {kind!r} has no linear model to analyse ({reason}); supported: {supported}")
    return controller


def _no_linear_model(controller) -> str:
    """Why controller cannot be analysed here ('' if it can): it needs foot kinematics, or its
    frequency_response raises NotImplementedError (or ValueError for an undefined linearisation)."""
    if controller.uses_leg_kinematics:
        return "it acts on foot positions, not on one joint"
    try:
        controller.frequency_response(np.array([1.0]))
    except (NotImplementedError, ValueError) as err:
        return " ".join(str(err).split()) or type(err).__name__
    return ""


def _check_inputs(cfg, controller_kind, tune_pm, step_rad, delay_steps, crossover_hz) -> None:
    if controller_kind not in CONTROLLERS:
        raise LegsimInputError(f"unknown controller {controller_kind!r}: choose from {', '.join(CONTROLLERS)}")
    if tune_pm is not None and not 0.0 < tune_pm < 90.0:
        raise LegsimInputError(f"--tune-pm {tune_pm:g}: the target phase margin must be in (0, 90) deg")
    if tune_pm is not None and cfg.control.delay_compensation != "none":
        raise LegsimInputError("--tune-pm tunes the FOPID without delay compensation: leave "
                               f"control.delay_compensation at \"none\", not \"{cfg.control.delay_compensation}\"")
    if tune_pm is not None and controller_kind != "fopid":
        raise LegsimInputError(f"--tune-pm tunes the FOPID: use --controller fopid, not {controller_kind!r}")
    if not (math.isfinite(step_rad) and 0.0 < abs(step_rad) <= math.pi):
        raise LegsimInputError(f"--step {step_rad:g}: the reference step must be non-zero and within ±pi rad")
    if not 0 <= delay_steps <= MAX_DELAY_STEPS:
        raise LegsimInputError(f"--delay-steps {delay_steps}: must be 0..{MAX_DELAY_STEPS} control samples")
    nyquist_hz = 0.5 / cfg.sim.control_dt
    if crossover_hz is not None and not 0.0 < crossover_hz < nyquist_hz:
        raise LegsimInputError(f"--crossover-hz {crossover_hz:g}: must be in (0, {nyquist_hz:g}) Hz (Nyquist)")
