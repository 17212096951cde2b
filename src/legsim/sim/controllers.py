"""Build the joint controller a config names (``control.joint``), with the delay compensation of
``control.delay_compensation`` around it, wrapped in the safety monitor.

Controllers come from legsim.control; this module only maps config tables onto their parameter
classes. Model quantities a controller needs (nominal joint inertias for ADRC and the sliding-mode
linearisation) are measured on the assembled plant at the standing pose and handed in.
"""

from dataclasses import dataclass

import numpy as np

from legsim.control.base import JointController
from legsim.control.compiled import CompiledController
from legsim.control.delay import ConstantVelocityPredictor, DelayCompensatedController, PhaseLead, SmithPredictor
from legsim.control.eso import Ladrc, LinearEso
from legsim.control.fopid import FopidGains, FractionalPid
from legsim.control.numeric_fopid import Float32Fopid, QFopid, fopid_peaks_from_bounds, fopid_scaling_from_peaks
from legsim.control.numeric_pid import Float32Pid, QPid, pid_peaks_from_bounds, scaling_from_peaks
from legsim.control.pid import JointPid, PidGains
from legsim.control.schedule import GainSchedule
from legsim.control.smc import JointSmc, SmcGains, TaskSmc, TaskSmcGains
from legsim.control.supervisor import HybridController, SafetyMonitor
from legsim.core.config import Config
from legsim.core.config.control import check_builders
from legsim.core.layout import RobotLayout
from legsim.realism.buses.channel import mean_age_s


@dataclass(frozen=True)
class JointModel:
    """What the controllers may know of the robot: nominal joint inertias (12,) [kg·m²] (diagonal
    of M at the standing pose, rotor inertia included), joint ranges (12,) [rad], torque limit
    (12,) [N·m], no-load joint speed [rad/s], step frequency of the gait [Hz], the joints' names
    (12,) (the safety monitor's events name them), the robot's layout (per-kind values spread
    with its joint kinds) and its motors' electrical lag τ_e = L/R [s]."""

    inertia: np.ndarray
    q_lower: np.ndarray
    q_upper: np.ndarray
    torque_limit: np.ndarray
    no_load_speed: float
    step_frequency_hz: float
    joint_names: tuple[str, ...]
    layout: RobotLayout
    electrical_lag_s: float

    def per_kind(self, values, key: str) -> np.ndarray:
        """A scalar or one value per joint kind of the robot -> (n_joints,) (core/layout.py)."""
        return self.layout.per_kind(values, key)


def make_controller(cfg: Config, model: JointModel, kind: str | None = None) -> JointController:
    """The controller ``kind`` (default ``cfg.control.joint``); when ``kind`` is the config's own
    choice, with its delay compensation and inside the safety monitor (``control.safety.enabled``),
    which watches the measured q, not the compensated one."""
    outer = kind is None
    kind = kind or cfg.control.joint
    controller = BUILDERS[kind](cfg, model)
    if outer:
        controller = with_delay_compensation(cfg, model, controller)
    if outer and cfg.control.safety.enabled:
        controller = make_safety_monitor(cfg, model, controller)
    if outer and cfg.control.implementation == "c":
        controller = CompiledController(controller, cfg.control.numeric)
    return controller


def with_delay_compensation(cfg: Config, model: JointModel, controller: JointController) -> JointController:
    """``controller`` on the feedback compensated as ``control.delay_compensation`` says, for the
    delay T = compensated_delay_s(cfg) (control/delay.py):

    - predict: q + q̇·T;
    - lead: PhaseLead.for_delay(T, control.lead_alpha), a lead advancing q by T at low frequency;
    - smith: a Smith predictor over round(T / control_dt) steps whose model is each joint's
      nominal inertia behind the motor's electrical lag L/R and the driver's current-loop lag,
      the plant of ``legsim analyze joint``;
    - none: ``controller`` itself."""
    kind = cfg.control.delay_compensation
    if kind == "none":
        return controller
    delay_s, dt, n = compensated_delay_s(cfg), cfg.sim.control_dt, len(model.inertia)
    if kind == "predict":
        compensator = ConstantVelocityPredictor(delay_s, n)
    elif kind == "lead":
        compensator = PhaseLead.for_delay(delay_s, cfg.control.lead_alpha, dt, n)
    else:
        lags_s = (cfg.motor.inductance / cfg.motor.resistance, driver_lag_s(cfg))
        omega = 2.0 * np.pi * cfg.control.smith_model_hz  # the model's virtual spring, critically damped
        compensator = SmithPredictor.from_double_integrator(
            model.inertia, dt, round(delay_s / dt), damping=2.0 * omega * model.inertia, lags_s=lags_s,
            stiffness=omega**2 * model.inertia)
    return DelayCompensatedController(controller, compensator, kind)


def driver_lag_s(cfg: Config) -> float:
    """τ_d [s]: the driver's current-loop lag, 0 with the driver model off."""
    return cfg.actuator.driver.current_lag_s if cfg.actuator.driver.enabled else 0.0


def compensated_delay_s(cfg: Config) -> float:
    """T [s]: ``control.compensated_delay_s``, or :func:`bus_mean_delay_s`."""
    if cfg.control.compensated_delay_s is not None:
        return cfg.control.compensated_delay_s
    return bus_mean_delay_s(cfg)


def bus_mean_delay_s(cfg: Config) -> float:
    """The mean age of the data on the joint-state bus plus that on the command bus [s]
    (realism/buses/channel.py mean_age_s: 1 + 2 ms on the default buses, 1 + 6.0 ms on `slow_bus`); 0 with
    the buses off."""
    b = cfg.buses
    if not b.enabled:
        return 0.0
    return sum(mean_age_s(bus, cfg.sim.physics_dt) for bus in (b.joint_state, b.command))


Q_BITS = {"q15": 16, "q31": 32}  # control.numeric -> word width


def position_bound_rad(cfg: Config, model: JointModel) -> np.ndarray:
    """(n,) |q| a joint reaches before the safety monitor stops the run [rad]: its range plus the
    monitor's margin (the peak the fixed-point formats of positions are sized for)."""
    return np.maximum(np.abs(model.q_lower), np.abs(model.q_upper)) + cfg.control.safety.position_margin_rad


def make_pid(cfg: Config, model: JointModel) -> JointController:
    """control.pid in the arithmetic of control.numeric: control/pid.py (float64), control/numeric_pid.py
    (float32; Q15, Q31 with every signal's format sized for the bounds of pid_peaks_from_bounds)."""
    pid, numeric, dt = _pid_gains(cfg, model), cfg.control.numeric, cfg.sim.control_dt
    if numeric == "float32":
        return Float32Pid(pid, model.torque_limit, dt)
    if numeric in Q_BITS:
        n = len(model.torque_limit)
        peaks = pid_peaks_from_bounds(pid, model.torque_limit, position_bound_rad(cfg, model),
                                      np.full(n, model.no_load_speed))
        return QPid(pid, model.torque_limit, dt, scaling_from_peaks(peaks, Q_BITS[numeric]))
    controller = JointPid(pid, model.torque_limit, dt, make_schedule(cfg))
    controller.step_frequency_hz = model.step_frequency_hz
    return controller


def _pid_gains(cfg: Config, model: JointModel) -> PidGains:
    p = cfg.control.pid
    gains = PidGains(
        kp=model.per_kind(p.kp, "control.pid.kp"), ki=model.per_kind(p.ki, "control.pid.ki"), kd=model.per_kind(p.kd, "control.pid.kd"),
        integral_limit=p.integral_limit, anti_windup=p.anti_windup, back_calculation_gain=p.back_calculation_gain,
        integral_separation_rad=p.integral_separation_rad, derivative_on=p.derivative_on,
        derivative_filter_hz=_pid_filter_hz(p.derivative_filter_hz, cfg.sim.control_dt),
        derivative_filter_order=p.derivative_filter_order,
    )
    return gains


AUTO_FILTER_FRACTION = 0.4  # unset PID D filter: this fraction of the control rate (0.8 x Nyquist)


def _pid_filter_hz(configured: float | None, control_dt: float) -> float | None:
    """The D filter cutoff [Hz]: as configured, None (off) for 0, AUTO_FILTER_FRACTION/dt if unset."""
    if configured is None:
        return AUTO_FILTER_FRACTION / control_dt
    return configured or None


def make_schedule(cfg: Config) -> GainSchedule | None:
    s = cfg.control.pid.schedule
    if not s.enabled:
        return None
    scales = np.array([s.kp_scale, s.ki_scale, s.kd_scale], dtype=float)
    return GainSchedule(np.deg2rad(np.array(s.pitch_deg)), np.array(s.step_frequency_hz, dtype=float), scales)


def make_smc(cfg: Config, model: JointModel) -> JointSmc:
    s = cfg.control.smc
    gains = SmcGains(
        lam=model.per_kind(s.lam, "control.smc.lam"), k1=model.per_kind(s.k1, "control.smc.k1"), k2=model.per_kind(s.k2, "control.smc.k2"), boundary_layer=s.boundary_layer,
        switching_rate_limit=s.switching_rate_limit, adaptive=s.adaptive, gamma=s.gamma, k2_min=s.k2_min,
        k2_max=s.k2_max,
    )
    return JointSmc(gains, model.torque_limit, cfg.sim.control_dt, nominal_inertia=model.inertia)


def make_task_smc(cfg: Config, model: JointModel) -> TaskSmc:
    s = cfg.control.task_smc
    gains = TaskSmcGains(
        lam=s.lam, k1=s.k1, k2=s.k2, boundary_layer=s.boundary_layer, switching_rate_limit=s.switching_rate_limit,
    )
    return TaskSmc(gains, model.torque_limit, cfg.sim.control_dt)


def make_adrc(cfg: Config, model: JointModel) -> Ladrc:
    a = cfg.control.adrc
    return Ladrc(
        bandwidth_rad_s=2 * np.pi * model.per_kind(a.bandwidth_hz, "control.adrc.bandwidth_hz"),
        observer_bandwidth_rad_s=2 * np.pi * model.per_kind(a.observer_bandwidth_hz, "control.adrc.observer_bandwidth_hz"),
        b0=a.b0_scale / model.inertia,
        torque_limit=model.torque_limit,
        dt=cfg.sim.control_dt,
        input_delay_steps=a.input_delay_steps if a.input_delay_steps is not None else bus_delay_steps(cfg),
    )


def bus_delay_steps(cfg: Config) -> int:
    """Control steps from a torque command to its effect on the measured q: the command bus's
    delay plus the joint-state bus's (plus jitter), each rounded up to physics steps (a message
    is seen at the first step at or after its arrival), in control steps."""
    b = cfg.buses
    if not b.enabled:
        return 0
    steps = sum(
        int(np.ceil((bus.delay_s + bus.jitter_s) / cfg.sim.physics_dt - 1e-9))
        for bus in (b.command, b.joint_state) if bus.enabled
    )
    return int(np.ceil(steps * cfg.sim.physics_dt / cfg.sim.control_dt - 1e-9))


def make_fopid(cfg: Config, model: JointModel) -> JointController:
    """control.fopid in the arithmetic of control.numeric: control/fopid.py (float64) or
    control/numeric_fopid.py (float32; Q15, Q31 sized for fopid_peaks_from_bounds)."""
    gains, numeric, dt = _fopid_gains(cfg, model), cfg.control.numeric, cfg.sim.control_dt
    if numeric == "float32":
        return Float32Fopid(gains, model.torque_limit, dt)
    if numeric in Q_BITS:
        peaks = fopid_peaks_from_bounds(gains, model.torque_limit, position_bound_rad(cfg, model),
                                        np.full(len(model.torque_limit), model.no_load_speed), dt)
        return QFopid(gains, model.torque_limit, dt, fopid_scaling_from_peaks(peaks, Q_BITS[numeric]))
    return FractionalPid(gains, model.torque_limit, dt)


def _fopid_gains(cfg: Config, model: JointModel) -> FopidGains:
    f = cfg.control.fopid
    gains = FopidGains(
        kp=model.per_kind(f.kp, "control.fopid.kp"), ki=model.per_kind(f.ki, "control.fopid.ki"), kd=model.per_kind(f.kd, "control.fopid.kd"), lam=f.lam, mu=f.mu,
        method=f.method, memory=f.memory, oustaloup_order=f.oustaloup_order,
        oustaloup_band_rad_s=tuple(f.oustaloup_band_rad_s), derivative_filter_hz=f.derivative_filter_hz or None,
        integral_limit=f.integral_limit, anti_windup=f.anti_windup, back_calculation_gain=f.back_calculation_gain,
        derivative_on=f.derivative_on,
    )
    return gains


def make_hybrid(cfg: Config, model: JointModel) -> HybridController:
    h = cfg.control.hybrid
    walking, standing = make_controller(cfg, model, h.walking), make_controller(cfg, model, h.standing)
    return HybridController((walking, standing), transfer_s=h.transfer_s)


def make_safety_monitor(cfg: Config, model: JointModel, inner: JointController) -> SafetyMonitor:
    s = cfg.control.safety
    speed = s.speed_limit_rad_s if s.speed_limit_rad_s is not None else model.no_load_speed
    n = len(model.torque_limit)
    return SafetyMonitor(
        inner,
        joint_names=list(model.joint_names),
        q_min=model.q_lower - s.position_margin_rad,
        q_max=model.q_upper + s.position_margin_rad,
        qd_max=np.full(n, speed),
        torque_trip=None if s.torque_trip is None else np.full(n, s.torque_trip),
        trip_after_steps=s.consecutive,
        k_damp=s.damping,
    )


def make_velocity_observer(cfg: Config, model: JointModel) -> LinearEso:
    """The ESO the loop runs when ``control.velocity_source = "eso"``: b0 = 1/J_nominal."""
    return LinearEso(2 * np.pi * cfg.control.eso.bandwidth_hz, 1.0 / model.inertia, cfg.sim.control_dt, len(model.inertia))


BUILDERS = {  # one per name of core/config/control.py CONTROLLERS, checked here at import
    "pid": make_pid, "smc": make_smc, "task_smc": make_task_smc, "adrc": make_adrc, "fopid": make_fopid,
    "hybrid": make_hybrid,
}
check_builders(BUILDERS, "legsim.sim.controllers.BUILDERS")


def find_wrapped(controller, kind):
    """``controller`` or the controller it wraps (safety monitor → inner) if it is a ``kind``."""
    while controller is not None:
        if isinstance(controller, kind):
            return controller
        controller = getattr(controller, "inner", None)
    return None


def find_monitor(controller):
    """The safety monitor around ``controller``: a SafetyMonitor, or the CompiledController whose
    C runs one (both have ``events`` and ``ignore``); None without one."""
    if isinstance(controller, CompiledController):
        return controller if controller.has_safety else None
    return find_wrapped(controller, SafetyMonitor)


def safety_events(controller) -> list[dict]:
    """The event log of the safety monitor around ``controller`` (empty without one)."""
    monitor = find_monitor(controller)
    return [] if monitor is None else list(monitor.events)
