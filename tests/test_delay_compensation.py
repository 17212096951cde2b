"""control.delay_compensation (sim/controllers.py, control/delay.py) on the buses' delay: the
known delay, the config keys, the analysed loop and the closed-loop trot, on seed 003 §6.2's slow
CAN (`slow_bus`: 4.3 ± 2.1 ms, 12 ms worst) and on the default buses.

Linear loop (analysis/joint_loop.py): L = C·P_d, P_d = P(z)·z^−d; a compensator q_c = F_y·y + F_u·u
makes C = K·F_y/(1 + K·F_u). Smith with the exact model P̂ = P: the closed loop is the delay-free
loop delayed by d, so its step is the delay-free step d samples late.
"""

import json
import math
from pathlib import Path

import numpy as np
import pytest
from cli_runner import legsim_inline

from legsim.analysis.joint_analysis import analyze_joint
from legsim.app.scenarios import load_config
from legsim.core.errors import LegsimInputError
from legsim.sim.controllers import bus_delay_steps, compensated_delay_s
from legsim.sim.loop import run

MEAN_STEPS, WORST_STEPS = 7, 13  # slow_bus: 1 + 6.0 ms mean age; 1 + 12 ms worst (delay + jitter)
TROT_S = 3.0


def slow_bus(*sets: str, duration: float | None = None):
    return load_config("slow_bus", list(sets), None, duration)[1]


def test_the_compensated_delay_is_what_the_buses_imply():
    """Unset: the mean age of the joint-state and command buses' data (1 + 2 ms default; 1 + 6.02 ms
    slow_bus, the FIFO queue behind slow messages included); compensated_delay_s overrides; 0
    with the buses off. The worst case (ADRC's input delay) is delay + jitter per bus: 1 + 12."""
    default = load_config("default", [], None, None)[1]
    assert compensated_delay_s(default) == pytest.approx(3e-3, abs=1e-12)
    assert compensated_delay_s(slow_bus()) == pytest.approx(7.02e-3, abs=0.05e-3)
    assert compensated_delay_s(slow_bus("control.compensated_delay_s=0.009")) == 0.009
    assert compensated_delay_s(slow_bus("buses.enabled=false")) == 0.0
    assert bus_delay_steps(slow_bus()) == WORST_STEPS


@pytest.mark.parametrize("sets, expected", [
    (["control.predict_delay_s=0.0015"], ("predict", 0.0015)),  # seed 002 §5.1's 1.5 ms predictor
    (["control.predict_delay_s=0.0"], ("none", None)),
    (["control.predict_delay_s=0.002", "control.delay_compensation=\"predict\""], ("predict", 0.002)),
])
def test_the_old_predict_delay_key_still_loads(sets, expected):
    """Configs saved with control.predict_delay_s (before delay_compensation) load as "predict"."""
    cfg = load_config("default", sets, None, None)[1]
    assert (cfg.control.delay_compensation, cfg.control.compensated_delay_s) == expected
    assert "predict_delay_s" not in cfg.control.model_dump()


@pytest.mark.parametrize("sets, words", [
    (["control.predict_delay_s=0.002", "control.delay_compensation=\"smith\""], "control.predict_delay_s is the old name"),
    (["control.joint=\"task_smc\"", "control.delay_compensation=\"lead\""], "task_smc works on foot positions"),
    (["control.delay_compensation=\"smyth\""], "control.delay_compensation"),
    (["control.lead_alpha=1.0"], "control.lead_alpha"),
])
def test_bad_compensation_config_is_one_line(sets, words):
    with pytest.raises(LegsimInputError, match=words) as err:
        load_config("default", sets, None, None)
    assert "\n" not in str(err.value)


def margins(cfg, joint: str, delay_steps: int) -> dict:
    return analyze_joint(cfg, "pid", joint, delay_steps=delay_steps)


@pytest.fixture(scope="module")
def slow_bus_margins() -> dict:
    """{(compensation, joint): report} at the mean delay, 7 control steps."""
    return {(kind, joint): margins(slow_bus(f"control.delay_compensation=\"{kind}\""), joint, MEAN_STEPS)
            for kind in ("none", "predict", "lead", "smith") for joint in ("hip", "knee")}


def test_the_slow_bus_breaks_the_plain_pid_loop(slow_bus_margins):
    """Seed 003 §6.2: beyond ~8 ms the PID's phase margin falls below 15°. At the slow bus's mean 7
    ms the hip keeps 12.6° and the knee (J 0.0069 kg·m², crossover 25 Hz) is unstable: negative
    gain and phase margin, its step does not settle."""
    hip, knee = slow_bus_margins["none", "hip"], slow_bus_margins["none", "knee"]
    assert 0.0 < hip["phase_margin_deg"] < 15.0
    assert knee["gain_margin_db"] < 0.0 and knee["phase_margin_deg"] < 0.0
    assert math.isnan(knee["settling_time_s"])


def test_smith_recovers_the_margins_on_the_slow_bus(slow_bus_margins):
    """Smith over 7 steps: both joints stable with PM ≥ 30° and GM ≥ 5 dB (measured hip 8.5 dB /
    32.4°, knee 6.3 dB / 30.3°, at the model's 3 Hz virtual spring), and the knee's step settles.
    The spring costs the step its slow part: the hip overshoots 17.3 % (plain PID 17.8 %; 1.0 %
    with the exact model, next test) and settles in 156 ms (189 ms)."""
    for joint in ("hip", "knee"):
        report = slow_bus_margins["smith", joint]
        assert report["phase_margin_deg"] >= 30.0 and report["gain_margin_db"] >= 5.0, (joint, report)
        assert report["phase_margin_deg"] > slow_bus_margins["none", joint]["phase_margin_deg"] + 15.0
    assert slow_bus_margins["smith", "knee"]["settling_time_s"] < 0.2
    assert slow_bus_margins["smith", "hip"]["settling_time_s"] < slow_bus_margins["none", "hip"]["settling_time_s"]
    assert slow_bus_margins["smith", "hip"]["delay_compensation"] == "smith"


def test_predict_and_lead_buy_hip_phase_with_gain_and_leave_the_knee_unstable(slow_bus_margins):
    """A lead or the q + q̇·T predictor adds phase by raising the loop gain: on the hip PM rises
    (12.6° -> 37.3° predict, 23.1° lead) but GM falls (2.5 -> 1.8, 1.0 dB); the knee's crossover
    moves up to 70-87 Hz, where the 7 ms cost more than they give: still unstable."""
    none_hip = slow_bus_margins["none", "hip"]
    for kind in ("predict", "lead"):
        hip, knee = slow_bus_margins[kind, "hip"], slow_bus_margins[kind, "knee"]
        assert hip["phase_margin_deg"] > none_hip["phase_margin_deg"] + 10.0
        assert hip["gain_margin_db"] < none_hip["gain_margin_db"]
        assert knee["gain_margin_db"] < 0.0 and knee["crossover_hz"] > 2 * slow_bus_margins["none", "knee"]["crossover_hz"]


def test_smith_with_the_exact_model_is_the_delay_free_step_delayed():
    """Without the virtual spring (smith_model_hz = 0) the Smith model is the analysed plant
    itself: the step is the delay-free loop's (the default buses' analysis with delay 0) shifted
    by 7 samples: rise time equal, settling time + 7 ms, overshoot equal."""
    free = margins(slow_bus(), "hip", 0)
    smith = margins(slow_bus("control.delay_compensation=\"smith\"", "control.smith_model_hz=0.0"), "hip", MEAN_STEPS)
    assert smith["rise_time_s"] == pytest.approx(free["rise_time_s"], abs=1e-9)
    assert smith["settling_time_s"] == pytest.approx(free["settling_time_s"] + MEAN_STEPS * 1e-3, abs=1e-9)
    assert smith["overshoot_pct"] == pytest.approx(free["overshoot_pct"], abs=1e-6)


def test_on_the_default_buses_predict_and_lead_raise_the_knee_margin():
    """3 ms (1 + 2 steps): the plain knee has 19.5° of phase margin; predict and lead, told the
    buses' 3 ms, give it 40-42° at the same gain margin (4.0-4.4 dB)."""
    default = {kind: margins(load_config("default", [f"control.delay_compensation=\"{kind}\""], None, None)[1], "knee", 3)
               for kind in ("none", "predict", "lead")}
    assert default["none"]["phase_margin_deg"] < 20.0
    for kind in ("predict", "lead"):
        assert default[kind]["phase_margin_deg"] > 35.0
        assert default[kind]["gain_margin_db"] == pytest.approx(default["none"]["gain_margin_db"], abs=0.5)


def test_tuning_with_a_compensation_is_refused():
    with pytest.raises(LegsimInputError, match="--tune-pm tunes the FOPID without delay compensation"):
        analyze_joint(slow_bus("control.delay_compensation=\"smith\""), "fopid", "hip", tune_pm=65.0)


@pytest.fixture(scope="module")
def slow_bus_trots() -> dict:
    """The slow_bus trot, seed 0, TROT_S, for every compensation: {kind: summary}."""
    return {kind: run(slow_bus(f"control.delay_compensation=\"{kind}\"", duration=TROT_S),
                      np.random.default_rng(0)).summary for kind in ("none", "predict", "lead", "smith")}


def test_on_the_slow_bus_only_smith_keeps_the_trot(slow_bus_trots):
    """Closed loop, seed 0: the plain PID's knees ring until the safety monitor stops them (no-load
    speed exceeded) and the robot falls within ~1 s; predict and lead do not help, as their linear
    knee loops say: each falls (predict at 0.7 s) or thrashes with a worse tracking error than the
    plain PID (lead, seed 0: 0.53 vs 0.19 rad, rolling 21°); Smith trots to the end with a tracking
    error under half the plain PID's (measured 0.053 vs 0.193 rad over what each ran)."""
    s = slow_bus_trots
    assert s["none"]["status"] == "fell" and s["none"]["fell_at_s"] < 1.5
    assert any("qd_max" in e["reason"] for e in s["none"]["safety_events"])
    for kind in ("predict", "lead"):
        assert s[kind]["status"] == "fell" or s[kind]["joint_rmse_rad"] > s["none"]["joint_rmse_rad"]
    smith = s["smith"]
    assert smith["status"] == "ok" and smith["sim_time_s"] == pytest.approx(TROT_S)
    assert smith["joint_rmse_rad"] < 0.5 * s["none"]["joint_rmse_rad"]
    assert smith["roll_max_deg"] < 20.0 and smith["pitch_max_deg"] < 20.0
    assert smith["safety_events"] == []


def test_predict_trots_the_default_buses_but_chatters():
    """The constant-velocity predictor (seed 002 §5.1) told the default buses' 3 ms, closed loop:
    it trots, but q + q̇·T amplifies the quantised encoder's noise by 1 + 2T/dt = 7 at the
    Nyquist frequency, and the torque command varies ~5x faster than the plain PID's (2904 vs
    544 N·m/s over 3 s, seed 0)."""
    summaries = {kind: run(load_config("default", [f"control.delay_compensation=\"{kind}\""], 0, TROT_S)[1],
                           np.random.default_rng(0)).summary for kind in ("none", "predict")}
    assert summaries["predict"]["status"] == "ok"
    assert summaries["predict"]["torque_variation_Nm_per_s"] > 3.0 * summaries["none"]["torque_variation_Nm_per_s"]


def test_the_study_command_writes_its_table(tmp_path, capsys):
    """`legsim study delay-compensation` (docs/control.md's table): one row per compensation in
    study.md, study.json holding the delays the margins were taken at; bad input: one line, exit 2."""
    code, out, _ = legsim_inline(["study", "delay-compensation", "--seeds", "1", "--duration", "1",
                                  "--out", str(tmp_path)], capsys)
    assert code == 0
    folder = Path(out.strip().splitlines()[-1])
    rows = (folder / "study.md").read_text().splitlines()[2:]
    assert [row.split(" | ")[0] for row in rows] == ["| none", "| predict", "| lead", "| smith"]
    assert json.loads((folder / "study.json").read_text())["delay_steps"] == {"mean": MEAN_STEPS, "worst": WORST_STEPS}
    code, _, err = legsim_inline(["study", "delay-compensation", "--seeds", "0", "--out", str(tmp_path)], capsys)
    assert code == 2 and err.count("\n") == 1 and "--seeds" in err
