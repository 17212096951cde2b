"""Fractional-order operators (control/fractional.py) against closed forms.

    GL:  D^α x_t ≈ h^(−α)·Σ_(k=0..N−1) w_k x_(t−k),  w_0 = 1, w_k = w_(k−1)·(1 − (α+1)/k) = (−1)^k·C(α, k)
    RL derivative of t²:  D^α t² = 2·t^(2−α)/Γ(3−α);  GL error with full memory (Lubich):
                          −(α h/2)·D^(α+1) t² + O(h²) = −(α h/2)·2·t^(1−α)/Γ(2−α) + O(h²)
    partial sums of the weights:  Σ_(k=0..m) w_k = Γ(m+1−α)/(Γ(1−α)·Γ(m+1))
    short memory (Podlubny):  |E| ≤ M·L^(−α)/|Γ(1−α)|,  L = N·h
    Oustaloup: s^α ≈ ω_h^α·Π_(k=−N..N) (s + ω'_k)/(s + ω_k) on [ω_b, ω_h]; phase 90°·α, |·| = ω^α
"""

import math

import numpy as np
import pytest
import scipy.signal
import scipy.special

from legsim.control.filters import sos_channel_free_response, sos_channel_push
from legsim.control.fractional import (
    GrunwaldLetnikov,
    OustaloupOperator,
    gl_sum,
    gl_weights,
    oustaloup_zpk,
    short_memory_error_bound,
)

ALPHA = 0.85


def run_gl(alpha, n_terms, h, samples) -> np.ndarray:
    """Outputs (K, n) of a GL operator fed samples (K, n)."""
    op = GrunwaldLetnikov(alpha, n_terms, h, samples.shape[1])
    return np.array([op.step(x).copy() for x in samples])


# -- Grünwald-Letnikov ---------------------------------------------------------------------------
@pytest.mark.parametrize("alpha", [ALPHA, -0.9])
def test_gl_weights_follow_the_recursion_and_the_binomial_series(alpha):
    weights = gl_weights(alpha, 40)
    recursion = [1.0]
    for k in range(1, 40):
        recursion.append(recursion[-1] * (1.0 - (alpha + 1.0) / k))
    np.testing.assert_allclose(weights, recursion, rtol=1e-14)
    k = np.arange(40)
    np.testing.assert_allclose(weights, (-1.0) ** k * scipy.special.binom(alpha, k), rtol=1e-12, atol=1e-15)


def test_gl_derivative_of_t_squared_converges_at_first_order():
    """Full memory (N = t/h + 1 samples from t = 0): the error at t = 1 is below 1·h, matches the
    leading term −(α h/2)·2/Γ(2−α) = −0.9110·h, and halves when h halves."""
    exact = 2.0 / math.gamma(3.0 - ALPHA)
    assert exact == pytest.approx(1.863938, abs=1e-6)
    leading_per_h = -ALPHA / 2.0 * 2.0 / math.gamma(2.0 - ALPHA)
    errors = {}
    for h in (1e-2, 5e-3, 2.5e-3):
        n_steps = round(1.0 / h)
        t = np.arange(n_steps + 1) * h
        errors[h] = run_gl(ALPHA, n_steps + 1, h, (t**2)[:, None])[-1, 0] - exact
        print(f"h = {h:g}: GL error {errors[h]:+.6f}, error/h {errors[h] / h:+.5f}")
        assert abs(errors[h]) <= 1.0 * h
        assert errors[h] / h == pytest.approx(leading_per_h, rel=5e-3)
    assert errors[1e-2] / errors[5e-3] == pytest.approx(2.0, rel=0.01)
    assert errors[5e-3] / errors[2.5e-3] == pytest.approx(2.0, rel=0.01)


def test_short_memory_error_is_within_podlubnys_bound():
    """N = 100 at h = 1 ms (L = 0.1 s) against full memory over t = 0..1 s, |f| ≤ M = 1.

    For f = 1 every sample is 1, so the two outputs are h^(−α) times partial sums of the weights:
    E = h^(−α)·(S_99 − S_1000), S_m = Γ(m+1−α)/(Γ(1−α)Γ(m+1)); the bound is 0.1^(−0.85)/Γ(0.15)."""
    h, n_terms, n_steps = 1e-3, 100, 1000
    t = np.arange(n_steps + 1) * h
    samples = np.column_stack([np.ones_like(t), np.sin(2 * np.pi * 2.0 * t), np.cos(2 * np.pi * 0.5 * t)])
    short = run_gl(ALPHA, n_terms, h, samples)[-1]
    full = run_gl(ALPHA, n_steps + 1, h, samples)[-1]
    measured = np.abs(short - full)
    bound = short_memory_error_bound(ALPHA, n_terms, h, 1.0)
    print(f"short-memory error {np.round(measured, 4)} (1, sin 2 Hz, cos 0.5 Hz), bound {bound:.4f}")

    def partial_sum(m):
        return math.exp(math.lgamma(m + 1 - ALPHA) - math.lgamma(1 - ALPHA) - math.lgamma(m + 1))

    assert measured[0] == pytest.approx(h**-ALPHA * (partial_sum(99) - partial_sum(1000)), rel=1e-9)
    assert bound == pytest.approx(0.1**-ALPHA / math.gamma(1 - ALPHA), rel=1e-12)
    assert bound == pytest.approx(1.138, abs=1e-3)
    assert np.all(measured <= bound)


def test_short_memory_bound_is_zero_for_integer_orders_and_refused_for_integrals():
    assert short_memory_error_bound(1.0, 100, 1e-3, 1.0) == 0.0
    with pytest.raises(ValueError):
        short_memory_error_bound(-0.9, 100, 1e-3, 1.0)


def test_gl_frequency_response_is_the_steady_state_of_step():
    """After N samples of x_k = cos(ω k h) the FIR output is exactly Re(H(ω)·e^(jωkh))."""
    h, n_terms, omega = 1e-3, 100, np.array([3.0, 40.0, 700.0])
    op = GrunwaldLetnikov(ALPHA, n_terms, h, 3)
    response = op.frequency_response(omega)
    for k in range(300):
        y = op.step(np.cos(omega * k * h))
    np.testing.assert_allclose(y, np.real(response * np.exp(1j * omega * 299 * h)), rtol=1e-10, atol=1e-10)


def test_gl_split_into_memory_and_feedthrough():
    """gl_sum from term 1 on the row the next sample goes to, plus coeffs[0]·x, is the next output."""
    op = GrunwaldLetnikov(-0.9, 7, 1e-3, 2)
    rng = np.random.default_rng(1)
    for x in rng.normal(size=(20, 2)):
        memory = np.zeros(2)
        gl_sum(op.coeffs, op.history, (op.head[0] + 1) % 7, 1, memory)
        np.testing.assert_allclose(op.step(x), memory + op.feedthrough * x, rtol=1e-12, atol=1e-15)


# -- Oustaloup -----------------------------------------------------------------------------------
def test_oustaloup_zpk_has_the_recursive_structure():
    """2N+1 real pairs, ω'_k/ω_k = r^(−α/(2N+1)), ω'_(k+1)/ω'_k = r^(1/(2N+1)), gain ω_h^α."""
    zeros, poles, gain = oustaloup_zpk(ALPHA, 5, (1e-3, 1e3))
    assert len(zeros) == len(poles) == 11
    assert gain == pytest.approx(1e3**ALPHA)
    np.testing.assert_allclose(zeros / poles, 1e6 ** (-ALPHA / 11), rtol=1e-12)
    np.testing.assert_allclose(zeros[1:] / zeros[:-1], 1e6 ** (1 / 11), rtol=1e-12)


@pytest.mark.parametrize("alpha", [ALPHA, -0.9, 1.2, -1.2])
def test_oustaloup_continuous_matches_s_to_the_alpha_mid_band(alpha):
    """N = 5 on [1e-3, 1e3] rad/s: |G(jω)| within 1 % of ω^α on 1e-1..1e1 rad/s, phase within
    0.5° of 90°·α at 1 rad/s (|α| > 1: one more lead/lag pair)."""
    omega = np.logspace(-1, 1, 201)
    _, response = scipy.signal.freqs_zpk(*oustaloup_zpk(alpha, 5, (1e-3, 1e3)), omega)
    magnitude_error = np.max(np.abs(np.abs(response) / omega**alpha - 1.0))
    phase_error = np.degrees(np.angle(response[100])) - 90.0 * alpha
    print(f"alpha {alpha}: max |G|/ω^α − 1 = {magnitude_error:.2e}, phase error at 1 rad/s {phase_error:+.3f}°")
    assert magnitude_error < 0.01
    assert abs(phase_error) < 0.5


def test_discrete_oustaloup_agrees_with_the_continuous_filter_below_nyquist():
    """Tustin at 1 kHz: within 0.2 % and 0.05° of the continuous filter for ω ≤ 100 rad/s (Nyquist
    3142); prewarped to ω_p the two agree exactly at ω_p."""
    band, dt = (1e-3, 1e3), 1e-3
    omega = np.logspace(-3, 2, 51)
    _, continuous = scipy.signal.freqs_zpk(*oustaloup_zpk(ALPHA, 5, band), omega)
    ratio = OustaloupOperator(ALPHA, 5, band, dt, 1).frequency_response(omega) / continuous
    print(f"discrete/continuous: max |ratio − 1| {np.max(np.abs(ratio - 1)):.2e}, "
          f"max phase {np.max(np.abs(np.degrees(np.angle(ratio)))):.4f}°")
    assert np.max(np.abs(ratio - 1.0)) < 2e-3
    assert np.max(np.abs(np.degrees(np.angle(ratio)))) < 0.05
    warped = OustaloupOperator(ALPHA, 5, band, dt, 1, prewarp_rad_s=800.0).frequency_response([800.0])
    _, at_800 = scipy.signal.freqs_zpk(*oustaloup_zpk(ALPHA, 5, band), [800.0])
    assert warped[0] == pytest.approx(at_800[0], rel=1e-9)


def test_oustaloup_step_runs_the_sections_on_every_channel():
    """step() over 3 channels equals scipy's sosfilt of the same sections; the frequency response
    is that of the discrete zpk; the split free response + feedthrough·x is the pushed output."""
    op = OustaloupOperator(-0.9, 4, (1e-2, 1e3), 1e-3, 3)
    x = np.random.default_rng(2).normal(size=(400, 3))
    y = np.array([op.step(row).copy() for row in x])
    np.testing.assert_allclose(y, scipy.signal.sosfilt(op.sos, x, axis=0), rtol=1e-10, atol=1e-12)
    omega = np.array([0.5, 10.0, 300.0])
    _, expected = scipy.signal.freqz_zpk(*op.zpk, worN=omega * 1e-3)
    np.testing.assert_allclose(op.frequency_response(omega), expected, rtol=1e-9)
    free = sos_channel_free_response(op.sos, op.state, 1)
    assert sos_channel_push(op.sos, op.state, 1, 0.7) == pytest.approx(free + op.feedthrough * 0.7, rel=1e-12)
    op.reset()
    np.testing.assert_array_equal(op.state, 0.0)


def test_oustaloup_band_must_stay_below_nyquist():
    with pytest.raises(ValueError):
        OustaloupOperator(ALPHA, 5, (1e-2, 4e3), 1e-3, 1)
