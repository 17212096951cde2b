"""Motor hysteresis (issue 14): the Prandtl–Ishlinskii operator of physics/actuation/hysteresis.py against its
closed forms and the Preisach properties, its identification from a noisy loop (and `legsim
analyze hysteresis`), and the default trot with it.

    play of radius r:   p_k = min(max(p_(k−1), i_k − r), i_k + r); from p = 0 under i = A sin φ
                        (A > r): max(0, i − r) on the first rise, min(A − r, i + r) falling from A,
                        max(r − A, i − r) rising from −A
    PI operator:        H[i] = Σ w_k P_(r_k)[i], torque-making current y = H for |i| ≥ d = Σ w_k r_k,
                        y = i + (|i|/d)(H − i) within (the single play of radius h/2 pinched so
                        was legsim's model before: y = i − (i − p)·min(1, 2|i|/h))
    wiping-out:         once the input passes a previous extremum, the extrema in between are
                        forgotten: the state is the one without them
    congruency:         minor loops between the same two extrema after different histories differ
                        by a constant
    rate independence:  the output depends on the sequence of input values, not on their timing
    inverse (Kuhnen):   for r_0 = 0 < r_1 < … < r_n and w_0 > 0, H⁻¹ is the PI operator with
                        w'_0 = 1/w_0, w'_k = −w_k / ((w_0 + … + w_k)(w_0 + … + w_(k−1))),
                        r'_k = Σ_(j≤k) w_j (r_k − r_j)
"""

import shlex

import numpy as np
import pytest
from cli_runner import legsim_inline
from pydantic import ValidationError

from legsim.analysis.hysteresis_fit import fit_hysteresis
from legsim.app.scenarios import load_config
from legsim.core.config.actuator import HysteresisConfig
from legsim.physics.actuation.hysteresis import HysteresisParams, play_states, torque_current_response
from legsim.sim.loop import run

# a lopsided table (not the default's equal weights), pinch d = Σ w r = 0.375 A
TABLE = HysteresisParams((0.0, 0.25, 0.5, 0.75, 1.0), (0.3, 0.25, 0.2, 0.15, 0.1))
W, R = np.array(TABLE.weights), np.array(TABLE.radii_a)


def _path(*extrema: float, step: float = 0.01) -> np.ndarray:
    """A piecewise-linear current [A] through the extrema, from 0, about `step` A per sample,
    every extremum a sample."""
    points = [0.0, *extrema]
    legs = [np.linspace(a, b, max(2, int(round(abs(b - a) / step)) + 1))[1:] for a, b in zip(points, points[1:])]
    return np.concatenate(legs)


def _operator(current: np.ndarray, table: HysteresisParams = TABLE) -> np.ndarray:
    """H[i] (T,) [A]: the plays' states times the weights."""
    return play_states(np.array(table.radii_a), current) @ np.array(table.weights)


def test_single_play_closed_form():
    """r = 0.3 A under 3 A sin φ from rest, one and a quarter periods: the three branches above."""
    r, amplitude = 0.3, 3.0
    phase = np.linspace(0.0, 2.5 * np.pi, 2501)
    current = amplitude * np.sin(phase)
    p = play_states(np.array([r]), current)[:, 0]
    rise, fall, rise2 = phase <= np.pi / 2, (phase >= np.pi / 2) & (phase <= 3 * np.pi / 2), phase >= 3 * np.pi / 2
    np.testing.assert_allclose(p[rise], np.maximum(0.0, current[rise] - r), atol=1e-12)
    np.testing.assert_allclose(p[fall], np.minimum(amplitude - r, current[fall] + r), atol=1e-12)
    np.testing.assert_allclose(p[rise2], np.maximum(r - amplitude, current[rise2] - r), atol=1e-12)


def test_single_play_is_the_former_model():
    """One play of radius h/2 = 0.1 A with weight 1: y = i − (i − p)·min(1, 2|i|/h) to 1e-15."""
    h = 0.2
    current = _path(1.0, -0.05, 0.08, -1.0, 0.5)
    p = play_states(np.array([h / 2]), current)[:, 0]
    former = current - (current - p) * np.minimum(1.0, 2 * np.abs(current) / h)
    y = torque_current_response(HysteresisParams((h / 2,), (1.0,)).table(), current)
    np.testing.assert_allclose(y, former, rtol=0, atol=1e-15)


def test_pinch_and_major_loop():
    """y = H at |i| ≥ d; within, y has the sign of i and |y| ≤ 2|i| (none at i = 0); beyond the
    largest radius the major loop's branches are 2 d = 0.75 A apart in current (±1 A of y, 3.4 A
    after the reversals at ±4 A: every play has turned, 2 r ≤ 2 A)."""
    current = _path(4.0, -4.0, 4.0, step=0.001)
    y, h = torque_current_response(TABLE.table(), current), _operator(current)
    d = float(W @ R)
    outside = np.abs(current) >= d
    np.testing.assert_allclose(y[outside], h[outside], atol=1e-15)
    assert np.all(y * current >= 0) and np.all(np.abs(y) <= 2 * np.abs(current) + 1e-15)
    n = 4000
    falling, rising = slice(n, 3 * n + 1), slice(3 * n, 5 * n + 1)
    for level in (-1.0, 1.0):
        i_down = np.interp(level, y[falling][::-1], current[falling][::-1])
        i_up = np.interp(level, y[rising], current[rising])
        assert i_up - i_down == pytest.approx(2 * d, abs=1e-9)


def test_wiping_out():
    """History A: 0 → 2 → −1.5 → 1.2 → −0.5 → 1.8 → −1; history B skips the inner pair (1.2,
    −0.5). Rising through 0.5 A towards 1.8 they differ (A remembers its reversal at −0.5); once
    A passes 1.2 its plays are B's (1e-12), so both trace the same output from 1.8 down to −1."""
    head_a, head_b = _path(2.0, -1.5, 1.2, -0.5), _path(2.0, -1.5)
    a = _path(2.0, -1.5, 1.2, -0.5, 1.8, -1.0)
    b = _path(2.0, -1.5, 1.8, -1.0)
    states_a, states_b = play_states(R, a), play_states(R, b)
    at_a = len(head_a) - 1 + 100  # −0.5 + 100 × 0.01 A
    at_b = len(head_b) - 1 + 200  # −1.5 + 200 × 0.01 A
    assert a[at_a] == pytest.approx(0.5) and b[at_b] == pytest.approx(0.5)
    assert abs((states_a[at_a] - states_b[at_b]) @ W) > 0.1
    last_leg = len(_path(1.8, -1.0)) - len(_path(1.8)) + 1  # from 1.8 down to −1, both ends
    np.testing.assert_allclose(states_a[-last_leg:], states_b[-last_leg:], atol=1e-12)


def test_return_point_memory():
    """From 1.2 A (after 0 → 2 → −1.5 → 1.2) an inner excursion to 0.1 and back returns to the
    same play states (so the same output) at 1.2, to 1e-12."""
    start = _path(2.0, -1.5, 1.2)
    current = np.r_[start, np.linspace(1.2, 0.1, 111)[1:], np.linspace(0.1, 1.2, 111)[1:]]
    states = play_states(R, current)
    np.testing.assert_allclose(states[-1], states[len(start) - 1], atol=1e-12)
    assert np.abs(states[len(start) + 109] - states[-1]).max() > 0.1  # at 0.1 A it had moved


def test_minor_loops_are_congruent():
    """Two histories that reach the loop 0.5 ↔ 1.5 A differently (0 → 3 → 0.5 → 1.5 and
    0 → −3 → 1.0 → 0.5 → 1.5), then cycle twice: the torque-making currents (|i| ≥ d: the
    operator's) differ by one constant along the cycles (1e-12), and that constant is not zero
    (the history is remembered)."""
    cycles = np.r_[np.linspace(1.5, 0.5, 101)[1:], np.linspace(0.5, 1.5, 101)[1:]]
    a_start, b_start = _path(3.0, 0.5, 1.5), _path(-3.0, 1.0, 0.5, 1.5)
    a, b = np.r_[a_start, cycles, cycles], np.r_[b_start, cycles, cycles]
    table = TABLE.table()
    shift = torque_current_response(table, a)[len(a_start):] - torque_current_response(table, b)[len(b_start):]
    np.testing.assert_allclose(shift, shift[0], atol=1e-12)
    assert abs(shift[0]) > 0.05


def test_rate_independence():
    """The same loops sampled 10 times finer: at the coarse samples the outputs agree to 1e-12
    (between samples the input is monotone, extrema are samples of both)."""
    phase_fine = np.linspace(0.0, 4.0, 4001)  # periods; the extrema 0.25, 0.75 ... are samples
    amplitude = 2.0 * 0.8 ** np.floor(2 * phase_fine)  # shrinks at every zero crossing
    fine = amplitude * np.sin(2 * np.pi * phase_fine)
    coarse = fine[::10]
    table = TABLE.table()
    np.testing.assert_allclose(torque_current_response(table, fine)[::10], torque_current_response(table, coarse),
                               atol=1e-12)


def test_analytic_inverse():
    """H⁻¹[H[i]] = i to 1e-12 along a random walk from 0 (Kuhnen's inverse, module docstring)."""
    rng = np.random.default_rng(3)
    current = np.cumsum(rng.normal(0.0, 0.05, 5000))
    cumulative = np.cumsum(W)
    inverse_w = np.r_[1 / W[0], -W[1:] / (cumulative[1:] * cumulative[:-1])]
    inverse_r = np.array([np.sum(W[:k + 1] * (R[k] - R[:k + 1])) for k in range(len(R))])
    h = _operator(current)
    recovered = play_states(inverse_r, h) @ inverse_w
    np.testing.assert_allclose(recovered, current, atol=1e-12)


def _measured_loop(rng, table: HysteresisParams, torque_per_amp: float):
    """12 periods of a current sine decaying from 3 to 0.6 A, 2000 samples each: the true current,
    the measured current (1 mA noise), the noise-free torque, the measured torque (0.01 N·m noise)."""
    n = 2000
    amplitude = np.repeat([3.0, 3.0, 2.5, 2.5, 2.0, 2.0, 1.5, 1.5, 1.0, 1.0, 0.6, 0.6], n)
    current = amplitude * np.sin(2 * np.pi * np.arange(amplitude.size) / n)
    torque = torque_per_amp * torque_current_response(table.table(), current)
    return current, current + rng.normal(0.0, 1e-3, current.size), torque, torque + rng.normal(0.0, 0.01, torque.size)


@pytest.mark.parametrize("seed", [0, 1])
def test_identification_from_a_noisy_loop(seed):
    """Known weights (0.1, 0.3, 0.2, 0.25, 0.15) on radii 0-0.2 A, Kt·N = 1.125 N·m/A, noise as in
    _measured_loop; nnls on the same radii recovers each weight within 0.05 and Kt·N within 0.1 %;
    the identified model reproduces the noise-free loop within 2.5 mN·m RMS (a quarter of the
    torque noise) and 0.02 N·m at worst, and its residual against the measured torque is the
    noise (0.01 N·m within 5 %). On a finer grid to 0.4 A the plays beyond 0.2 A get < 0.03."""
    true = HysteresisParams((0.0, 0.05, 0.1, 0.15, 0.2), (0.1, 0.3, 0.2, 0.25, 0.15))
    current, measured_current, clean, measured = _measured_loop(np.random.default_rng(seed), true, 1.125)
    fit = fit_hysteresis(measured_current, measured, np.array(true.radii_a))
    np.testing.assert_allclose(fit.weights, true.weights, atol=0.05)
    assert fit.torque_per_amp == pytest.approx(1.125, rel=1e-3)
    identified = HysteresisParams(tuple(fit.radii_a), tuple(fit.weights)).table()
    error = fit.torque_per_amp * torque_current_response(identified, current) - clean
    assert np.sqrt(np.mean(error**2)) < 2.5e-3 and np.max(np.abs(error)) < 0.02
    assert fit.rms_error_nm == pytest.approx(0.01, rel=0.05)
    wide = fit_hysteresis(measured_current, measured, np.linspace(0.0, 0.4, 9))
    assert np.all(wide.weights[5:] < 0.03)


def test_identification_rejects_records_it_cannot_fit():
    """Too few samples beyond the largest radius, and a torque that falls with the current."""
    current = np.linspace(0.0, 1.0, 100)
    with pytest.raises(ValueError, match="largest radius"):
        fit_hysteresis(current, current, np.array([0.0, 2.0]))
    with pytest.raises(ValueError, match="torque constant"):
        fit_hysteresis(current, -current, np.array([0.0, 0.1]))


def test_config_table_is_checked():
    """Unequal lengths, radii not increasing or negative, negative weights or zero sum: errors
    naming the key; the default's major-loop half-width Σ w r is the former single play's 0.1 A."""
    default = HysteresisConfig()
    assert float(np.dot(default.radii_a, default.weights) / sum(default.weights)) == pytest.approx(0.1)
    for bad, key in (
        ({"radii_a": (0.0, 0.1), "weights": (1.0,)}, "same length"),
        ({"radii_a": (0.1, 0.1), "weights": (1.0, 1.0)}, "increase"),
        ({"radii_a": (-0.1,), "weights": (1.0,)}, "increase"),
        ({"radii_a": (0.1,), "weights": (-1.0,)}, "weights"),
        ({"radii_a": (0.1, 0.2), "weights": (0.0, 0.0)}, "positive sum"),
    ):
        with pytest.raises(ValidationError, match=key):
            HysteresisConfig(**bad)


def test_analyze_hysteresis_cli(tmp_path, capsys):
    """`legsim analyze hysteresis LOOP.csv --radii ...` prints the weights, Kt·N and the --set
    options; those options give a valid config with the fitted table."""
    true = HysteresisParams((0.0, 0.05, 0.1, 0.15, 0.2), (0.1, 0.3, 0.2, 0.25, 0.15))
    _, current, _, torque = _measured_loop(np.random.default_rng(0), true, 1.125)
    loop = tmp_path / "loop.csv"
    np.savetxt(loop, np.column_stack([current, torque]), delimiter=",", header="current_a,torque_nm", comments="")
    code, out, err = legsim_inline(["analyze", "hysteresis", str(loop), "--radii", "0,0.05,0.1,0.15,0.2"], capsys)
    assert code == 0, err
    assert "Kt*N 1.12" in out
    sets = shlex.split(out.strip().splitlines()[-1])[1::2]
    _, cfg = load_config("default", sets, None, None)
    fit = fit_hysteresis(current, torque, np.array(true.radii_a))
    assert cfg.actuator.hysteresis.radii_a == true.radii_a
    np.testing.assert_allclose(cfg.actuator.hysteresis.weights, fit.weights, atol=1e-6)


@pytest.mark.parametrize("content, args, message", [
    (None, [], "file not found"),
    ("current_a,torque\n1,2\n", [], "no column torque_nm"),
    ("current_a,torque_nm\n1,2\nx,3\n", [], "line 3"),
    ("current_a,torque_nm\n1,nan\n2,3\n", [], "finite"),
    ("current_a,torque_nm\n1,2\n", [], "1 data rows"),
    ("current_a,torque_nm\n0,0\n1,1\n2,2\n", ["--radii", "0,3"], "largest radius"),
    ("current_a,torque_nm\n0,0\n1,1\n", ["--radii", "0.2,0.1"], "--radii"),
    ("current_a,torque_nm\n0,0\n1,1\n", ["--radii", "0,a"], "--radii"),
], ids=["missing", "column", "text", "nan", "one row", "radius too big", "decreasing", "not a number"])
def test_analyze_hysteresis_bad_input(tmp_path, capsys, content, args, message):
    """Bad records and options: one line naming what is wrong, exit 2."""
    loop = tmp_path / "loop.csv"
    if content is not None:
        loop.write_text(content)
    code, out, err = legsim_inline(["analyze", "hysteresis", str(loop), *args], capsys)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("legsim: error:") and message in err


# -- closed loop ---------------------------------------------------------------------------------
def _trot(*sets: str):
    _, cfg = load_config("default", list(sets), None, 4.0)
    return cfg, run(cfg, np.random.default_rng(cfg.sim.seed))


def test_default_trot_walks_with_the_hysteresis_and_it_is_the_configured_one():
    """The default trot (4 s) with the default table, logged every physics step: no fall, no
    safety stop, the distance within 2 % of the run without hysteresis; the joint tracking error
    grows with the loop's width (off < default 0.2 A < five times wider, which still walks); and
    fitting the FL knee's own logged current and torque gives back the configured weights and
    Kt·N = 0.125·9 (1e-9: the model in the loop is the table)."""
    cfg, default = _trot("sim.log_dt=0.001")
    _, off = _trot("actuator.hysteresis.enabled=false")
    _, wide = _trot("actuator.hysteresis.radii_a=[0,0.25,0.5,0.75,1.0]")
    for outcome in (default, off, wide):
        assert outcome.status == "ok" and outcome.summary["safety_events"] == []
    s, s_off = default.summary, off.summary
    assert s["distance_m"] == pytest.approx(s_off["distance_m"], rel=0.02)
    assert s_off["joint_rmse_rad"] < s["joint_rmse_rad"] < wide.summary["joint_rmse_rad"]
    c = default.columns
    fit = fit_hysteresis(c["FL_knee_current_A"], c["FL_knee_tau_Nm"], np.array(cfg.actuator.hysteresis.radii_a))
    np.testing.assert_allclose(fit.weights, cfg.actuator.hysteresis.weights, atol=1e-9)
    assert fit.torque_per_amp == pytest.approx(cfg.motor.kt * cfg.robot.gear_ratio, rel=1e-9)
