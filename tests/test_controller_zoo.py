"""Acceptance 9 (issue 3): every joint controller trots the default scenario without falling.

Each ``control.joint`` choice runs the full default scenario (10 s trot at 0.5 m/s on flat
ground, same seed) with its default parameters. What a user checks: the robot did not fall (the
run's status is "ok", not "fell"), it went forward at roughly the command (mean speed within
25 % of 0.5 m/s), the trunk stayed level (roll and pitch under 15°), the safety monitor never
tripped, and the controller tracked its joints (RMSE under 0.05 rad, ~3°).

Controller options (5 s each, same seed): each walks, and has the effect it is there for against
its baseline — the ESO velocity smooths the torque, feed-forward lowers the tracking error, the
gain schedule scales kp with the pitch, the integral removes the mean error, Oustaloup is the
band-limited fractional derivative, adaptive SMC tracks better, the standing hybrid is its PID.
"""

import numpy as np
import pytest

from legsim.app.scenarios import load_config
from legsim.control.pid import JointPid
from legsim.core.config.control import CONTROLLERS
from legsim.core.layout import JOINT_NAMES, QUADRUPED
from legsim.sim.loop import run


@pytest.fixture(scope="module", params=list(CONTROLLERS))
def trot(request):
    _, cfg = load_config("default", [f"control.joint={request.param}"], None, None)
    return request.param, run(cfg, np.random.default_rng(cfg.sim.seed))


def test_controller_trots_the_default_scenario_without_falling(trot):
    controller, outcome = trot
    s = outcome.summary
    assert outcome.status == "ok", f"{controller}: {outcome.message}"
    assert s["controller"] == controller
    assert s["sim_time_s"] == pytest.approx(10.0)
    assert s["mean_speed_mps"] == pytest.approx(0.5, rel=0.25), controller
    assert s["roll_max_deg"] < 15.0 and s["pitch_max_deg"] < 15.0, controller
    assert s["safety_events"] == [], controller
    assert s["joint_rmse_rad"] < 0.05, controller


def test_controller_torque_statistics_are_consistent(trot):
    """peak |τ_cmd| within the torque limit Kt·N·I_max = 0.125·9·28 = 31.5 N·m; the torque
    saturation fraction in [0, 1]; the mean |dτ/dt| positive and finite (a walking robot's
    torques change)."""
    controller, outcome = trot
    s = outcome.summary
    assert 0.0 < s["peak_torque_cmd_Nm"] <= 31.5 + 1e-9, controller
    assert 0.0 <= s["torque_saturation_frac"] <= 1.0
    assert 0.0 < s["torque_variation_Nm_per_s"] < np.inf


OPTION_S = 5.0  # [s] of the default trot for each controller option and its baseline


@pytest.fixture(scope="module")
def trot_5s():
    """``trot_5s(*sets)``: the default scenario for OPTION_S with these overrides (runs cached, so
    a baseline runs once); also checks what every option must keep: it walks without a fall or a
    safety stop, level (roll under 15°) and tracking (RMSE under 0.05 rad)."""
    cache = {}

    def simulate(*sets: str):
        if sets not in cache:
            _, cfg = load_config("default", list(sets), None, OPTION_S)
            outcome = run(cfg, np.random.default_rng(cfg.sim.seed))
            s = outcome.summary
            assert s["status"] == "ok" and s["safety_events"] == [], sets
            assert s["roll_max_deg"] < 15.0 and s["joint_rmse_rad"] < 0.05, sets
            cache[sets] = outcome
        return cache[sets]

    return simulate


def _mean_error_rad(outcome, after_s: float = 1.5) -> float:
    """Mean over the joints of |mean(q_ref − q)| after the command ramp [rad]: the steady part
    of the tracking error that an integrator removes."""
    c = outcome.columns
    later = c["time_s"] > after_s
    return float(np.mean([abs(np.mean((c[f"{j}_qref_rad"] - c[f"{j}_q_rad"])[later])) for j in JOINT_NAMES]))


def test_eso_velocity_smooths_the_d_term(trot_5s):
    """control.velocity_source = "eso": the ESO's velocity (80 Hz) instead of the backward
    difference of the 14-bit encoders feeds the D term: the torque command varies less than half
    as fast (measured 239 vs 557 N·m/s) for at most 10 % more tracking error (+4 %). At the former
    40 Hz the observer's lag at the joint loops' crossover made them ring (RMSE 2.1×, 4.4× the
    energy)."""
    pid, eso = trot_5s().summary, trot_5s('control.velocity_source="eso"').summary
    assert eso["torque_variation_Nm_per_s"] < 0.5 * pid["torque_variation_Nm_per_s"]
    assert eso["joint_rmse_rad"] < 1.1 * pid["joint_rmse_rad"]


@pytest.mark.parametrize("option", ['control.feedforward="computed_torque"', "control.motor_feedforward=true"])
def test_feedforward_lowers_the_tracking_error(trot_5s, option):
    """Feed-forward of the reference's acceleration (M q̈_ref, or the reflected rotor inertia
    I_r N² q̈_ref) leaves less for the feedback to do: joint RMSE at least 3 % below the
    gravity-only PID's (measured −6 % and −5 %)."""
    assert trot_5s(option).summary["joint_rmse_rad"] < 0.97 * trot_5s().summary["joint_rmse_rad"]


def test_gain_schedule_scales_the_gains_it_should(trot_5s, monkeypatch):
    """kp factors 1.0, 1.2, 1.4 at |pitch| 0, 5, 10° (both step frequencies): at every control
    step the kp in use is the base kp × (1 + 0.04·|pitch°|) for the pitch the PID saw (1e-12), ki
    and kd stay the base gains, and the factor does move during the trot (by more than 2 %)."""
    seen = []
    step = JointPid.step

    def spy(self, ref, fb, tau_ff):
        torque = step(self, ref, fb, tau_ff)
        seen.append((abs(fb.pitch_rad), self.current_gains.copy()))
        return torque

    monkeypatch.setattr(JointPid, "step", spy)
    _, cfg = load_config("default", [], None, None)
    base = np.stack([QUADRUPED.per_kind(getattr(cfg.control.pid, name)) for name in ("kp", "ki", "kd")])
    trot_5s("control.pid.schedule.enabled=true", "control.pid.schedule.kp_scale=[[1.0,1.0],[1.2,1.2],[1.4,1.4]]")
    pitch_deg = np.rad2deg([p for p, _ in seen])
    used = np.array([g for _, g in seen])
    factor = np.interp(pitch_deg, [0.0, 5.0, 10.0], [1.0, 1.2, 1.4])
    np.testing.assert_allclose(used[:, 0], base[0] * factor[:, None], rtol=1e-12)
    np.testing.assert_array_equal(used[:, 1:], np.broadcast_to(base[1:], used[:, 1:].shape))
    assert factor.max() - factor.min() > 0.02


def test_integral_removes_the_mean_error(trot_5s):
    """control.pid.ki = 20: the steady part of the tracking error (_mean_error_rad) falls to less
    than half the PD's (measured 2.1 vs 5.6 mrad)."""
    assert _mean_error_rad(trot_5s("control.pid.ki=20")) < 0.5 * _mean_error_rad(trot_5s())


def test_oustaloup_is_the_band_limited_fractional_derivative(trot_5s):
    """control.fopid.method = "oustaloup" approximates the same D^0.85 as the Grünwald-Letnikov
    default, band-limited to 0.01-1000 rad/s: above the band its gain falls (0.53 of ω^0.85 at
    2000 rad/s, GL 0.86), so the torque command varies less (measured 578 vs 632 N·m/s); in the band
    it lags more (−14° at 300 rad/s, GL −7°), so it tracks a little worse, within 15 % (+10 %)."""
    gl = trot_5s("control.joint=fopid").summary
    oustaloup = trot_5s("control.joint=fopid", 'control.fopid.method="oustaloup"').summary
    assert oustaloup["torque_variation_Nm_per_s"] < gl["torque_variation_Nm_per_s"]
    assert oustaloup["joint_rmse_rad"] == pytest.approx(gl["joint_rmse_rad"], rel=0.15)
    assert oustaloup["joint_rmse_rad"] != gl["joint_rmse_rad"]


def test_adaptive_smc_tracks_better(trot_5s):
    """control.smc.adaptive: k2 grows from 5 by γ|s| where the sliding variable stays large, so the
    joints track at least 5 % better than with the fixed k2 = 5 (measured −10 %)."""
    fixed = trot_5s("control.joint=smc").summary
    adaptive = trot_5s("control.joint=smc", "control.smc.adaptive=true").summary
    assert adaptive["joint_rmse_rad"] < 0.95 * fixed["joint_rmse_rad"]


def test_hybrid_standing_is_its_pid(trot_5s):
    """control.joint = hybrid with a zero speed command (below walk_speed): the PID side runs the
    whole time, so the run is the plain PID's to the last digit."""
    pid, hybrid = trot_5s("command.vx=0").summary, trot_5s("control.joint=hybrid", "command.vx=0").summary
    for key in ("joint_rmse_rad", "energy_J", "torque_variation_Nm_per_s", "distance_m"):
        assert hybrid[key] == pid[key], key
