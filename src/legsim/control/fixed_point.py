"""Fixed-point arithmetic of the Q15 and Q31 controllers, bit-exact with CMSIS-DSP's and with the
C export's (which does these operations, in this order, on the same integers).

Representation
--------------
A signal x [its unit] is an integer X in a word of B bits, B = 16 (Q15 mode, stored int16) or
B = 32 (Q31 mode, stored int32), with f fractional bits (the signal's *shift*, ``frac_bits``):

    x = X · 2^(−f),   X ∈ [−2^(B−1), 2^(B−1) − 1],   m = B − 1 − f integer bits

CMSIS's q15_t / q31_t are f = 15 / 31 (range [−1, 1)); legsim picks f per signal from the ranges of
a simulated run (control/q_scaling.py). f may be negative or above B − 1 (a signal much larger or
smaller than 1). Every intermediate is a signed 64-bit integer (numba int64, C int64_t); the
arithmetic below never relies on a signed overflow, except where CMSIS itself wraps (marked).

Operations (C names of the export in brackets)
----------------------------------------------
- ``saturate(x, B)`` [q_sat]: x clipped to [−2^(B−1), 2^(B−1) − 1] (CMSIS __SSAT(x, B)).
- ``wrap(x, B)``: the low B bits of x as a signed number (a C cast to int16_t / int32_t: what CMSIS
  does where it does not saturate).
- ``shift_right(x, s)`` [q_asr], s ≥ 0: floor(x / 2^s), the arithmetic shift ``x >> s`` of a signed
  int64 (gcc, clang and arm-none-eabi-gcc shift signed integers arithmetically). THE rounding mode of
  every operation is this one: toward −∞, truncation of the two's-complement bits, as CMSIS-DSP
  built without ARM_MATH_ROUNDING. s ≥ 63 gives 0 or −1 (the sign), never a C shift by ≥ 64.
- ``rescale(x, s, B)`` [q_rescale]: x · 2^(−s) into a word of B bits, saturated:
  s ≥ 0: saturate(shift_right(x, s), B); s < 0 (a left shift by k = −s): computed without overflow
  as  x > (2^(B−1) − 1) >> k → 2^(B−1) − 1;  x < 0 and −x > 2^(B−1) >> k → −2^(B−1);  else x · 2^k
  (0 when k ≥ 63, where only x = 0 is left: no shift by 64 or more).
  Moving a value from f_from to f_to fractional bits is rescale(X, f_from − f_to, B).
- ``add(a, b, B)`` [q_add] = saturate(a + b, B), ``sub(a, b, B)`` [q_sub] = saturate(a − b, B): the
  int64 sum of two words is exact (CMSIS __QADD / __QADD16 / __QSUB).
- ``mul(a, b, s, B)`` [q_mul] = rescale(a · b, s, B): the product is exact in int64 (|a·b| ≤ 2^62),
  s = f_a + f_b − f_result.
- multiply-accumulate [q_mac]: acc (int64) += a · b, the products exact. Q15: every product fits
  int32 and the int64 accumulator cannot overflow (CMSIS's 34.30 accumulator of arm_pid_q15 and
  arm_biquad_cascade_df1_q15). Q31: the 2.62 products fill the q63 accumulator (CMSIS's
  arm_pid_q31, arm_biquad_cascade_df1_q31, one guard bit, wraps on overflow); legsim's own Q31 sums
  are scaled so that Σ|coefficient| · 2^(B−1) ≤ 2^62 (:func:`coefficient_frac_bits`), so their
  accumulator can never overflow. The sum leaves the accumulator by rescale(acc, s, B).
- ``absolute(a, B)`` = saturate(|a|, B) (|−2^(B−1)| saturates to 2^(B−1) − 1).
- ``clip(x, lo, hi)``: lo if x < lo, hi if x > hi, else x.
- ``from_float(x, f, B)`` [q_from_double]: a double into Q with f fractional bits, rounded to
  nearest with ties away from zero, saturated; NaN gives 0. Exactly: v = x · 2^f (exact, a power of
  two); v ≥ 2^(B−1) − 1 → max; v ≤ −2^(B−1) → min; else r = trunc(v) (the C cast (int64_t)v, exact),
  d = v − r (exact); r + 1 if d ≥ 0.5, r − 1 if d ≤ −0.5, else r. Used for the inputs (q_ref, q, q̇,
  τ_ff) at the controller's boundary and, once, for the coefficients.
- ``to_float(X, f)`` [q_to_double] = X · 2^(−f) as a double (exact for |X| < 2^53).

CMSIS-DSP functions emulated (the oracle of tests/test_fixed_point.py is the ``cmsisdsp`` package,
built for the host, i.e. without ARM_MATH_DSP; where the Cortex-M4 path differs it is said):

- ``pid_q31_init`` / ``pid_q31_step``: arm_pid_init_q31 A0 = sat32(sat32(Kp + Ki) + Kd),
  A1 = −sat32(sat32(2·Kd) + Kp) (negation wraps: −(−2^31) = −2^31), A2 = Kd; arm_pid_q31:
  acc = A0·x[n] + A1·x[n−1] + A2·x[n−2] (int64, wraps); y = wrap32(acc >> 31); y = wrap32(y + y[n−1]).
  No saturation anywhere (the CMSIS documentation says "saturated"; the code wraps).
- ``pid_q15_init`` / ``pid_q15_step``: arm_pid_init_q15 (host path) A0 = sat16(Kp + Ki + Kd),
  A1 = sat16(−(2·Kd + Kp)), A2 = Kd (the M4 path saturates after each addition instead, which
  differs only when a partial sum saturates); arm_pid_q15: acc = A0·x[n] + A1·x[n−1] + A2·x[n−2]
  + (y[n−1] << 15) (int64); y = sat16(wrap32(acc >> 15)).
- ``biquad_df1_q15``: arm_biquad_cascade_df1_q15, per stage with coefficients (b0, 0, b1, b2, a1,
  a2) in Q(15 − postShift) (a1, a2 of opposite sign to scipy's: y = Σ b x + a1 y[n−1] + a2 y[n−2]),
  state (x[n−1], x[n−2], y[n−1], y[n−2]): acc = b0·x + b1·x1 + b2·x2 + a1·y1 + a2·y2 (int64),
  y = sat16(wrap32(acc >> (15 − postShift))); the next stage takes y.
- ``biquad_df1_q31``: arm_biquad_cascade_df1_q31, coefficients (b0, b1, b2, a1, a2) in
  Q(31 − postShift): acc as above (int64, wraps), y = wrap32(acc >> (31 − postShift)), no saturation.

Kernels take int64 scalars and int16 / int32 / int64 arrays; numba's int64 arithmetic is the C's
two's-complement arithmetic, and ``>>`` on a signed int64 is arithmetic in both.
"""

import math

import numpy as np
from numba import njit

Q15_BITS, Q31_BITS = 16, 32  # word widths B of the two formats
WORD_DTYPES = {Q15_BITS: np.int16, Q31_BITS: np.int32}
ACCUMULATOR_BITS = 63  # magnitude bits of the int64 accumulator (legsim's Q31 sums stay below 2^62)


@njit(cache=True)
def word_max(bits):
    return (np.int64(1) << (bits - 1)) - 1


@njit(cache=True)
def word_min(bits):
    return -(np.int64(1) << (bits - 1))


@njit(cache=True)
def saturate(x, bits):
    """x (int64) clipped to the signed word of ``bits`` bits (CMSIS __SSAT)."""
    hi = word_max(bits)
    lo = word_min(bits)
    if x > hi:
        return hi
    if x < lo:
        return lo
    return x


@njit(cache=True)
def wrap(x, bits):
    """The low ``bits`` bits of x as a signed number (a C cast to the narrower signed type)."""
    half = np.int64(1) << (bits - 1)
    if bits >= 64:
        return x
    return ((x + half) & ((half << 1) - 1)) - half


@njit(cache=True)
def shift_right(x, s):
    """floor(x / 2^s) for s >= 0: the arithmetic shift, toward −inf; s >= 63 gives the sign (0 or −1)."""
    if s >= 63:
        return np.int64(-1) if x < 0 else np.int64(0)
    return x >> s


@njit(cache=True)
def rescale(x, s, bits):
    """x · 2^(−s) saturated to ``bits`` bits: floor for s >= 0, an exact saturating left shift for s < 0."""
    if s >= 0:
        return saturate(shift_right(x, s), bits)
    k = -s
    hi = word_max(bits)
    if x > shift_right(hi, k):
        return hi
    if x < 0 and -x > shift_right(hi + 1, k):
        return word_min(bits)
    if k >= 63:  # only x = 0 is left, and a shift by >= 64 is undefined (in C and LLVM)
        return np.int64(0)
    return x << k


@njit(cache=True)
def add(a, b, bits):
    return saturate(a + b, bits)


@njit(cache=True)
def sub(a, b, bits):
    return saturate(a - b, bits)


@njit(cache=True)
def mul(a, b, s, bits):
    """a·b (exact in int64) · 2^(−s), saturated: the product of formats f_a, f_b in f_a + f_b − s."""
    return rescale(np.int64(a) * np.int64(b), s, bits)


@njit(cache=True)
def absolute(a, bits):
    return saturate(-a if a < 0 else a, bits)


@njit(cache=True)
def clip(x, lo, hi):
    """lo if x < lo, hi if x > hi, else x (for integers and, in the float32 kernels, floats)."""
    if x < lo:
        return lo
    if x > hi:
        return hi
    return x


@njit(cache=True)
def from_float(x, frac_bits, bits):
    """A double into Q with frac_bits fractional bits: nearest, ties away from zero, saturated; NaN -> 0."""
    if x != x:
        return np.int64(0)
    v = math.ldexp(x, frac_bits)
    if v >= float(word_max(bits)):
        return word_max(bits)
    if v <= float(word_min(bits)):
        return word_min(bits)
    r = np.int64(v)  # truncation toward zero, exact
    d = v - float(r)
    if d >= 0.5:
        return r + 1
    if d <= -0.5:
        return r - 1
    return r


@njit(cache=True)
def to_float(x, frac_bits):
    """X · 2^(−frac_bits) as a double."""
    return math.ldexp(float(x), -frac_bits)


# --- CMSIS-DSP, emulated (the host build's code paths) -------------------------------------------

@njit(cache=True)
def pid_q31_init(kp, ki, kd):
    """arm_pid_init_q31: (A0, A1, A2) from Q31 gains."""
    a0 = saturate(saturate(np.int64(kp) + ki, 32) + kd, 32)
    a1 = wrap(-saturate(saturate(np.int64(kd) + kd, 32) + kp, 32), 32)
    return a0, a1, np.int64(kd)


@njit(cache=True)
def pid_q31_step(a0, a1, a2, state, x):
    """arm_pid_q31 on state (3,) int64 [x[n−1], x[n−2], y[n−1]] (updated); returns y[n]."""
    acc = a0 * np.int64(x) + a1 * state[0] + a2 * state[1]
    out = wrap(wrap(acc >> 31, 32) + state[2], 32)
    state[1] = state[0]
    state[0] = x
    state[2] = out
    return out


@njit(cache=True)
def pid_q15_init(kp, ki, kd):
    """arm_pid_init_q15 (host path): (A0, A1, A2) from Q15 gains."""
    a0 = saturate(np.int64(kp) + ki + kd, 16)
    a1 = saturate(-(np.int64(kd) + kd + kp), 16)
    return a0, a1, np.int64(kd)


@njit(cache=True)
def pid_q15_step(a0, a1, a2, state, x):
    """arm_pid_q15 on state (3,) int64 [x[n−1], x[n−2], y[n−1]] (updated); returns y[n]."""
    acc = a0 * np.int64(x) + a1 * state[0] + a2 * state[1]
    acc += state[2] << 15
    out = saturate(wrap(acc >> 15, 32), 16)
    state[1] = state[0]
    state[0] = x
    state[2] = out
    return out


@njit(cache=True)
def _df1_push(state, s, j, x, y):
    """Stage s of channel j moves on: (x1, x2, y1, y2) <- (x, x1, y, y1)."""
    state[s, 1, j] = state[s, 0, j]
    state[s, 0, j] = x
    state[s, 3, j] = state[s, 2, j]
    state[s, 2, j] = y


@njit(cache=True)
def biquad_df1_q15(coeffs, state, post_shift, j, x):
    """arm_biquad_cascade_df1_q15 for one sample x of channel j: coeffs (S, 6) int64 rows (b0, 0, b1,
    b2, a1, a2), state (S, 4, n) int64 rows (x1, x2, y1, y2) (updated); returns the last stage's y."""
    shift = 15 - post_shift
    for s in range(coeffs.shape[0]):
        acc = (coeffs[s, 0] * x + coeffs[s, 2] * state[s, 0, j] + coeffs[s, 3] * state[s, 1, j]
               + coeffs[s, 4] * state[s, 2, j] + coeffs[s, 5] * state[s, 3, j])
        y = saturate(wrap(acc >> shift, 32), 16)
        _df1_push(state, s, j, x, y)
        x = y
    return x


@njit(cache=True)
def biquad_df1_q31(coeffs, state, post_shift, j, x):
    """arm_biquad_cascade_df1_q31 for one sample x of channel j: coeffs (S, 5) int64 rows (b0, b1, b2,
    a1, a2), state (S, 4, n) int64 rows (x1, x2, y1, y2) (updated); returns the last stage's y."""
    shift = 31 - post_shift
    for s in range(coeffs.shape[0]):
        acc = (coeffs[s, 0] * x + coeffs[s, 1] * state[s, 0, j] + coeffs[s, 2] * state[s, 1, j]
               + coeffs[s, 3] * state[s, 2, j] + coeffs[s, 4] * state[s, 3, j])
        y = wrap(acc >> shift, 32)
        _df1_push(state, s, j, x, y)
        x = y
    return x


# --- choosing formats --------------------------------------------------------------------------

def frac_bits_for(max_abs: float, bits: int, margin: float = 2.0) -> int:
    """The most fractional bits f with which max_abs · margin still fits the word: 2^(B−1−f) >
    max_abs · margin (margin 2: one bit of headroom over the recorded peak). 0 peak: f = B − 1."""
    if not math.isfinite(max_abs) or max_abs < 0:
        raise ValueError(f"signal peak must be a finite number >= 0, got {max_abs}")
    if max_abs == 0.0:
        return bits - 1
    return bits - 1 - (math.floor(math.log2(max_abs * margin)) + 1)


def headroom_bits(max_abs: float, frac_bits: int, bits: int) -> float:
    """log2(full scale / peak): how many doublings of the peak still fit (inf for a zero peak)."""
    full_scale = math.ldexp(1.0, bits - 1 - frac_bits)
    return math.inf if max_abs == 0.0 else math.log2(full_scale / max_abs)


def coefficient_frac_bits(coeffs: np.ndarray, bits: int) -> int:
    """Fractional bits of a coefficient vector for a multiply-accumulate over it: the most f with
    max|c|·2^f ≤ 2^(B−1) − 1 and, so that the int64 accumulator cannot overflow for any input word,
    Σ|c|·2^f · 2^(B−1) ≤ 2^62."""
    c = np.abs(np.asarray(coeffs, dtype=float))
    peak, total = float(c.max()), float(c.sum())
    if peak == 0.0:
        return bits - 1
    f = math.floor(math.log2((2.0 ** (bits - 1) - 1) / peak))
    f = min(f, math.floor(math.log2(2.0**62 / (total * 2.0 ** (bits - 1)))))
    return f


def quantize(values, frac_bits: int, bits: int) -> np.ndarray:
    """from_float of every value (coefficients, limits) as an int64 array."""
    flat = np.asarray(values, dtype=float).ravel()
    out = np.array([from_float(float(v), frac_bits, bits) for v in flat], dtype=np.int64)
    return out.reshape(np.shape(values))


def biquad_coefficients(sos: np.ndarray, bits: int) -> tuple[np.ndarray, int]:
    """scipy SOS rows (b0, b1, b2, 1, a1, a2) -> (CMSIS coefficients (S, 6) for Q15 or (S, 5) for Q31
    as int64, postShift): the smallest postShift ≥ 0 with every |coefficient| < 2^postShift, the
    coefficients in Q(B − 1 − postShift), a1 and a2 negated."""
    sos = np.asarray(sos, dtype=float)
    cmsis = np.column_stack([sos[:, 0], sos[:, 1], sos[:, 2], -sos[:, 4], -sos[:, 5]])
    peak = float(np.abs(cmsis).max())
    post_shift = 0 if peak == 0.0 else max(0, bits - 1 - math.floor(math.log2((2.0 ** (bits - 1) - 1) / peak)))
    q = quantize(cmsis, bits - 1 - post_shift, bits)
    if bits == Q15_BITS:
        q = np.column_stack([q[:, 0], np.zeros(len(q), dtype=np.int64), q[:, 1:]])
    return q, post_shift
