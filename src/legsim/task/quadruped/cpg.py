"""A central pattern generator: one oscillator per leg, coupled toward the gait's phase offsets
(``gait.clock = "cpg"``; seed 002 §4.2 Kuramoto coupling, seed 003 §3.1 Van der Pol CPG with a
terrain factor).

Leg phases θ_i [rad] (leg phase = θ_i / 2π mod 1) with the target differences
Δ_ij = 2π(offset_j − offset_i). The coupling k is given per cycle: the network's coupling rate is
k·ω/N (ω = 2πf, N = 4 legs), so the pattern locks in the same number of cycles at any frequency.

- kuramoto (phases only):  θ̇_i = ω + (kω/N) Σ_j sin(θ_j − θ_i − Δ_ij)
- hopf (z_i = x_i + i·y_i, radius √μ):
      ż_i = (α(μ − |z_i|²) + iω) z_i + (kω/N) Σ_j (e^{−iΔ_ij} z_j − z_i)
  on the limit cycle its phase obeys the Kuramoto equation above;
- van_der_pol (x_i, v_i):  ẍ_i − μ(1 − x_i²)ẋ_i + ω²x_i = (kω/N) Σ_j (rotated neighbour − own) velocity
  term, the neighbour's state rotated by −Δ_ij in the (x, −ẋ/ω) plane; the phase θ_i = atan2(−ẋ/ω, x).

Linearised about the locked pattern (all four legs coupled to each other) the phase errors
e = θ − θ* obey ė = −(kω/N)·L·e with L the complete graph's Laplacian (eigenvalues 0, N, N, N):
every error between legs decays as exp(−kω·t), a factor exp(−2πk) per cycle (k = 0.5: 0.043).

Terrain factor (seed 003: k_terrain ∈ [0.1, 1.5], larger on slopes over 5°): from the estimated
slope α and roughness σ (the RMS of the stance feet about their fitted plane),

    k_terrain = clip(1 + max(0, α − 5°)/(20°)·0.5 + σ/0.04 m·0.25, 0.1, 1.5)

multiplies the frequency (shorter stances on a slope, earlier swings) and the step height.
"""

import numpy as np
from numba import njit

from legsim.task.quadruped.gait import GaitParams
from legsim.task.quadruped.gaits import FixedClock, wrapped

OSCILLATORS = ("kuramoto", "hopf", "van_der_pol")
N_LEGS = 4
SUBSTEP_S = 1e-3  # [s] integration step (explicit Euler) inside a planner tick
HOPF_ALPHA = 10.0  # [1/s] Hopf radius convergence rate
HOPF_MU = 1.0  # squared radius of the Hopf limit cycle
VDP_MU = 0.3  # Van der Pol nonlinearity (small: a near-circular, near-uniform-phase limit cycle)
TERRAIN_FACTOR_RANGE = (0.1, 1.5)
TERRAIN_BLEND = 0.02  # [-] per planner tick: a ~0.5 s time constant at 100 Hz


def terrain_factor(slope_rad: float, roughness_m: float) -> float:
    """Seed 003's k_terrain from the estimated slope [rad] and roughness [m] (module docstring)."""
    slope_deg = np.degrees(abs(slope_rad))
    k = 1.0 + max(0.0, slope_deg - 5.0) / 20.0 * 0.5 + roughness_m / 0.04 * 0.25
    return float(np.clip(k, *TERRAIN_FACTOR_RANGE))


def ground_slope(feet_w: np.ndarray) -> tuple[float, float]:
    """Plane z = a·x + b·y + c fitted to the stance feet (k, 3) [m], k ≥ 3 (world-aligned axes):
    (slope atan(√(a² + b²)) [rad], RMS residual [m]); (0, 0) for fewer than three feet."""
    if feet_w.shape[0] < 3:
        return 0.0, 0.0
    a = np.column_stack([feet_w[:, 0], feet_w[:, 1], np.ones(len(feet_w))])
    coef, *_ = np.linalg.lstsq(a, feet_w[:, 2], rcond=None)
    residual = feet_w[:, 2] - a @ coef
    return float(np.arctan(np.hypot(coef[0], coef[1]))), float(np.sqrt(np.mean(residual**2)))


@njit(cache=True)
def _kuramoto_step(theta, target, omega, rate, dt):
    """θ (4,) [rad] one Euler step: θ̇_i = ω + rate·Σ_j sin(θ_j − θ_i − Δ_ij), Δ from target (4,)."""
    n = theta.shape[0]
    d = np.empty(n)
    for i in range(n):
        s = 0.0
        for j in range(n):
            s += np.sin(theta[j] - theta[i] - (target[j] - target[i]))
        d[i] = omega + rate * s
    theta += d * dt


@njit(cache=True)
def _hopf_step(x, y, target, omega, rate, dt):
    """(x, y) (4,) one Euler step of the coupled Hopf oscillators (module docstring)."""
    n = x.shape[0]
    dx, dy = np.empty(n), np.empty(n)
    for i in range(n):
        grow = HOPF_ALPHA * (HOPF_MU - x[i] * x[i] - y[i] * y[i])
        cx, cy = 0.0, 0.0
        for j in range(n):
            delta = target[j] - target[i]
            c, s = np.cos(delta), np.sin(delta)
            cx += c * x[j] + s * y[j] - x[i]  # e^{−iΔ} z_j − z_i
            cy += -s * x[j] + c * y[j] - y[i]
        dx[i] = grow * x[i] - omega * y[i] + rate * cx
        dy[i] = grow * y[i] + omega * x[i] + rate * cy
    x += dx * dt
    y += dy * dt


@njit(cache=True)
def _van_der_pol_step(x, v, target, omega, rate, dt):
    """(x, ẋ) (4,) one semi-implicit Euler step of the coupled Van der Pol oscillators; the
    coupling pulls each (x, −ẋ/ω) toward its neighbours' rotated by −Δ_ij (phase-advanced)."""
    n = x.shape[0]
    acc = np.empty(n)
    for i in range(n):
        px, py = x[i], -v[i] / omega
        cx, cy = 0.0, 0.0
        for j in range(n):
            delta = target[j] - target[i]
            c, s = np.cos(delta), np.sin(delta)
            qx, qy = x[j], -v[j] / omega
            cx += c * qx + s * qy - px
            cy += -s * qx + c * qy - py
        # the coupling as a velocity of the point (x, −ẋ/ω): ẋ gets rate·cx, ẍ gets −ω·rate·cy
        acc[i] = VDP_MU * omega * (1.0 - x[i] * x[i]) * v[i] - omega * omega * x[i] - omega * rate * cy
        x[i] += dt * rate * cx
    v += acc * dt
    x += v * dt


class CpgClock(FixedClock):
    """The fixed clock's interface (advance, offsets, duty, frequency) with the leg phases from the
    oscillator network. oscillator: one of OSCILLATORS; coupling k [-] (per cycle); initial_phases
    (4,) [cycles] (default: the gait's offsets, locked); terrain_adaptive: whether
    :meth:`sense_terrain` sets the terrain factor."""

    def __init__(self, gait: GaitParams, dt: float, oscillator: str, coupling: float,
                 initial_phases: np.ndarray | None = None, terrain_adaptive: bool = False):
        self.oscillator, self.coupling = oscillator, float(coupling)
        self.terrain_adaptive = terrain_adaptive  # whether sense_terrain scales frequency and step height
        self.frequency_scale = 1.0  # the terrain factor (1: flat)
        self._initial = None if initial_phases is None else np.asarray(initial_phases, dtype=float)
        super().__init__(gait, dt)

    def start(self, gait: GaitParams) -> None:
        super().start(gait)
        phases = self.offsets if self._initial is None else self._initial
        self.theta = 2 * np.pi * np.asarray(phases, dtype=float).copy()
        radius = 2.0 if self.oscillator == "van_der_pol" else np.sqrt(HOPF_MU)
        self.x = radius * np.cos(self.theta)
        self.y = radius * np.sin(self.theta)  # hopf: y; van der pol: −ẋ/ω
        self.target = 2 * np.pi * np.asarray(gait.phase_offset, dtype=float)
        self._tick = 0

    def change(self, gait: GaitParams, tick: int) -> None:
        """The coupling's target offsets, duty and frequency blend to the new gait's over a cycle
        as in the fixed clock (the network follows the moving target: a target switched at once
        can put a leg pair exactly on the unstable anti-phase equilibrium, trot to pace, where
        sin(π) = 0 and nothing moves it)."""
        target_now = self.target / (2 * np.pi)
        super().change(gait, tick)
        t0, ticks, _, _, duty0, f0 = self._blend
        self._blend = (t0, ticks, target_now, wrapped(np.asarray(gait.phase_offset, dtype=float) - target_now),
                       duty0, f0)

    def advance(self, tick: int) -> float:
        """Integrates the network to ``tick``; phase 0 and offsets = the legs' phases, so the
        planner's (φ + offset_i) mod 1 is leg i's oscillator phase."""
        if self._blend is not None:
            super().advance(tick)  # the blended offsets are the target's
            self.target = 2 * np.pi * self.offsets
        steps = max(1, round(self.dt / SUBSTEP_S))
        h = self.dt / steps
        omega = 2 * np.pi * self.frequency * self.frequency_scale
        rate = self.coupling * omega / N_LEGS
        for _ in range(steps if tick > self._tick else 0):
            self.step(omega, rate, h)
        self._tick = tick
        self.phase = 0.0
        self.offsets = self.phases_cycles()
        return 0.0

    def step(self, omega: float, rate: float, h: float) -> None:
        """One integration step h [s] of the network at ω [rad/s] with coupling rate [1/s]."""
        if self.oscillator == "kuramoto":
            _kuramoto_step(self.theta, self.target, omega, rate, h)
            return
        if self.oscillator == "hopf":
            _hopf_step(self.x, self.y, self.target, omega, rate, h)
        else:
            v = -omega * self.y
            _van_der_pol_step(self.x, v, self.target, omega, rate, h)
            self.y[:] = -v / omega
        self.theta = np.arctan2(self.y, self.x)

    def sense_terrain(self, stance_feet_w: np.ndarray) -> float:
        """The terrain factor (low-passed, TERRAIN_BLEND per planner tick) from the stance feet
        (k, 3) [m] in yaw-free world axes; returns it (1 when not terrain-adaptive)."""
        if self.terrain_adaptive:
            target = terrain_factor(*ground_slope(stance_feet_w))
            self.frequency_scale += TERRAIN_BLEND * (target - self.frequency_scale)
        return self.frequency_scale

    def phases_cycles(self) -> np.ndarray:
        """(4,) the legs' phases [cycles, 0..1)."""
        return (self.theta / (2 * np.pi)) % 1.0


def pattern_error(phases_cycles: np.ndarray, offsets: np.ndarray) -> float:
    """The largest |(φ_j − φ_i) − (offset_j − offset_i)| over leg pairs, wrapped [cycles]."""
    rel = np.asarray(phases_cycles) - np.asarray(offsets)
    diff = rel[None, :] - rel[:, None]
    return float(np.max(np.abs((diff + 0.5) % 1.0 - 0.5)))
