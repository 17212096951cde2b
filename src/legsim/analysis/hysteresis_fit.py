"""Identification of the motor hysteresis (physics/actuation/hysteresis.py) from a measured torque-current
loop: the Prandtl–Ishlinskii weights by non-negative least squares (scipy.optimize.nnls).

Beyond the pinch (|i| ≥ d, and d = Σ w_k r_k never exceeds the largest radius) the model is linear
in its weights: τ = Kt·N · Σ_k w_k P_(r_k)[i], so with the plays' states along the measured
current as columns, nnls gives the coefficients c_k = Kt·N·w_k ≥ 0 from the samples with |i| at or
above the largest radius; their sum is the measured torque constant Kt·N and c_k/Σc the relative
weights. The plays start demagnetised, so the record should start at zero current (or after a
large excursion, which erases the earlier history). A radius whose play never moves along the
record (larger than half the current's swings) cannot be seen and gets weight 0.
"""

from dataclasses import dataclass

import numpy as np
from scipy.optimize import nnls

from legsim.physics.actuation.hysteresis import HysteresisParams, play_states, torque_current_response


@dataclass(frozen=True)
class HysteresisFit:
    """The identified operator: radii (K,) [A] and weights (K,) [-] (sum 1), the torque constant
    Kt·N [N·m/A], the reproduced torque (T,) [N·m] along the record (pinch included), its RMS and
    largest error against the measured torque [N·m], and the number of samples fitted."""

    radii_a: np.ndarray
    weights: np.ndarray
    torque_per_amp: float
    model_torque_nm: np.ndarray
    rms_error_nm: float
    max_error_nm: float
    samples_fitted: int


def fit_hysteresis(current_a: np.ndarray, torque_nm: np.ndarray, radii_a: np.ndarray) -> HysteresisFit:
    """Weights of the plays with radii (K,) [A] (increasing, ≥ 0) from the measured current (T,)
    [A] and torque (T,) [N·m]. ValueError when the record cannot determine them."""
    current, torque, radii = (np.asarray(a, float) for a in (current_a, torque_nm, radii_a))
    if current.shape != torque.shape or current.ndim != 1:
        raise ValueError(f"current and torque must be equally long sequences, got {current.shape} and {torque.shape}")
    used = np.abs(current) >= radii[-1]
    if used.sum() < 2 * radii.size:
        raise ValueError(
            f"only {int(used.sum())} samples have |current| >= the largest radius {radii[-1]:g} A; "
            f"{2 * radii.size} or more are needed for {radii.size} plays"
        )
    coefficients, _ = nnls(play_states(radii, current)[used], torque[used])
    torque_per_amp = float(coefficients.sum())
    if torque_per_amp <= 0:
        raise ValueError("the torque does not grow with the current: no positive torque constant fits the record")
    weights = coefficients / torque_per_amp
    fitted = HysteresisParams(tuple(radii.tolist()), tuple(weights.tolist()))
    model = torque_per_amp * torque_current_response(fitted.table(), current)
    error = model - torque
    return HysteresisFit(
        radii, weights, torque_per_amp, model, float(np.sqrt(np.mean(error**2))), float(np.max(np.abs(error))),
        int(used.sum()),
    )
