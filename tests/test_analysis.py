"""legsim.analysis against python-control as the oracle, and seed 001's FOPID-vs-PID comparison.

(a) The closed-loop step of the real JointPid class (step_response.py) equals python-control's
    step of the same discrete loop, built independently here from the PID's difference equations:
    u = (kp + ki·dt/(z − 1))·(r − y) − kd·H(z)·(z − 1)/(dt·z)·y  (q̇_ref = 0 for a step, so the D
    term acts on the measured rate), y = P_zoh(z)·u.
(b) Our margins (margins.py) equal control.margin on L(z) = C(z)·P_zoh(z) written as a
    python-control TF, for the PID and for a short-memory Grünwald-Letnikov FOPID (an FIR), and a
    pure delay of d samples lowers the phase margin by exactly ω_c·d·dt.
(c) Seed 001 §4.1: the hip step (0.2 rad) with the FOPID tuned for PM ≥ 65° against the integer
    PID of the same bandwidth.
"""

import math

import control
import numpy as np
import pytest
from scipy import signal

from legsim.analysis.joint_analysis import analyze_joint
from legsim.analysis.joint_loop import (
    JointLoop,
    build_joint_loop,
    joint_index,
    joint_plant,
)
from legsim.analysis.margins import frequency_grid, loop_margins
from legsim.analysis.step_response import simulate_step
from legsim.app.scenarios import load_config
from legsim.control.fopid import FopidGains, FractionalPid
from legsim.control.pid import JointPid, PidGains

DT = 1e-3  # [s] control period of the hand-built loops
TAU_E = 5e-4 / 0.6  # [s] L/R of the default motor
INERTIA = np.array([0.02, 0.05])  # [kg·m²] two joints with their own plants
DAMPING = 0.05  # [N·m·s/rad]


def pid(kp, ki, kd, cutoff_hz=100.0, n=2) -> JointPid:
    """A linear JointPid over n joints: no integral separation, limits far away."""
    gains = PidGains(
        kp=np.full(n, kp), ki=np.full(n, ki), kd=np.full(n, kd), integral_limit=1e9, integral_separation_rad=None,
        derivative_filter_hz=cutoff_hz, derivative_filter_order=2,
    )
    return JointPid(gains, np.full(n, 1e9), DT)


def loop_of(controller, joint: int, tau_e_s: float, delay_steps: int = 0) -> JointLoop:
    plants = tuple(joint_plant(j, tau_e_s, DT, DAMPING, delay_steps) for j in INERTIA)
    return JointLoop(controller, INERTIA, plants, joint, DT)


def oracle_plant(inertia: float, tau_e_s: float) -> control.TransferFunction:
    """P(s) = 1/(J s² + b s)·1/(τ_e s + 1), ZOH-discretised by python-control."""
    p = control.tf([1.0], [inertia, DAMPING, 0.0])
    if tau_e_s:
        p = p * control.tf([1.0], [tau_e_s, 1.0])
    return control.c2d(p, DT, method="zoh")


def oracle_pid_parts(kp, ki, kd, cutoff_hz=100.0):
    """(PI part on the error, D part on the measurement) as discrete TFs; H = 2nd-order Butterworth."""
    b, a = signal.butter(2, cutoff_hz, fs=1.0 / DT)
    pi = kp + ki * control.tf([DT], [1.0, -1.0], DT)
    d = kd * control.tf(b, a, DT) * control.tf([1.0, -1.0], [DT, 0.0], DT)
    return pi, d


# -- (a) step of the real class vs python-control's closed loop ------------------------------------
@pytest.mark.parametrize("joint", [0, 1])
def test_pid_step_matches_python_control_step_info(joint):
    """2nd-order plant (τ_e = 0), kp = 60, ki = 40, kd = 0.6: ζ ≈ (kd + b)/(2√(kp J)) ≈ 0.3 for
    J = 0.02, a clear overshoot. Same samples to 1e-9 of the step, so the step_info metrics agree:
    overshoot within 1 point, settling time within 5 %."""
    kp, ki, kd, step_rad = 60.0, 40.0, 0.6, 0.2
    ours = simulate_step(loop_of(pid(kp, ki, kd), joint, 0.0), step_rad, horizon_s=1.0)
    pi, d = oracle_pid_parts(kp, ki, kd)
    plant = control.ss(oracle_plant(INERTIA[joint], 0.0), inputs="u", outputs="y")
    closed = control.interconnect(
        [plant, control.ss(pi, inputs="e", outputs="u_pi"), control.ss(d, inputs="y", outputs="u_d"),
         control.summing_junction(["r", "-y"], "e", dt=DT), control.summing_junction(["u_pi", "-u_d"], "u", dt=DT)],
        inputs="r", outputs="y",
    )
    response = control.step_response(closed, ours.time_s)
    np.testing.assert_allclose(ours.angle_rad / step_rad, response.outputs, atol=1e-9)
    expected = control.step_info(closed, ours.time_s)
    got = ours.metrics()
    print(f"J = {INERTIA[joint]}: ours {got}, python-control {expected}")
    assert expected["Overshoot"] > 10.0  # the case does test overshoot
    assert abs(got["overshoot_pct"] - expected["Overshoot"]) <= 1.0
    assert got["settling_time_s"] == pytest.approx(expected["SettlingTime"], rel=0.05)
    assert got["rise_time_s"] == pytest.approx(expected["RiseTime"], abs=DT)


# -- (b) margins vs control.margin -------------------------------------------------------------------
def assert_margins_match(loop: JointLoop, open_loop: control.TransferFunction):
    ours = loop_margins(loop.response, frequency_grid(DT))
    gm, pm, w_180, w_c = control.margin(open_loop)
    print(f"ours {ours}; python-control GM {20 * np.log10(gm):.4f} dB, PM {pm:.4f} deg, w180 {w_180:.4f}, wc {w_c:.4f}")
    assert ours.gain_margin_db == pytest.approx(20 * np.log10(gm), rel=0.01)
    assert ours.phase_margin_deg == pytest.approx(pm, rel=0.01)
    assert ours.crossover_rad_s == pytest.approx(w_c, rel=0.01)
    assert ours.phase_crossover_rad_s == pytest.approx(w_180, rel=0.01)


@pytest.mark.filterwarnings("ignore:stability_margins")
def test_pid_margins_match_control_margin():
    """kp = 80, ki = 10, kd = 1.5, Butterworth 100 Hz, J = 0.02 with the motor lag: L = C·P as TFs."""
    kp, ki, kd = 80.0, 10.0, 1.5
    pi, d = oracle_pid_parts(kp, ki, kd)
    assert_margins_match(loop_of(pid(kp, ki, kd), 0, TAU_E), (pi + d) * oracle_plant(INERTIA[0], TAU_E))


def gl_fir(alpha: float, n_terms: int) -> control.TransferFunction:
    """dt^(−α)·Σ_k w_k z^(−k), w_0 = 1, w_k = w_(k−1)·(1 − (α + 1)/k), as a TF in z."""
    w = [1.0]
    for k in range(1, n_terms):
        w.append(w[-1] * (1.0 - (alpha + 1.0) / k))
    return control.tf(np.array(w) * DT ** (-alpha), np.r_[1.0, np.zeros(n_terms - 1)], DT)


@pytest.mark.filterwarnings("ignore:stability_margins")
def test_fractional_margins_match_control_margin():
    """GL FOPID with 12 terms: C(z) = kp + ki·I^0.9(z) + kd·D^0.7(z), both FIRs, on J = 0.05."""
    kp, ki, kd, lam, mu, terms = 40.0, 5.0, 1.2, 0.9, 0.7, 12
    gains = FopidGains(kp=np.full(2, kp), ki=np.full(2, ki), kd=np.full(2, kd), lam=lam, mu=mu, memory=terms)
    loop = loop_of(FractionalPid(gains, np.full(2, 1e9), DT), 1, TAU_E)
    c = kp + ki * gl_fir(-lam, terms) + kd * gl_fir(mu, terms)
    assert_margins_match(loop, c * oracle_plant(INERTIA[1], TAU_E))


def test_delay_lowers_phase_margin_by_omega_c_times_delay():
    """z^(−d) has |·| = 1 and phase −ω·d·dt: same ω_c, PM(d) = PM(0) − ω_c·d·dt·180/π, d = 3."""
    grid = frequency_grid(DT)
    base = loop_margins(loop_of(pid(80.0, 0.0, 1.5), 0, TAU_E).response, grid)
    delayed = loop_margins(loop_of(pid(80.0, 0.0, 1.5), 0, TAU_E, delay_steps=3).response, grid)
    assert delayed.crossover_rad_s == pytest.approx(base.crossover_rad_s, rel=1e-9)
    expected = base.phase_margin_deg - math.degrees(base.crossover_rad_s * 3 * DT)
    assert delayed.phase_margin_deg == pytest.approx(expected, abs=1e-6)


# -- (c) seed 001 §4.1: tuned FOPID vs the integer PID of the same bandwidth --------------------------
@pytest.fixture(scope="module")
def default_cfg():
    return load_config("default", [], None, None)[1]


@pytest.fixture(scope="module")
def tuned(default_cfg):
    """One tuning run on the default hip joint: the report of ``legsim analyze joint --tune-pm 65``."""
    return analyze_joint(default_cfg, "fopid", "hip", tune_pm=65.0, step_rad=0.2)


def test_tuned_fopid_reaches_the_phase_margin_with_a_flat_phase(tuned, default_cfg):
    """Rebuilt from the printed --set overrides, the FOPID loop has PM = 65° at the target ω_c and
    d∠L/d ln ω ≈ 0 there (central difference over ±1 % in ω, independent of the tuner's 1e-4)."""
    from legsim.sim.rig import assemble
    from legsim.sim.controllers import make_controller

    cfg = load_config("default", tuned["tuning"]["set"], None, None)[1]
    model = assemble(cfg).joint_model
    loop = build_joint_loop(cfg, model, make_controller(cfg, model, "fopid"), joint_index("hip"))
    margins = loop_margins(loop.response, frequency_grid(cfg.sim.control_dt))
    w_c = 2 * np.pi * tuned["tuning"]["target_crossover_hz"]
    assert margins.phase_margin_deg == pytest.approx(65.0, abs=1e-6)
    assert margins.crossover_rad_s == pytest.approx(w_c, rel=1e-6)
    ends = loop.response(w_c * np.array([0.99, 1.01]))
    slope_rad = np.angle(ends[1] / ends[0]) / (math.log(1.01) - math.log(0.99))
    untuned = build_joint_loop(default_cfg, model, make_controller(default_cfg, model, "fopid"), loop.joint)
    ends = untuned.response(w_c * np.array([0.99, 1.01]))
    untuned_slope_rad = np.angle(ends[1] / ends[0]) / (math.log(1.01) - math.log(0.99))
    print(f"phase slope at w_c: tuned {slope_rad:.2e} rad, configured FOPID {untuned_slope_rad:.2e} rad")
    assert abs(slope_rad) < 1e-3 < abs(untuned_slope_rad)
    assert tuned["tuning"]["iso_damping"]


SEED_CROSSOVER_HZ = 28.0 / (2 * math.pi)  # seed 001 §4.1 tunes at ω_c = 28 rad/s


@pytest.fixture(scope="module")
def seed_tuning(default_cfg):
    """``legsim analyze joint --controller fopid --joint hip --tune-pm 65 --crossover-hz 4.456``."""
    return analyze_joint(default_cfg, "fopid", "hip", tune_pm=65.0, step_rad=0.2, crossover_hz=SEED_CROSSOVER_HZ)


def test_same_bandwidth_pid_is_the_integer_order_loop_at_the_same_crossover_and_margin(tuned):
    """The comparison PID: λ = μ = 1, kp and kd from |L(ω_c)| = 1 and ∠L(ω_c) = PM − 180° at the
    tuned FOPID's ω_c: both margins and crossovers agree, only the phase slope differs."""
    pid_report, hip = tuned["pid_same_bandwidth"], joint_index("hip")
    params = pid_report["parameters"]
    assert params["lam"] == 1.0 and params["mu"] == 1.0
    assert params["kp"][hip] == pytest.approx(pid_report["kp"]) and params["kd"][hip] == pytest.approx(pid_report["kd"])
    assert pid_report["crossover_hz"] == pytest.approx(tuned["fopid"]["crossover_hz"], rel=1e-6)
    assert pid_report["phase_margin_deg"] == pytest.approx(65.0, abs=1e-6)


def test_seed_001_fopid_overshoots_less_than_the_pid_of_the_same_bandwidth(seed_tuning):
    """Seed 001 §2/§4: a 0.2 rad hip step, FOPID (tuned for PM ≥ 65° with a flat phase at the seed's
    ω_c = 28 rad/s) against the integer PID of the same bandwidth; the seed claims 9 % vs 32 %
    overshoot and 210 ms vs 480 ms settling (2 %). Measured (printed for docs/control.md): the FOPID
    overshoots less and settles sooner on the nominal hip, and its worst overshoot over the joint
    inertia × 0.5 … 3 (the seed's > 300 % inertia change of a swinging leg) stays below the
    PID's worst: the flat phase keeps the damping when the loop gain changes."""
    fopid, pid_ = seed_tuning["fopid"], seed_tuning["pid_same_bandwidth"]
    for name, r in (("fopid (tuned)", fopid), ("pid same bandwidth", pid_)):
        print(f"{name}: PM {r['phase_margin_deg']:.1f} deg, GM {r['gain_margin_db']:.1f} dB, "
              f"crossover {r['crossover_hz']:.2f} Hz, rise {r['rise_time_s']} s, settling {r['settling_time_s']} s, "
              f"overshoot {r['overshoot_pct']:.2f} %, saturated {r['saturated_s']} s")
    scan = seed_tuning["inertia_scan"]
    for label in ("fopid", "pid_same_bandwidth"):
        print(label, [f"J x{k}: PM {c['phase_margin_deg']:.1f} OS {c['overshoot_pct']:.2f} %"
                      for k, c in zip(scan["inertia_scale"], scan[label])])
    print("tuning", seed_tuning["tuning"])
    assert fopid["phase_margin_deg"] >= 65.0 - 1e-6 and seed_tuning["tuning"]["iso_damping"]
    assert fopid["overshoot_pct"] <= pid_["overshoot_pct"]
    assert fopid["settling_time_s"] <= pid_["settling_time_s"]
    worst = {label: max(c["overshoot_pct"] for c in scan[label]) for label in ("fopid", "pid_same_bandwidth")}
    assert worst["fopid"] <= worst["pid_same_bandwidth"]
    spread = {label: np.ptp([c["phase_margin_deg"] for c in scan[label]]) for label in ("fopid", "pid_same_bandwidth")}
    assert spread["fopid"] < spread["pid_same_bandwidth"]  # iso-damping: the margin moves less


@pytest.mark.parametrize("tau_d_s", [0.0005, 0.005])
def test_driver_lag_costs_its_phase_at_the_crossover(tau_d_s):
    """The driver's current loop 1/(τ_d s + 1) multiplies L by a gain 1/√(1 + (ωτ_d)²) and a phase
    −atan(ωτ_d). At the new crossover ω_c', PM' = PM₀(ω_c') − atan(ω_c' τ_d), PM₀(ω) = ∠L₀(jω) + 180°
    of the lag-free loop (up to the ZOH of the product vs the product of ZOHs: < 0.2° here)."""
    controller = pid(60.0, 0.0, 1.5)
    plants = [tuple(joint_plant(j, 0.0, DT, DAMPING, 0, lag) for j in INERTIA) for lag in (0.0, tau_d_s)]
    free, lagged = (JointLoop(controller, INERTIA, p, 0, DT) for p in plants)
    omega = frequency_grid(DT)
    m = loop_margins(lagged.response, omega)
    w_c = np.array([m.crossover_rad_s])
    pm_free_at_wc = float(np.remainder(np.angle(free.response(w_c), deg=True), 360.0)[0] - 180.0)
    expected = pm_free_at_wc - math.degrees(math.atan(m.crossover_rad_s * tau_d_s))
    assert m.phase_margin_deg == pytest.approx(expected, abs=0.2)
    assert m.phase_margin_deg < loop_margins(free.response, omega).phase_margin_deg
