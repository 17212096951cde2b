"""A simulation that blows up stops with the time and the quantity, and keeps its data."""

from pathlib import Path

import numpy as np

import pytest

from legsim.core.config import Config
from legsim.core.config_io import build_config
from legsim.core.errors import SimulationDiverged
from legsim.sim.assemble import assemble, standing_pose
from legsim.sim.loop import run

# Explicit joint damping is stable only while kd·dt/I_eff < 2: kd = 50 N·m·s/rad at dt = 5 ms on
# leg inertias of ~0.01 kg·m² is far beyond that, with motor and torque limits out of the way.
UNSTABLE = {
    "sim": {"duration_s": 1.0, "physics_dt": 0.005, "control_dt": 0.005, "planner_dt": 0.01, "log_dt": 0.005},
    "control": {"pid": {"kp": 20000.0, "kd": 50.0, "torque_limit": 1e6}},
    "motor": {"current_limit": 1000.0, "supply_voltage": 1000.0, "resistance": 0.01},
    "fall": {"enabled": False},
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


@pytest.mark.parametrize("bad", [np.nan, 1e12])
def test_a_bad_state_is_not_silently_reset(bad):
    """MuJoCo's auto-reset is off: a NaN or huge joint velocity stops the plant at its next step,
    naming the joint, instead of restarting from the initial pose."""
    rig = assemble(Config())
    qpos, _ = standing_pose(rig)
    rig.plant.set_state(qpos)
    for _ in range(5):
        rig.plant.step(np.zeros(12))
    rig.plant.data.qvel[7] = bad  # dof 7: FL_hip (dofs 0-5 belong to the free root joint)
    with pytest.raises(SimulationDiverged, match="qvel of FL_hip"):
        for _ in range(3):
            rig.plant.step(np.zeros(12))
    assert rig.plant.time > 0.004  # the clock did not go back to zero
