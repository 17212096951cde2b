"""Tune the FOPID for a phase margin at a gain crossover, and the integer PID of the same bandwidth.

FOPID (seed 001 §4.1; Monje, Vinagre, Chen, Feliu, Lanusse, Sabatier, "Proposals for fractional
PI^λD^μ tuning", FDA 2004): with λ and ki given, find kp, kd, μ such that at the gain crossover ω_c

    |L(ω_c)| = 1,   ∠L(ω_c) = −180° + PM,   d∠L/d ln ω (ω_c) = 0   (iso-damping: flat phase)

on the implemented controller's response (FractionalPid.frequency_response, with its
Grünwald-Letnikov memory or Oustaloup band and its D filter, times the discretised plant). C is
linear in kp and kd, C = kp + kd·D(ω) + ki·I(ω) with D = F·D^μ and I = I^λ as implemented, so for
each μ the first two conditions fix kp and kd through one complex (two real) linear equation

    kp + kd·D(ω_c) = C* − ki·I(ω_c),   C* = exp(j(PM − 180°)) / P_d(ω_c),

and the flat phase is one scalar equation in μ, solved by scipy.optimize.brentq between the sign
changes of the phase slope over μ in (0, 1.5) where kp, kd ≥ 0. λ is held (control.fopid.lam,
default 0.9): three conditions do not determine a fourth unknown, and λ acts only through ki.

Integer PID of the same bandwidth: the same controller with integer orders, λ = μ = 1 (the
discrete PID kp·e + ki·Σe·dt + kd·Δe/dt, derivative on the error like the FOPID), with kp and kd
from the same two conditions |L(ω_c)| = 1 and ∠L(ω_c) = −180° + PM at the same ω_c. Both loops
then have the same crossover (speed of response, noise pass band) and the same phase margin on
the nominal plant, and the same structure; what the integer orders cannot also give is the flat
phase, i.e. the FOPID's claimed robustness of the damping to changes of the loop gain (seed 001
§1: the swing leg's inertia changes by > 300 %). :func:`inertia_scan` measures that.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from legsim.analysis.joint_loop import JointLoop
from legsim.core.config import Config
from legsim.core.errors import LegsimInputError
from legsim.core.layout import QUADRUPED, RobotLayout
from legsim.sim.controllers import JointModel, make_controller

MU_GRID = np.linspace(0.02, 1.48, 74)  # derivative orders scanned for sign changes of the phase slope
SLOPE_STEP = 1e-4  # half-width of the central difference in ln ω


@dataclass(frozen=True)
class FopidTuning:
    """kp [N·m/rad], kd [N·m·s^μ/rad], mu, lam, ki [N·m/(rad·s^λ)] of the analysed joint's kind;
    the target crossover_rad_s [rad/s] and phase_margin_deg [deg]; phase_slope_rad the remaining
    d∠L/d ln ω at ω_c [rad] (0 when iso_damping); cfg the config carrying the tuned gains."""

    kp: float
    kd: float
    mu: float
    lam: float
    ki: float
    crossover_rad_s: float
    phase_margin_deg: float
    phase_slope_rad: float
    iso_damping: bool
    cfg: Config

    def as_dict(self) -> dict:
        """The tuned numbers and the ``--set`` overrides that reproduce them."""
        f = self.cfg.control.fopid
        return {
            "kp": self.kp, "kd": self.kd, "mu": self.mu, "lam": self.lam, "ki": self.ki,
            "target_crossover_hz": self.crossover_rad_s / (2 * np.pi),
            "target_phase_margin_deg": self.phase_margin_deg,
            "phase_slope_rad": self.phase_slope_rad, "iso_damping": self.iso_damping,
            "set": [f"control.fopid.kp={list(f.kp)}", f"control.fopid.kd={list(f.kd)}", f"control.fopid.mu={f.mu}"],
        }


def tune_fopid(cfg: Config, model: JointModel, loop: JointLoop, pm_deg: float, crossover_rad_s: float) -> FopidTuning:
    """kp, kd, μ of the analysed joint's kind for phase margin pm_deg [deg] at crossover_rad_s
    [rad/s] on loop's plant (module docstring). With several flat-phase solutions the μ nearest
    the configured one wins; with none, the feasible μ of the smallest |slope| (iso_damping False)."""
    tuner = _Tuner(cfg, model, loop, pm_deg, crossover_rad_s)
    feasible = [mu for mu in MU_GRID if min(tuner.gains(mu)) >= 0.0]
    if not feasible:
        raise LegsimInputError(f"no FOPID with kp, kd >= 0 reaches PM {pm_deg:g} deg at {crossover_rad_s:g} rad/s")
    slopes = [tuner.slope(mu) for mu in feasible]
    step = MU_GRID[1] - MU_GRID[0]
    roots = [
        brentq(tuner.slope, a, b, xtol=1e-10)
        for a, b, sa, sb in zip(feasible, feasible[1:], slopes, slopes[1:])
        if sa * sb < 0.0 and b - a < 1.5 * step
    ]
    mu = min(roots, key=lambda r: abs(r - cfg.control.fopid.mu)) if roots else feasible[int(np.argmin(np.abs(slopes)))]
    kp, kd = tuner.gains(mu)
    tuned = tuner.config(mu)
    ki = float(model.per_kind(tuned.control.fopid.ki, "control.fopid.ki")[loop.joint])
    return FopidTuning(kp, kd, float(mu), tuned.control.fopid.lam, ki, crossover_rad_s, pm_deg, tuner.slope(mu),
                       bool(roots), tuned)


class _Tuner:
    """The two linear conditions and the phase slope of the FOPID loop, as functions of μ."""

    def __init__(self, cfg: Config, model: JointModel, loop: JointLoop, pm_deg: float, crossover_rad_s: float):
        self.cfg, self.model, self.loop, self.pm_deg = cfg, model, loop, pm_deg
        self.omega = np.array([crossover_rad_s])
        self.plant = loop.plant_response(self.omega)[0]

    def gains(self, mu: float) -> tuple[float, float]:
        """kp, kd with |L(ω_c)| = 1 and ∠L(ω_c) = PM − 180° for derivative order mu."""
        base = self._c(with_fopid(self.cfg, self.loop.joint, 0.0, 0.0, mu, self.model.layout), self.omega)[0]  # ki·I
        d = self._c(with_fopid(self.cfg, self.loop.joint, 0.0, 1.0, mu, self.model.layout), self.omega)[0] - base
        wanted = np.exp(1j * np.deg2rad(self.pm_deg - 180.0)) / self.plant - base
        kd = wanted.imag / d.imag
        return float(wanted.real - kd * d.real), float(kd)

    def config(self, mu: float) -> Config:
        """The config with the kp, kd of :meth:`gains` and mu."""
        return with_fopid(self.cfg, self.loop.joint, *self.gains(mu), mu, self.model.layout)

    def slope(self, mu: float) -> float:
        """d∠L/d ln ω at ω_c [rad] of the loop tuned for mu (central difference of the phase)."""
        w = self.omega[0] * np.exp(np.array([-SLOPE_STEP, SLOPE_STEP]))
        response = self._c(self.config(mu), w) * self.loop.plant_response(w)
        return float(np.angle(response[1] / response[0]) / (2 * SLOPE_STEP))

    def _c(self, cfg: Config, omega: np.ndarray) -> np.ndarray:
        return make_controller(cfg, self.model, "fopid").frequency_response(omega)[self.loop.joint]


def integer_order_pid(cfg: Config, model: JointModel, loop: JointLoop, pm_deg: float, crossover_rad_s: float):
    """(config whose FOPID has λ = μ = 1 and the kp, kd of the analysed joint's kind that give phase
    margin pm_deg [deg] at crossover_rad_s [rad/s], kp, kd) — the integer PID of the same bandwidth."""
    integer = _with_section(cfg, "fopid", lam=1.0)
    tuner = _Tuner(integer, model, loop, pm_deg, crossover_rad_s)
    kp, kd = tuner.gains(1.0)
    if min(kp, kd) < 0.0:
        raise LegsimInputError(f"no integer PID with kp, kd >= 0 reaches PM {pm_deg:g} deg at {crossover_rad_s:g} rad/s")
    return tuner.config(1.0), kp, kd


def with_fopid(cfg: Config, joint: int, kp: float, kd: float, mu: float, layout: RobotLayout = QUADRUPED) -> Config:
    """cfg with control.fopid's kp, kd of joint's kind (in the robot's layout) and its mu replaced."""
    f = cfg.control.fopid
    return _with_section(cfg, "fopid", kp=_set_kind(f.kp, joint, kp, layout), kd=_set_kind(f.kd, joint, kd, layout),
                         mu=float(mu))


def _set_kind(value, joint: int, new: float, layout: RobotLayout) -> tuple[float, ...]:
    """A per-kind config value (scalar or one per joint kind) with joint's kind set to new."""
    n_kinds = len(layout.joint_kinds)
    values = [float(v) for v in layout.per_kind(value)[:n_kinds]]
    values[joint % n_kinds] = float(new)
    return tuple(values)


def _with_section(cfg: Config, name: str, **updates) -> Config:
    control = cfg.control
    section = getattr(control, name).model_copy(update=updates)
    return cfg.model_copy(update={"control": control.model_copy(update={name: section})})
