"""A simulation that blows up stops with the time and the quantity, and keeps its data."""

from pathlib import Path

import numpy as np
import pytest

from legsim.core.config import Config
from legsim.core.config.io import build_config
from legsim.core.errors import SimulationDiverged
from legsim.sim.rig import assemble
from legsim.sim.loop import run

# Explicit joint damping is stable only while kd·dt/I_eff < 2: kd = 50 N·m·s/rad at dt = 5 ms on
# leg inertias of ~0.01 kg·m² is far beyond that, with motor and torque limits out of the way.
UNSTABLE = {
    "sim": {"duration_s": 1.0, "physics_dt": 0.005, "control_dt": 0.005, "planner_dt": 0.01, "log_dt": 0.005},
    # the safety monitor would stop this into damping before it blows up (test below): off here
    "control": {"torque_limit": 1e6, "pid": {"kp": 20000.0, "kd": 50.0, "derivative_filter_hz": 50.0},
                "safety": {"enabled": False}},
    "motor": {"current_limit": 1000.0, "supply_voltage": 1000.0, "resistance": 0.01},
    "fall": {"enabled": False},
    # the ideal robot: no bus delay or sensor model between the blow-up and what the loop sees
    "sensors": {"encoder": {"enabled": False}, "imu": {"enabled": False}, "calibration": {"enabled": False}},
    "buses": {"enabled": False},
    "estimation": {"estimator": "ground_truth"},
}


def test_divergence_is_reported_with_time_and_quantity(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    outcome = run(build_config(UNSTABLE), np.random.default_rng(0))
    assert outcome.status == "diverged"
    assert "diverged at t = " in outcome.message and ("qvel of " in outcome.message or "qpos of " in outcome.message)
    stop_s = float(outcome.message.split("t = ")[1].split(" s")[0])
    assert 0.0 < stop_s < 1.0
    times = outcome.columns["time_s"]
    assert len(times) > 5 and times[-1] <= stop_s  # data kept up to the divergence
    assert np.isfinite(outcome.columns["base_pos_w_z_m"]).all()
    assert outcome.summary["status"] == "diverged" and outcome.summary["error"] == outcome.message
    assert not list(Path(tmp_path).iterdir())  # no MUJOCO_LOG.TXT left in the working directory


def test_safety_monitor_stops_the_same_run_into_damping():
    """With control.safety on, the oscillation trips the monitor (joint speed beyond the motors'
    no-load speed V/(Ke·N), or a joint beyond its range, for 3 control steps in a row): the run
    ends without diverging and the summary names the joint and the limit."""
    unstable = {**UNSTABLE, "control": {**UNSTABLE["control"], "safety": {"enabled": True}}}
    outcome = run(build_config(unstable), np.random.default_rng(0))
    assert outcome.status == "ok"
    events = outcome.summary["safety_events"]
    assert len(events) == 1 and 0.0 < events[0]["time_s"] < 1.0
    assert "consecutive" in events[0]["reason"] and "_" in events[0]["reason"].split()[0]  # e.g. FL_knee


@pytest.mark.parametrize("bad", [np.nan, 1e12])
def test_a_bad_state_is_not_silently_reset(bad):
    """MuJoCo's auto-reset is off: a NaN or huge joint velocity stops the plant at its next step,
    naming the joint, instead of restarting from the initial pose."""
    rig = assemble(Config())
    qpos = rig.qpos0
    rig.plant.set_state(qpos)
    for _ in range(5):
        rig.plant.step(np.zeros(12))
    rig.plant.data.qvel[7] = bad  # dof 7: FL_hip (dofs 0-5 belong to the free root joint)
    with pytest.raises(SimulationDiverged, match="qvel of FL_hip"):
        for _ in range(3):
            rig.plant.step(np.zeros(12))
    assert rig.plant.time > 0.004  # the clock did not go back to zero
