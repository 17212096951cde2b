"""Figures of a joint-loop analysis: bode.png (the loop L with its margins) and step.png (the
closed-loop step with its rise, settling and overshoot marks, torque below), one curve per
analysed controller. Drawn on matplotlib's Agg canvas directly (no pyplot)."""

from pathlib import Path
from typing import Sequence

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from legsim.analysis.margins import Margins
from legsim.analysis.step_response import StepResponse

DPI = 100
FIGSIZE = (10, 7.5)  # [in]
SETTLING_BAND = 0.02  # ±2 % of the step, as step_info
RISE_LIMITS = (0.1, 0.9)  # fractions of the step bounding the rise time, as step_info
BODE_LOW_HZ = 0.1  # the Bode plot starts here (the margins use the whole grid)
STEP_VIEW = (0.3, 2.5)  # step plot spans max(0.3 s, 2.5 × the longest settling time), within the horizon


def write_bode(path: Path, omega_rad_s: np.ndarray, curves: Sequence[tuple[str, np.ndarray, Margins]]) -> None:
    """Magnitude [dB] and phase [deg] of L over frequency [Hz]; curves: (label, L (m,) on omega_rad_s
    (m,) [rad/s], margins); crossovers drawn dotted, PM and GM as bars to −180° and 0 dB."""
    fig = _figure()
    grid = fig.add_gridspec(2, 1, hspace=0.08, left=0.09, right=0.97, top=0.94, bottom=0.08)
    mag, phase = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    mag.sharex(phase)
    shown = omega_rad_s >= 2 * np.pi * BODE_LOW_HZ
    f_hz = omega_rad_s[shown] / (2 * np.pi)
    for i, (label, response, margins) in enumerate(curves):
        colour = f"C{i}"
        phase_deg = _phase_branch(response, omega_rad_s, margins.crossover_rad_s)
        mag.semilogx(f_hz, 20 * np.log10(np.abs(response[shown])), color=colour, label=label)
        phase.semilogx(f_hz, phase_deg[shown], color=colour, label=label)
        _mark_margins(mag, phase, omega_rad_s, response, phase_deg, margins, i)
    mag.axhline(0.0, color="k", lw=0.8)
    phase.axhline(-180.0, color="k", lw=0.8)
    mag.set_ylabel("|L| [dB]")
    phase.set_ylabel("∠L [deg]")
    phase.set_xlabel("frequency [Hz]")
    mag.set_title("open loop L = C·P (discrete, z = exp(jωT))")
    for ax in (mag, phase):
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    mag.tick_params(labelbottom=False)
    fig.savefig(path, dpi=DPI)


def write_step(path: Path, steps: Sequence[tuple[str, StepResponse]]) -> None:
    """Joint angle [rad] and torque [N·m] over time [s] for each (label, step response), with the
    ±2 % band, the 10 %/90 % rise points, the settling time and the overshoot peak."""
    fig = _figure()
    grid = fig.add_gridspec(2, 1, height_ratios=(2, 1), hspace=0.08, left=0.09, right=0.97, top=0.94, bottom=0.08)
    angle, torque = fig.add_subplot(grid[0]), fig.add_subplot(grid[1])
    angle.sharex(torque)
    step_rad = steps[0][1].step_rad
    angle.axhline(step_rad, color="k", lw=0.8, ls="--", label=f"reference {step_rad:g} rad")
    angle.axhspan(step_rad * (1 - SETTLING_BAND), step_rad * (1 + SETTLING_BAND), color="0.85", label="±2 % band")
    for i, (label, step) in enumerate(steps):
        _draw_step(angle, torque, step, label, f"C{i}")
        angle.text(0.98, 0.30 - 0.07 * i, _metrics_text(label, step.metrics()), color=f"C{i}", fontsize=8,
                   ha="right", transform=angle.transAxes)
    torque.set_xlim(0.0, _step_view_s([step for _, step in steps]))
    limit = steps[0][1].torque_limit_nm
    for sign in (1, -1):
        torque.axhline(sign * limit, color="r", ls="--", lw=1, label="torque limit" if sign > 0 else None)
    angle.set_ylabel("joint angle [rad]")
    torque.set_ylabel("torque command [N·m]")
    torque.set_xlabel("time [s]")
    angle.set_title(f"closed-loop step of {step_rad:g} rad")
    for ax in (angle, torque):
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize=8)
    angle.tick_params(labelbottom=False)
    fig.savefig(path, dpi=DPI)


def _figure() -> Figure:
    fig = Figure(figsize=FIGSIZE)
    FigureCanvasAgg(fig)
    return fig


def _phase_branch(response: np.ndarray, omega_rad_s: np.ndarray, crossover_rad_s: float) -> np.ndarray:
    """Unwrapped phase [deg], shifted by a multiple of 360° so that it lies in (−360°, 0°] at the
    crossover (or at the Nyquist end without one)."""
    phase_deg = np.rad2deg(np.unwrap(np.angle(response)))
    at = -1 if not np.isfinite(crossover_rad_s) else int(np.argmin(np.abs(omega_rad_s - crossover_rad_s)))
    return phase_deg - 360.0 * np.ceil(phase_deg[at] / 360.0)


def _mark_margins(mag: Axes, phase: Axes, omega, response, phase_deg, margins: Margins, index: int) -> None:
    """Crossover lines, PM and GM bars of curve number index, and their values listed bottom left."""
    colour, text_y = f"C{index}", 0.05 + 0.07 * index  # [axes fraction]
    if np.isfinite(margins.crossover_rad_s):
        f_c = margins.crossover_rad_s / (2 * np.pi)
        phase_c = float(np.interp(margins.crossover_rad_s, omega, phase_deg))
        for ax in (mag, phase):
            ax.axvline(f_c, color=colour, ls=":", lw=1)
        phase.plot([f_c, f_c], [-180.0, phase_c], color=colour, lw=3, alpha=0.6)
        phase.text(0.02, text_y, f"PM {margins.phase_margin_deg:.1f}° at {f_c:.3g} Hz", color=colour, fontsize=8,
                   transform=phase.transAxes)
    if np.isfinite(margins.phase_crossover_rad_s):
        f_180 = margins.phase_crossover_rad_s / (2 * np.pi)
        mag_db = float(np.interp(margins.phase_crossover_rad_s, omega, 20 * np.log10(np.abs(response))))
        mag.plot([f_180, f_180], [0.0, mag_db], color=colour, lw=3, alpha=0.6)
        mag.text(0.02, text_y, f"GM {margins.gain_margin_db:.1f} dB at {f_180:.3g} Hz", color=colour, fontsize=8,
                 transform=mag.transAxes)


def _draw_step(angle: Axes, torque: Axes, step: StepResponse, label: str, colour: str) -> None:
    t, y = step.time_s, step.angle_rad
    metrics = step.metrics()
    angle.plot(t, y, color=colour, label=label)
    torque.plot(t, step.torque_nm, color=colour, label=label)
    sign = np.sign(step.step_rad)
    for fraction in RISE_LIMITS:
        reached = np.nonzero(sign * (y - fraction * step.step_rad) >= 0)[0]
        if len(reached):
            angle.plot(t[reached[0]], y[reached[0]], "o", color=colour, ms=4)
    if np.isfinite(metrics["settling_time_s"]):
        angle.axvline(metrics["settling_time_s"], color=colour, ls=":", lw=1)
    if metrics["overshoot_pct"] > 0.0:
        peak = int(np.argmax(sign * y))
        angle.plot(t[peak], y[peak], "v", color=colour, ms=6)


def _step_view_s(steps: Sequence[StepResponse]) -> float:
    """End of the step plot's time axis [s]: the whole horizon unless every response settled."""
    horizon_s = float(steps[0].time_s[-1])
    settled = [s.metrics()["settling_time_s"] for s in steps]
    if not all(np.isfinite(settled)):
        return horizon_s
    return min(horizon_s, max(STEP_VIEW[0], STEP_VIEW[1] * max(settled)))


def _metrics_text(label: str, metrics: dict) -> str:
    settling_s = metrics["settling_time_s"]
    settling = f"{1e3 * settling_s:.0f} ms" if np.isfinite(settling_s) else "not settled"
    return (f"{label}: rise {1e3 * metrics['rise_time_s']:.0f} ms (dots), settling 2 % {settling} (dotted), "
            f"overshoot {metrics['overshoot_pct']:.1f} % (triangle)")
