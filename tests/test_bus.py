"""Bus channels (realism/buses/channel.py, realism/buses/payload.py) and their config (core/config/buses.py)
against closed forms.

Timing: a message sent at t_k = k·dt with delay d is seen at the first step j with j·dt ≥ t_k + d,
i.e. j = k + ceil(d/dt); FIFO: arrival_k = max_(i ≤ k) (t_i + d_i) (a running maximum).
Loss: independent Bernoulli p over n messages: p̂ ~ p ± σ, σ = √(p(1 − p)/n).
Gilbert-Elliott chain, per message G → B with g, B → G with r; loss p in G, h in B:
    π_B = g/(g + r), loss rate L = p·π_G + h·π_B, mean Bad sojourn 1/r (geometric, var (1 − r)/r²),
    n·Var(p̂) → L(1 − L) + 2(h − p)²·π_G·π_B·λ/(1 − λ), λ = 1 − g − r
    (Cov(X_0, X_k) = (h − p)²·π_G·π_B·λ^k for the loss indicators X).
int16: y = clip(rint(x/s), ±32767)·s, |y − x| ≤ s/2 in range.
"""

import math

import numpy as np
import pytest
from pydantic import ValidationError
from scipy import stats

from legsim.app.scenarios import load_config
from legsim.core.config.motor import MotorConfig
from legsim.core.config.robot import RobotConfig
from legsim.core.config.buses import BusesConfig
from legsim.core.errors import LegsimInputError
from legsim.realism.buses.channel import BLOCK, BusChannel, gilbert_elliott_transitions, mean_age_s
from legsim.realism.buses.payload import INT16_MAX, encode_into, encoding_code

DT = 1e-3  # [s] physics step


def index_channel(seed=0, **settings) -> BusChannel:
    """One value per message, sent as float64: the payload is the message index + 1 (0: none yet)."""
    return BusChannel(1, np.random.default_rng(seed), initial=0.0, **settings)


def latest_index(channel: BusChannel, n_steps: int, k0: int = 0) -> np.ndarray:
    """Send message k at t = k·dt, then receive at the same step: (n_steps,) index of the latest
    message seen at each step (-1: none yet)."""
    seen = np.empty(n_steps)
    for i in range(n_steps):
        seen[i] = channel.transfer((k0 + i) * DT, np.array([i + 1.0]))[0] - 1.0
    return seen


# -- timing -----------------------------------------------------------------------------------
@pytest.mark.parametrize("delay_s, shift", [(3e-3, 3), (3e-4, 1), (1e-3, 1), (1.0001e-3, 2), (0.0, 0)])
def test_fixed_delay_shifts_by_whole_steps(delay_s, shift):
    """Received y_j = x_(j - ceil(d/dt)); before that the initial value 0.25."""
    x = np.sin(0.01 * np.arange(2000)) + 0.1 * np.arange(2000)
    channel = BusChannel(1, np.random.default_rng(0), initial=0.25, delay_s=delay_s)
    y = np.array([channel.transfer(j * DT, x[j : j + 1])[0] for j in range(len(x))])
    np.testing.assert_array_equal(y[:shift], 0.25)
    np.testing.assert_array_equal(y[shift:], x[: len(x) - shift])


def test_exact_step_delays_hold_for_an_hour_of_steps():
    """t = k·dt compared in float fails (k·1e-3 + 1e-3 > (k + 1)·1e-3 for k = 9, 13, ...; near
    k = 3.6e6 also for 3 ms): the integer-ns clock keeps 1 ms = 1 step and 3 ms = 3 steps."""
    assert (9 * 1e-3 + 1e-3) > 10 * 1e-3  # the float trap the channel avoids
    for delay_s, shift, k0 in ((1e-3, 1, 0), (3e-3, 3, 3_599_000)):
        seen = latest_index(index_channel(delay_s=delay_s), 1000, k0)
        np.testing.assert_array_equal(seen[shift:], np.arange(1000 - shift))


def test_delay_spike_queues_first_in_first_out():
    """1 ms base, +20 ms for messages sent in [0.1, 0.6) s: arrival_k = max_(i ≤ k)(i + d_i) [ms],
    seen at step j: the last k with arrival_k ≤ j; after the spike the queue drains at 620 ms."""
    channel = index_channel(delay_s=1e-3)
    d_ms = np.where((np.arange(1000) >= 100) & (np.arange(1000) < 600), 21, 1)
    arrival_ms = np.maximum.accumulate(np.arange(1000) + d_ms)
    seen = np.empty(1000)
    for j in range(1000):
        if j in (100, 600):
            channel.set_extra_delay(0.02 if j == 100 else 0.0)
        seen[j] = channel.transfer(j * DT, np.array([j + 1.0]))[0] - 1.0
    expected = np.searchsorted(arrival_ms, np.arange(1000), side="right") - 1.0
    np.testing.assert_array_equal(seen, expected)
    assert seen[619] == 598 and seen[620] == 619 and channel.extra_delay_s == 0.0


def test_zero_policy_watchdog_during_a_delay_spike():
    """timeout 5 ms: zeros once j - (arrival of the last good message) > 5 ms, i.e. steps 106..120
    of a 20 ms spike from 100 ms (message 99 arrived at 100 ms, message 100 arrives at 121 ms)."""
    channel = index_channel(delay_s=1e-3, policy="zero", timeout_s=5e-3)
    out = np.empty(200)
    for j in range(200):
        if j == 100:
            channel.set_extra_delay(0.02)
        out[j] = channel.transfer(j * DT, np.array([j + 1.0]))[0]
    zeros = np.flatnonzero(out[1:] == 0.0) + 1
    np.testing.assert_array_equal(zeros, np.arange(106, 121))
    assert out[121] == 101.0  # message 100 (payload 101)


# -- loss -------------------------------------------------------------------------------------
def lost_flags(channel: BusChannel, n: int, k0: int = 0) -> np.ndarray:
    """(n,) True where message k (sent at step k0 + k) never reached the zero-delay receiver."""
    return latest_index(channel, n, k0) != np.arange(n)


def test_independent_loss_rate_within_three_sigma():
    """p = 0.1 (seed 002 §5.3), n = 1e5: |p̂ - p| ≤ 3√(p(1 - p)/n); the counters agree."""
    n, p = 100_000, 0.1
    channel = index_channel(seed=3, loss_prob=p)
    lost = lost_flags(channel, n)
    assert abs(lost.mean() - p) <= 3.0 * math.sqrt(p * (1 - p) / n)
    assert channel.counts()["lost"] == lost.sum() and channel.counts()["delivered"] == n - lost.sum()


def test_set_loss_acts_on_later_messages():
    """Loss 0 for 20000 messages, then set_loss(0.1) (a can_loss fault): no loss before, p̂ ≈ 0.1 after."""
    channel = index_channel(seed=4)
    assert not lost_flags(channel, 20_000).any()
    channel.set_loss(0.1)
    p_hat = np.mean(lost_flags(channel, 20_000, k0=20_000))
    assert channel.loss_prob == 0.1 and abs(p_hat - 0.1) <= 3.0 * math.sqrt(0.09 / 20_000)
    channel.set_loss(channel.configured_loss_prob)  # the fault ends
    assert not lost_flags(channel, 20_000, k0=40_000).any()


def test_burst_lengths_and_loss_rate_match_gilbert_elliott():
    """p = 0, h = 1: runs of losses are the Bad sojourns, mean 1/r = L = 8 within 3√((1 - r)/r²/N_runs);
    π_B = 0.05 within 3√(π_G π_B (1 + λ)/(1 - λ)/n)."""
    n, pi_b, length = 1_000_000, 0.05, 8.0
    g, r = gilbert_elliott_transitions(pi_b, length)
    lost = lost_flags(index_channel(seed=5, burst_fraction=pi_b, burst_mean_length=length), n)
    edges = np.diff(np.concatenate(([0], lost.astype(np.int8), [0])))
    runs = np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)
    runs = runs[:-1] if lost[-1] else runs  # a run cut by the end is not a whole burst
    assert abs(runs.mean() - 1.0 / r) <= 3.0 * math.sqrt((1.0 - r) / r**2 / len(runs))
    lam = 1.0 - g - r
    assert math.isclose(g / (g + r), pi_b, rel_tol=1e-12)
    assert abs(lost.mean() - pi_b) <= 3.0 * math.sqrt(pi_b * (1 - pi_b) * (1 + lam) / (1 - lam) / n)


def test_mixed_gilbert_elliott_loss_rate():
    """p = 0.02 in Good, h = 0.5 in Bad, π_B = 0.1, L = 4: L_loss = p π_G + h π_B = 0.068 within
    3√((L(1 - L) + 2(h - p)² π_G π_B λ/(1 - λ))/n)."""
    n, p, h, pi_b = 200_000, 0.02, 0.5, 0.1
    g, r = gilbert_elliott_transitions(pi_b, 4.0)
    lost = lost_flags(index_channel(seed=6, loss_prob=p, burst_fraction=pi_b, burst_mean_length=4.0,
                                    burst_loss_prob=h), n)
    rate, lam = p * (1 - pi_b) + h * pi_b, 1.0 - g - r
    variance = rate * (1 - rate) + 2.0 * (h - p) ** 2 * (1 - pi_b) * pi_b * lam / (1 - lam)
    assert abs(lost.mean() - rate) <= 3.0 * math.sqrt(variance / n)


# -- lost data policy -------------------------------------------------------------------------
def nan_run(policy: str, n: int = 3000) -> tuple[np.ndarray, np.ndarray, np.ndarray, BusChannel]:
    """Loss 0.3, payload k + 1 with every 7th NaN (a corrupted frame), zero delay: (outputs, payloads,
    got_through, channel). A twin (same seed, finite payloads) loses the same messages: the random
    draws do not depend on the payload."""
    payload = np.arange(1.0, n + 1.0)
    payload[::7] = np.nan
    channel = BusChannel(1, np.random.default_rng(1), initial=0.5, loss_prob=0.3, policy=policy)
    out = np.array([channel.transfer(j * DT, payload[j : j + 1])[0] for j in range(n)])
    twin_delivered = ~lost_flags(index_channel(seed=1, loss_prob=0.3), n)
    return out, payload, twin_delivered, channel


def test_hold_never_emits_nan_and_keeps_the_last_good_value():
    """y_j = x_j if message j got through (not lost, finite), else y_(j-1); y_(-1) = 0.5 the initial
    value. Never NaN; the NaN frames the loss model let through are counted as rejected."""
    out, payload, delivered, channel = nan_run("hold")
    through = delivered & np.isfinite(payload)
    expected, held = np.empty_like(out), 0.5
    for j in range(len(out)):
        held = payload[j] if through[j] else held
        expected[j] = held
    assert np.all(np.isfinite(out))
    np.testing.assert_array_equal(out, expected)
    assert channel.counts()["rejected"] == np.sum(delivered & np.isnan(payload)) > 0


def test_zero_policy_emits_zeros_on_loss():
    """y_j = x_j if message j got through, else 0 (after the first good message; the initial value
    0.5 before it)."""
    out, payload, delivered, _ = nan_run("zero")
    through = delivered & np.isfinite(payload)
    first = np.argmax(through)
    np.testing.assert_array_equal(out[:first], 0.5)
    np.testing.assert_array_equal(out[first:], np.where(through, payload, 0.0)[first:])
    assert np.sum(out[first:] == 0.0) > 0.25 * len(out)


# -- payload ----------------------------------------------------------------------------------
def test_int16_error_within_half_a_count_and_clipped_at_full_scale():
    """s = (1e-3, 5e-3) per value: y = clip(rint(x/s), ±32767)·s; |y - x| ≤ s/2 for |x| ≤ 32767·s."""
    scale = np.array([1e-3, 5e-3])
    x = np.random.default_rng(2).uniform(-200.0, 200.0, (2000, 2))
    y = np.empty_like(x)
    for row, out in zip(x, y):
        assert encode_into(row, encoding_code("int16"), scale, out)
    np.testing.assert_array_equal(y, np.clip(np.rint(x / scale), -32767, 32767) * scale)
    inside = np.abs(x) <= INT16_MAX * scale
    assert np.all((np.abs(y - x) <= scale / 2 * (1 + 1e-12))[inside])
    np.testing.assert_array_equal(y[~inside], (np.sign(x) * INT16_MAX * scale)[~inside])
    assert inside.any() and (~inside).any()


def test_float32_and_none_payloads():
    """float32: y = float64(float32(x)), beyond ±3.4e38 clipped (not inf); none: y = x."""
    x = np.array([0.1, -1.0 / 3.0, 1e39, -1e39, 123456.789])
    y = np.empty(5)
    assert encode_into(x, encoding_code("float32"), np.ones(5), y)
    np.testing.assert_array_equal(y[[0, 1, 4]], x[[0, 1, 4]].astype(np.float32).astype(float))
    np.testing.assert_array_equal(y[2:4], [np.finfo(np.float32).max, -np.finfo(np.float32).max])
    assert encode_into(x, encoding_code("none"), np.ones(5), y)
    np.testing.assert_array_equal(y, x)
    assert not encode_into(np.array([1.0, np.inf]), encoding_code("none"), np.ones(2), y[:2])


def test_channel_delivers_the_quantised_payload():
    """Through a channel: the receiver sees clip(rint(x/s))·s, shifted by the delay."""
    channel = BusChannel(2, np.random.default_rng(0), delay_s=1e-3, encoding="int16", scale=[1e-4, 1e-3])
    assert np.array_equal(channel.receive(0.0), [0.0, 0.0])
    x = np.array([[0.12345678, 40.0], [-2.5e-5, -1.23456]])
    channel.send(0.0, x[0])
    channel.send(DT, x[1])
    scale = np.array([1e-4, 1e-3])
    np.testing.assert_array_equal(channel.receive(DT), np.array([1235, INT16_MAX]) * scale)  # 40 clipped
    np.testing.assert_array_equal(channel.receive(2 * DT), np.array([0, -1235]) * scale)


# -- jitter -----------------------------------------------------------------------------------
def observed_delays_us(channel: BusChannel, n: int, low_us: int, high_us: int) -> np.ndarray:
    """Send message k at k ms, poll every µs from k ms + low to k ms + high: (n,) first µs at which
    message k is the latest seen, minus k ms (the delay rounded up to the µs)."""
    delays = np.empty(n)
    for k in range(n):
        channel.send(k * DT, np.array([k + 1.0]))
        for us in range(low_us, high_us + 1):
            if channel.receive(k * DT + us * 1e-6)[0] == k + 1.0:
                delays[k] = us
                break
    return delays


def test_uniform_jitter_is_uniform_within_bounds():
    """CAN 1.2 ± 0.2 ms, 1 kHz: delays ceil(d) in [1000, 1400] µs, d ~ U[1000, 1400] µs
    (Kolmogorov-Smirnov on ceil(d) - 0.5 µs, p > 0.001)."""
    delays = observed_delays_us(BusChannel(1, np.random.default_rng(9), delay_s=1.2e-3, jitter_s=2e-4), 1000, 990, 1410)
    assert delays.min() >= 1000 and delays.max() <= 1400
    assert stats.kstest(delays - 0.5, "uniform", args=(1000.0, 400.0)).pvalue > 1e-3


def test_normal_jitter_is_clipped_normal():
    """jitter_kind normal: d = 1.2 ms + 0.2 ms·clip(z/3, ±1); std of a normal clipped at ±3σ:
    σ√(1 - 2Q(3) - 6φ(3) + 18Q(3)), within 3 sampling σ (σ_std ≈ σ/√(2n)); all within bounds."""
    n, sigma_us = 1000, 200.0 / 3.0
    channel = BusChannel(1, np.random.default_rng(10), delay_s=1.2e-3, jitter_s=2e-4, jitter_kind="normal")
    delays = observed_delays_us(channel, n, 990, 1410)
    q3, phi3 = stats.norm.sf(3.0), stats.norm.pdf(3.0)
    expected_std = sigma_us * math.sqrt(1 - 2 * q3 - 6 * phi3 + 18 * q3)
    assert delays.min() >= 1000 and delays.max() <= 1400
    assert abs(np.std(delays) - expected_std) <= 3.0 * sigma_us / math.sqrt(2 * n) + 0.5


SLOW_CAN = {"delay_s": 4.3e-3, "jitter_s": 7.7e-3, "jitter_kind": "gamma", "jitter_sd_s": 2.1e-3}  # seed 003 §6.2


def test_gamma_jitter_has_the_seed_003_mean_spread_and_worst_case():
    """jitter_kind gamma: d ~ Gamma(k = (4.3/2.1)², θ = 2.1²/4.3 ms) cut at 12 ms, polled every
    10 µs (ceil(d) to 10 µs). Mean 4.3 ms and standard deviation 2.1 ms within 3 sampling σ (the
    cut at 12 ms removes 0.4 % of the tail: mean −0.01 ms), none above 12 ms or below 0, and
    Kolmogorov-Smirnov on the observed delays − 5 µs against the gamma (p > 0.001)."""
    n, k, theta_ms = 1500, (4.3 / 2.1) ** 2, 2.1**2 / 4.3
    channel = BusChannel(1, np.random.default_rng(13), **SLOW_CAN)
    delays_ms = np.empty(n)
    for i in range(n):  # message i alone on the bus, sent at i·20 ms
        channel.send(i * 0.02, np.array([i + 1.0]))
        tick = 0
        while channel.receive(i * 0.02 + tick * 1e-5)[0] != i + 1.0:
            tick += 1
        delays_ms[i] = tick * 1e-2
    print(f"gamma CAN delays: mean {delays_ms.mean():.3f} ms, sd {delays_ms.std():.3f} ms, max {delays_ms.max():.2f} ms")
    assert 0.0 <= delays_ms.min() and delays_ms.max() <= 12.0
    assert abs(delays_ms.mean() - 0.005 - 4.3) <= 3.0 * 2.1 / math.sqrt(n) + 0.01
    assert abs(delays_ms.std() - 2.1) <= 3.0 * 2.1 / math.sqrt(2 * n) + 0.05
    cut = stats.gamma(k, scale=theta_ms)
    assert stats.kstest(delays_ms[delays_ms < 11.99] - 0.005, lambda x: cut.cdf(x) / cut.cdf(12.0)).pvalue > 1e-3


def test_mean_age_counts_the_queue_behind_slow_messages():
    """mean_age_s: a message sent every 1 ms step, the receiver polled every step. Fixed delays:
    ceil(d/dt) steps (0.3 ms -> 1 ms, the default CAN 1.2 ± 0.2 ms -> 2 ms). Seed 003's gamma CAN:
    the age of the newest message seen, with the FIFO arrival a_k = max_(i ≤ k)(t_i + d_i) and a
    message seen at the first step ≥ a_k, recomputed here in numpy from 200 000 independent gamma
    draws: within 0.1 ms of the bus model's own measurement (≈ 6.0 ms, not 4.3 + 0.5)."""
    buses = BusesConfig()
    assert mean_age_s(buses.joint_state, DT) == pytest.approx(1e-3, abs=1e-12)
    assert mean_age_s(buses.command, DT) == pytest.approx(2e-3, abs=1e-12)
    rng = np.random.default_rng(5)
    d_ms = np.minimum(rng.gamma((4.3 / 2.1) ** 2, 2.1**2 / 4.3, 200_000), 12.0)
    arrival_ms = np.maximum.accumulate(np.arange(len(d_ms)) + d_ms)
    steps = np.arange(20, len(d_ms) - 20)
    newest = np.searchsorted(np.ceil(arrival_ms - 1e-9), steps, side="right") - 1
    expected_ms = float(np.mean(steps - newest))
    measured_ms = 1e3 * mean_age_s(BusesConfig.model_validate({"command": SLOW_CAN}).command, DT)
    print(f"slow CAN mean age: bus model {measured_ms:.3f} ms, numpy {expected_ms:.3f} ms")
    assert measured_ms == pytest.approx(expected_ms, abs=0.1)
    assert mean_age_s(BusesConfig.model_validate({"command": {"enabled": False}}).command, DT) == 0.0


def test_large_jitter_keeps_order_and_bounds():
    """3 ± 2.5 ms at 1 kHz: drawn arrivals would overtake; delivered ones stay in order, and every
    message seen is seen within [ceil(0.5), ceil(5.5)] = [1, 6] steps of its send."""
    n = 5000
    seen = latest_index(index_channel(seed=11, delay_s=3e-3, jitter_s=2.5e-3), n)
    assert np.all(np.diff(seen) >= 0)
    shown, first_step = np.unique(seen[seen >= 0], return_index=True)
    steps = first_step + np.argmax(seen >= 0) - shown
    assert steps.min() >= 1 and steps.max() <= 6
    assert len(shown) < n - 500  # many messages were overtaken in the draw and superseded


# -- determinism and bookkeeping --------------------------------------------------------------
def busy_channel(seed: int) -> BusChannel:
    return BusChannel(12, np.random.default_rng(seed), delay_s=1.2e-3, jitter_s=2e-4, loss_prob=0.1,
                      burst_fraction=0.05, burst_mean_length=5.0, encoding="int16", scale=1e-3)


def run_pattern(channel: BusChannel, n: int = 3 * BLOCK) -> np.ndarray:
    """(n, 12) outputs for payloads x_k = sin(k + joint index), sent and received every step."""
    x = np.sin(np.arange(n)[:, None] + np.arange(12)[None, :])
    return np.array([channel.transfer(k * DT, x[k]).copy() for k in range(n)])


def test_same_seed_same_deliveries():
    """Same Generator seed -> identical outputs and counters (3 blocks of random numbers, 2 refills);
    another seed -> a different pattern."""
    a, b, c = busy_channel(7), busy_channel(7), busy_channel(8)
    out_a, out_b, out_c = run_pattern(a), run_pattern(b), run_pattern(c)
    np.testing.assert_array_equal(out_a, out_b)
    assert a.counts() == b.counts()
    assert not np.array_equal(out_a, out_c)


def test_transfer_equals_send_then_receive():
    a, b = busy_channel(12), busy_channel(12)
    x = np.linspace(-1.0, 1.0, 12)
    for k in range(500):
        b.send(k * DT, x * k)
        np.testing.assert_array_equal(a.transfer(k * DT, x * k), b.receive(k * DT))


def test_full_queue_drops_and_counts():
    """capacity 4, nothing received: messages 5..10 overflow; later the 4th message is the latest."""
    channel = BusChannel(1, np.random.default_rng(0), delay_s=0.01, capacity=4)
    for k in range(10):
        channel.send(k * DT, np.array([k + 1.0]))
    assert channel.counts()["overflowed"] == 6
    assert channel.receive(1.0)[0] == 4.0


def test_output_is_read_only_and_inputs_are_checked():
    channel = BusChannel(2, np.random.default_rng(0))
    with pytest.raises(ValueError):
        channel.receive(0.0)[0] = 1.0
    for bad in ({"jitter_s": 2e-3, "delay_s": 1e-3}, {"loss_prob": 1.5}, {"timeout_s": 0.01},
                {"policy": "drop"}, {"scale": [1.0, 2.0, 3.0]}, {"initial": np.nan},
                {"burst_fraction": 0.9, "burst_mean_length": 2.0}):
        with pytest.raises(ValueError):
            BusChannel(2, np.random.default_rng(0), **bad)
    with pytest.raises(ValueError):
        channel.set_extra_delay(-1e-3)
    with pytest.raises(ValueError):
        channel.set_loss(-0.1)


# -- config -----------------------------------------------------------------------------------
def test_default_buses_follow_seed_002():
    """§5.1: SPI 0.3 ms (IMU and encoders), CAN command 1.2 ± 0.2 ms; no loss, hold, int16."""
    buses = BusesConfig()
    assert (buses.imu.delay_s, buses.imu.jitter_s) == (3e-4, 0.0)
    assert (buses.joint_state.delay_s, buses.joint_state.jitter_s) == (3e-4, 0.0)
    assert (buses.command.delay_s, buses.command.jitter_s) == (1.2e-3, 2e-4)
    for section in (buses.imu, buses.joint_state, buses.command):
        assert (section.loss_prob, section.policy, section.encoding) == (0.0, "hold", "int16")
    assert len(buses.imu.scale) == 6


def test_full_scales_cover_the_default_robot():
    """Command: 32767·s ≥ Kt·N·I_max = 0.125·9·28 = 31.5 N·m; joint state: 32767·s ≥ the largest
    |joint limit| (2.7 rad) + the safety margin 0.05 rad."""
    buses, motor, robot = BusesConfig(), MotorConfig(), RobotConfig()
    assert INT16_MAX * buses.command.scale >= motor.kt * robot.gear_ratio * motor.current_limit
    limits = np.abs([robot.abad_range_rad, robot.hip_range_rad, robot.knee_range_rad]).max()
    assert INT16_MAX * buses.joint_state.scale >= limits + 0.05


def test_partial_override_keeps_the_channel_defaults():
    buses = BusesConfig.model_validate({"command": {"loss_prob": 0.1}, "imu": {"jitter_s": 1e-4}})
    assert (buses.command.loss_prob, buses.command.delay_s, buses.command.jitter_s) == (0.1, 1.2e-3, 2e-4)
    assert (buses.imu.delay_s, buses.imu.jitter_s) == (3e-4, 1e-4)


@pytest.mark.parametrize("raw, words", [
    ({"command": {"jitter_s": 2e-3}}, "buses.command.jitter_s"),
    ({"imu": {"policy": "hold", "timeout_s": 0.01}}, "buses.imu.timeout_s"),
    ({"joint_state": {"burst_fraction": 0.9, "burst_mean_length": 2.0}}, "buses.joint_state.burst_fraction"),
    ({"imu": {"scale": [1e-3, 1e-3]}}, "buses.imu.scale"),
    ({"command": {"scale": -1.0}}, "buses.command.scale"),
    ({"command": {"delay": 1e-3}}, "delay"),
    ({"command": {"jitter_sd_s": 1e-3}}, "buses.command.jitter_sd_s"),
    ({"command": {"jitter_kind": "gamma"}}, "jitter_sd_s"),
    ({"command": {"jitter_kind": "gamma", "jitter_sd_s": 1e-3, "jitter_s": 0.0}}, "jitter_kind = \"gamma\" needs"),
])
def test_bad_bus_config_names_the_key(raw, words):
    with pytest.raises(ValidationError, match=words.replace(".", r"\.")):
        BusesConfig.model_validate(raw)


def test_from_config_builds_the_configured_or_an_ideal_channel():
    """Enabled command bus: int16 at 1e-3 N·m and 2 steps late; disabled (the bus or all buses):
    delivered at once, unquantised."""
    tau = np.full(12, 1.23456)
    configured = BusChannel.from_config(BusesConfig(), "command", 12, np.random.default_rng(0))
    outputs = [configured.transfer(k * DT, tau * (k + 1)).copy() for k in range(3)]
    np.testing.assert_array_equal(outputs[1], 0.0)
    np.testing.assert_allclose(outputs[2], np.round(1.23456e3) * 1e-3, rtol=1e-12)
    for buses in (BusesConfig(enabled=False), BusesConfig.model_validate({"command": {"enabled": False}})):
        ideal = BusChannel.from_config(buses, "command", 12, np.random.default_rng(0))
        np.testing.assert_array_equal(ideal.transfer(0.0, tau), tau)


# -- multi-rate -------------------------------------------------------------------------------
def test_periods_must_be_whole_multiples_of_the_physics_step():
    """Seed 001 §6.2: controller 1 kHz, estimator 200 Hz, planner 100 Hz, each on the 1 ms step."""
    _, cfg = load_config("default", [], None, None)
    assert (cfg.sim.physics_dt, cfg.sim.control_dt, cfg.estimation.estimator_dt, cfg.sim.planner_dt) == (
        1e-3, 1e-3, 5e-3, 0.01)
    message = r"estimation\.estimator_dt = 0\.0025 s must be a whole multiple of sim\.physics_dt = 0\.001 s"
    with pytest.raises(LegsimInputError, match=message):
        load_config("default", ["estimation.estimator_dt=0.0025"], None, None)
