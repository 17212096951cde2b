"""control.numeric: the PID and the Grünwald-Letnikov FOPID in float32, Q31 and Q15
(control/numeric_pid.py, control/numeric_fopid.py) against the float64 models they re-implement,
the float32 law against an independent numpy float32 evaluation (same operations, same order:
bit for bit), the config's refusals, and the default trot closed in Q31."""

import numpy as np
import pytest
from cli_runner import legsim_inline

from legsim.control import fixed_point as fp
from legsim.control.base import JointFeedback, JointReference
from legsim.control.fopid import FopidGains, FractionalPid
from legsim.control.numeric_fopid import Float32Fopid, QFopid, fopid_peaks_from_bounds, fopid_scaling_from_peaks
from legsim.control.numeric_pid import (
    TORQUE,
    Float32Pid,
    QPid,
    pid_peaks_from_bounds,
    scaling_from_peaks,
)
from legsim.control.pid import JointPid, PidGains
from legsim.core.config.io import build_config
from legsim.core.errors import LegsimInputError
from legsim.sim.loop import run

N, DT, STEPS = 12, 1e-3, 1500
TORQUE_LIMIT = np.full(N, 10.0)  # low, so the trajectory saturates the output (anti-windup at work)
POSITION_BOUND, VELOCITY_BOUND = np.full(N, 3.0), np.full(N, 30.0)


def _trajectory(seed: int = 0):
    """STEPS (q_ref, qd_ref, q, qd, tau_ff) (n,) each: 2 Hz references, a 5 Hz tracking error that
    leaves the integral-separation band, measurement noise."""
    rng = np.random.default_rng(seed)
    phase = np.arange(N)
    for k in range(STEPS):
        t = k * DT
        q_ref = 0.3 * np.sin(2 * np.pi * 2 * t + phase)
        qd_ref = 0.3 * 2 * np.pi * 2 * np.cos(2 * np.pi * 2 * t + phase)
        q = q_ref + 0.2 * np.sin(2 * np.pi * 5 * t) + 1e-3 * rng.standard_normal(N)
        qd = qd_ref + 0.3 * rng.standard_normal(N)
        yield q_ref, qd_ref, q, qd, np.full(N, 2.0 * np.cos(t))


def _torques(controllers: dict) -> dict:
    ref, fb = JointReference.zeros(N), JointFeedback.zeros(N)
    out = {name: [] for name in controllers}
    for q_ref, qd_ref, q, qd, tau_ff in _trajectory():
        ref.q[:], ref.qd[:], fb.q[:], fb.qd[:] = q_ref, qd_ref, q, qd
        for name, c in controllers.items():
            out[name].append(c.step(ref, fb, tau_ff).copy())
    return {name: np.array(v) for name, v in out.items()}


PID_CASES = [("clamping", "error", 20.0), ("back_calculation", "measurement", 20.0), ("none", "error", 0.0)]


@pytest.mark.parametrize("anti_windup, derivative_on, ki", PID_CASES)
def test_pid_formats_follow_float64(anti_windup, derivative_on, ki):
    """float32 and Q31 follow the float64 PID through saturation and separation: within 1e-4 N·m
    but for one integration step that the separation or clamping test decided the other way, which
    the integrator keeps: ki·|e|·dt ≤ 20 · 0.15 · 1e-3 = 3e-3 N·m (seen: 3.0e-3 with clamping).
    Q15 (torque LSB 2^-7 N·m at bounds scaling, the integrator's floor rounding) within 1.5 N·m
    (seen: 1.14), 0.05 without an integrator (seen: 0.044)."""
    gains = PidGains(kp=np.full(N, 80.0), ki=np.full(N, ki), kd=np.full(N, 2.0), anti_windup=anti_windup,
                     derivative_on=derivative_on, derivative_filter_hz=400.0)
    q31 = QPid(gains, TORQUE_LIMIT, DT, scaling_from_peaks(
        pid_peaks_from_bounds(gains, TORQUE_LIMIT, POSITION_BOUND, VELOCITY_BOUND), 32))
    q15 = QPid(gains, TORQUE_LIMIT, DT, scaling_from_peaks(
        pid_peaks_from_bounds(gains, TORQUE_LIMIT, POSITION_BOUND, VELOCITY_BOUND), 16))
    tau = _torques({"f64": JointPid(gains, TORQUE_LIMIT, DT), "f32": Float32Pid(gains, TORQUE_LIMIT, DT),
                    "q31": q31, "q15": q15})
    assert np.mean(np.abs(tau["f64"]) == 10.0) > 0.05  # the output saturates part of the time
    one_step = 1e-4 + ki * 0.15 * DT
    assert np.abs(tau["f32"] - tau["f64"]).max() < one_step
    assert np.abs(tau["q31"] - tau["f64"]).max() < one_step
    assert np.abs(tau["q15"] - tau["f64"]).max() < (1.5 if ki > 0 else 0.05)
    assert np.all(np.abs(tau["q15"]) <= 10.0) and q15.signal_report()[TORQUE]["full_scale_steps"] == 0


def test_float32_pid_is_the_law_in_float32_bit_for_bit():
    """Float32Pid (clamping, separation, no D filter) equals the law of control/pid.py evaluated
    with numpy float32 scalars, left to right, bit for bit: the reference the C export matches."""
    f32 = np.float32
    gains = PidGains(kp=np.full(N, 80.0), ki=np.full(N, 20.0), kd=np.full(N, 2.0), derivative_filter_hz=None)
    pid = Float32Pid(gains, TORQUE_LIMIT, DT)
    kp, ki, kd, dt, i_max, sep = f32(80.0), f32(20.0), f32(2.0), f32(DT), f32(5.0), f32(0.15)
    integral, integrating, torque = np.zeros(N, f32), np.ones(N, bool), np.zeros(N, f32)
    ref, fb = JointReference.zeros(N), JointFeedback.zeros(N)
    for q_ref, qd_ref, q, qd, tau_ff in _trajectory(1):
        ref.q[:], ref.qd[:], fb.q[:], fb.qd[:] = q_ref, qd_ref, q, qd
        ours = pid.step(ref, fb, tau_ff)
        for j in range(N):
            e = f32(q_ref[j]) - f32(q[j])
            d = kd * (f32(1.0) * f32(qd_ref[j]) - f32(qd[j]))
            inside = abs(e) <= sep
            if inside and not integrating[j]:
                integral[j] = min(max(torque[j] - ((kp * e + d) + f32(tau_ff[j])), -i_max), i_max)
            integrating[j] = inside
            u = ((kp * e + integral[j]) + d) + f32(tau_ff[j])
            torque[j] = min(max(u, -TORQUE_LIMIT.astype(f32)[j]), TORQUE_LIMIT.astype(f32)[j])
            if inside and not (torque[j] != u and e * u > 0):
                integral[j] = min(max(integral[j] + (ki * e) * dt, -i_max), i_max)
        np.testing.assert_array_equal(ours, torque.astype(float))


@pytest.mark.parametrize("anti_windup, ki", [("clamping", 0.0), ("clamping", 20.0), ("back_calculation", 20.0)])
def test_fopid_formats_follow_float64(anti_windup, ki):
    """The GL FOPID (N = 100, D low-pass): float32 and Q31 within 1e-4 N·m of float64 (seen:
    4.9e-5, 8.9e-6); Q15 within 1 N·m (seen: 0.60): kd·dt^-μ = 3.5·1000^0.85 = 1240 N·m/rad
    multiplies the resolution of the D sum (2^-15 in the bounds' format) and of the error (2^-13)."""
    gains = FopidGains(kp=np.full(N, 80.0), ki=np.full(N, ki), kd=np.full(N, 3.5), lam=0.9, mu=0.85,
                       integral_limit=5.0, anti_windup=anti_windup, derivative_filter_hz=200.0)
    peaks = fopid_peaks_from_bounds(gains, TORQUE_LIMIT, POSITION_BOUND, VELOCITY_BOUND, DT)
    tau = _torques({"f64": FractionalPid(gains, TORQUE_LIMIT, DT), "f32": Float32Fopid(gains, TORQUE_LIMIT, DT),
                    "q31": QFopid(gains, TORQUE_LIMIT, DT, fopid_scaling_from_peaks(peaks, 32)),
                    "q15": QFopid(gains, TORQUE_LIMIT, DT, fopid_scaling_from_peaks(peaks, 16))})
    assert np.mean(np.abs(tau["f64"]) == 10.0) > 0.05
    assert np.abs(tau["f32"] - tau["f64"]).max() < 1e-4
    assert np.abs(tau["q31"] - tau["f64"]).max() < 1e-4
    assert np.abs(tau["q15"] - tau["f64"]).max() < 1.0


def test_q_formats_sized_for_the_peak():
    """f = B − 1 − (floor(log2(2·peak)) + 1) leaves one bit: full scale 2^(B−1−f) is above 2·peak
    and at most 4·peak (headroom in (1, 2] bits); the Σ rule keeps 100 GL integral weights (Σ ≈ 66) from overflowing the int64 sum."""
    for peak in (0.07, 1.0, 14.3, 1200.0):
        for bits in (16, 32):
            f = fp.frac_bits_for(peak, bits)
            assert 1.0 < fp.headroom_bits(peak, f, bits) <= 2.0
    weights = np.abs(np.concatenate(([1.0], np.cumprod(1.0 - 0.1 / np.arange(1, 100)))))
    f = fp.coefficient_frac_bits(weights, 32)
    assert weights.sum() * 2.0**f * 2.0**31 <= 2.0**62 < weights.sum() * 2.0 ** (f + 1) * 2.0**31


@pytest.mark.parametrize("sets, expected", [
    (["control.joint=smc", "control.numeric=q31"], 'control.joint = "smc" runs in float64 only'),
    (["control.joint=fopid", "control.fopid.method=oustaloup", "control.numeric=q15"],
     'control.fopid.method = "oustaloup" runs in float64 only'),
    (["control.pid.schedule.enabled=true", "control.numeric=float32"], "control.pid.schedule runs in float64 only"),
    (["control.numeric=q7"], "control.numeric"),
])
def test_unsupported_format_is_one_config_line(sets, expected, capsys, tmp_path):
    args = ["run", "--out", str(tmp_path / "runs")]
    for item in sets:
        args += ["--set", item]
    code, out, err = legsim_inline(args, capsys)
    assert code == 2 and len(err.splitlines()) == 1 and expected in err, err
    assert not (tmp_path / "runs").exists()


def test_reduced_formats_are_accepted_where_supported():
    for joint in ("pid", "fopid"):
        for numeric in ("float32", "q15", "q31"):
            assert build_config({"control": {"joint": joint, "numeric": numeric}}).control.numeric == numeric
    with pytest.raises(LegsimInputError):
        build_config({"control": {"joint": "adrc", "numeric": "float32"}})


@pytest.mark.parametrize("joint", ["pid", "fopid"])
def test_default_trot_closes_in_q31(joint):
    """2 s of the default trot with the Q31 controller: it does not fall and its joint RMSE is
    within 10 % of float64's (the 10 s figures: benchmarks/fixed_point_table.py)."""
    summaries = {}
    for numeric in ("float64", "q31"):
        cfg = build_config({"control": {"joint": joint, "numeric": numeric}, "sim": {"duration_s": 2.0}})
        summaries[numeric] = run(cfg, np.random.default_rng(cfg.sim.seed)).summary
    assert summaries["q31"]["status"] == "ok" and not summaries["q31"]["fell"]
    assert abs(summaries["q31"]["joint_rmse_rad"] / summaries["float64"]["joint_rmse_rad"] - 1.0) < 0.10
