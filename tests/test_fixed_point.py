"""legsim's Q15/Q31 arithmetic (control/fixed_point.py) against CMSIS-DSP itself: the ``cmsisdsp``
package (CMSIS-DSP's C built for the host) is the oracle, integers compared on 10^5 random inputs
that include full-scale ones (saturation in Q15, the wrap-around of CMSIS's Q31 accumulators)."""

import numpy as np
import pytest
from scipy import signal

from legsim.control import fixed_point as fp

N_SAMPLES = 100_000


@pytest.fixture
def dsp():
    return pytest.importorskip("cmsisdsp", reason="the CMSIS-DSP oracle: pip install cmsisdsp (the test extra)")


def _inputs(rng, bits: int) -> np.ndarray:
    """N_SAMPLES words: uniform over the word, with runs at ±full scale (a quarter of them)."""
    lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
    x = rng.integers(lo, hi, N_SAMPLES, endpoint=True)
    runs = rng.random(N_SAMPLES // 64) < 0.25
    for start in np.flatnonzero(runs) * 64:
        x[start:start + 64] = rng.choice([lo, hi])
    return x.astype(fp.WORD_DTYPES[bits])


@pytest.mark.parametrize("bits", [fp.Q15_BITS, fp.Q31_BITS])
def test_pid_matches_cmsis(bits, dsp):
    """y[n] = y[n−1] + A0 x[n] + A1 x[n−1] + A2 x[n−2], A0 = Kp + Ki + Kd, A1 = −Kp − 2Kd, A2 = Kd,
    with CMSIS's accumulator, shift and saturation (Q15) or wrap-around (Q31)."""
    rng = np.random.default_rng(bits)
    init, step = (fp.pid_q15_init, fp.pid_q15_step) if bits == fp.Q15_BITS else (fp.pid_q31_init, fp.pid_q31_step)
    oracle_init, oracle_step, instance = ((dsp.arm_pid_init_q15, dsp.arm_pid_q15, dsp.arm_pid_instance_q15)
                                          if bits == fp.Q15_BITS else
                                          (dsp.arm_pid_init_q31, dsp.arm_pid_q31, dsp.arm_pid_instance_q31))
    x = _inputs(rng, bits)
    full = 1 << (bits - 1)
    gain_sets = [(full // 4, full // 64, full // 8), tuple(int(g) for g in rng.integers(-full, full, 3))]
    for kp, ki, kd in gain_sets:  # moderate gains, then arbitrary ones (A0, A1 saturate)
        oracle = instance(Kp=kp, Ki=ki, Kd=kd)
        oracle_init(oracle, 1)
        assert (oracle.A0(), oracle.A1(), oracle.A2()) == tuple(init(kp, ki, kd))
        a0, a1, a2 = init(kp, ki, kd)
        state = np.zeros(3, dtype=np.int64)
        ours = np.array([step(a0, a1, a2, state, int(v)) for v in x[:N_SAMPLES // 2]])
        theirs = np.array([oracle_step(oracle, int(v)) for v in x[:N_SAMPLES // 2]])
        np.testing.assert_array_equal(ours, theirs)
        assert np.ptp(ours) > 0


@pytest.mark.parametrize("bits", [fp.Q15_BITS, fp.Q31_BITS])
def test_biquad_cascade_matches_cmsis(bits, dsp):
    """Two stages of a 4th-order Butterworth  as scipy designs it, quantised by
    fp.biquad_coefficients: y = Σ b x + a1 y[n−1] + a2 y[n−2] per stage, CMSIS's accumulator."""
    rng = np.random.default_rng(bits + 1)
    sos = signal.butter(4, 400.0, fs=1000.0, output="sos")
    coeffs, post_shift = fp.biquad_coefficients(sos, bits)
    peak = np.abs(sos[:, [0, 1, 2, 4, 5]]).max()  # 2.0 (b1 of a section), so postShift 2
    assert 2.0 ** (post_shift - 1) <= peak < 2.0**post_shift
    x = _inputs(rng, bits)
    dtype = fp.WORD_DTYPES[bits]
    if bits == fp.Q15_BITS:
        oracle, init, run, kernel = (dsp.arm_biquad_casd_df1_inst_q15(), dsp.arm_biquad_cascade_df1_init_q15,
                                     dsp.arm_biquad_cascade_df1_q15, fp.biquad_df1_q15)
    else:
        oracle, init, run, kernel = (dsp.arm_biquad_casd_df1_inst_q31(), dsp.arm_biquad_cascade_df1_init_q31,
                                     dsp.arm_biquad_cascade_df1_q31, fp.biquad_df1_q31)
    init(oracle, len(sos), coeffs.ravel().astype(dtype), np.zeros(4 * len(sos), dtype=dtype), post_shift)
    theirs = np.concatenate([run(oracle, block) for block in np.split(x, 10)])
    state = np.zeros((len(sos), 4, 1), dtype=np.int64)
    ours = np.array([kernel(coeffs, state, post_shift, 0, np.int64(v)) for v in x])
    np.testing.assert_array_equal(ours, theirs)
    full_scale = float(1 << (bits - 1))
    exact = signal.sosfilt(sos, x / full_scale) * full_scale
    assert np.any(np.abs(exact) > full_scale)  # the output overflowed: Q15 saturates, Q31 wraps
    if bits == fp.Q15_BITS:
        assert np.any(np.abs(ours) >= full_scale - 1)


def test_rescale_and_from_float_are_exact():
    """rescale(x, s) = sat(floor(x·2^−s)) and from_float = sat(nearest, ties away from zero),
    against Python's exact integers and fractions, shifts −70..70 included."""
    from fractions import Fraction
    import math

    rng = np.random.default_rng(7)
    for bits in (fp.Q15_BITS, fp.Q31_BITS):
        lo, hi = -(1 << (bits - 1)), (1 << (bits - 1)) - 1
        for x, s in zip(rng.integers(-(1 << 62), 1 << 62, 3000), rng.integers(-70, 71, 3000)):
            x, s = int(x) >> int(rng.integers(0, 62)), int(s)  # magnitudes of every size
            exact = x >> s if s >= 0 else x << -s
            assert fp.rescale(x, s, bits) == min(max(exact, lo), hi), (x, s)
        for v in np.concatenate([rng.normal(0, 3, 2000), np.arange(-8, 8) + 0.5, [1e30, -1e30, 0.0]]):
            f = int(rng.integers(-4, 40))
            scaled = Fraction(float(v)) * Fraction(2) ** f
            nearest = math.floor(abs(scaled) + Fraction(1, 2)) * (1 if scaled >= 0 else -1)
            assert fp.from_float(float(v), f, bits) == min(max(nearest, lo), hi), (v, f)
    assert fp.from_float(float("nan"), 10, 32) == 0
