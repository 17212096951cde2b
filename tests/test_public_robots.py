"""The public quadruped files of the pybullet wheel (a test-only dependency), as a new user would
try them: each serial 4 × 3 file passes `legsim check-model` with its legs found by geometry
(numbered joint names, a y-up trunk, flipped axes), the closed-linkage Minitaur family is refused
in one line, and two of the files that failed before (mini_cheetah, laikago.urdf) trot in closed
loop. benchmarks/robot_files_table.py measures all of them for docs/robots.md."""

import json
from pathlib import Path

import numpy as np
import pybullet_data
import pytest
from test_robot_import import legsim

from legsim.app.scenarios import load_config
from legsim.sim.loop import run

DATA = Path(pybullet_data.getDataPath())
# file, the file's joint for FL_abad and RR_knee (by geometry), how the import read it
SERIAL = [
    ("a1/a1.urdf", "FL_hip_joint", "RR_lower_joint", ""),
    ("aliengo/aliengo.urdf", "FL_hip_joint", "RR_lower_joint", ""),
    ("laikago/laikago.urdf", "FL_hip_motor_2_chassis_joint", "RR_lower_leg_2_upper_leg_joint",
     "+z is forward, +y is up"),
    ("laikago/laikago_toes.urdf", "FL_hip_motor_2_chassis_joint", "RR_lower_leg_2_upper_leg_joint", "+y is up"),
    ("laikago/laikago_toes_limits.urdf", "FL_hip_motor_2_chassis_joint", "RR_lower_leg_2_upper_leg_joint", "+y is up"),
    ("laikago/laikago_toes_zup.urdf", "FL_hip_motor_2_chassis_joint", "RR_lower_leg_2_upper_leg_joint", "FL_hip"),
    ("laikago/laikago_toes_zup_lores.urdf", "FL_hip_motor_2_chassis_joint", "RR_lower_leg_2_upper_leg_joint", "FL_hip"),
    ("mini_cheetah/mini_cheetah.urdf", "torso_to_abduct_fl_j", "thigh_hr_to_knee_hr_j", "−(file angle)"),
    ("quadruped/spirit40.urdf", "8", "7", "FL_knee (knee): legsim's angle = (file angle) − 3.1416 rad"),
    ("quadruped/spirit40newer.urdf", "FL_hip_joint", "RR_lower_joint", "− 3.1416 rad"),
    ("quadruped/vision60.urdf", "8", "7", "FL_hip (hip): legsim's angle = −(file angle) + 1.5708 rad"),
]


@pytest.mark.parametrize("name, fl_abad, rr_knee, note", SERIAL, ids=[s[0] for s in SERIAL])
def test_public_file_passes_check_model(capsys, name, fl_abad, rr_knee, note):
    """Exit 0, the motors hold it standing, M(q) SPD, analytic legs, mapped by position (the
    numbered vision60 and spirit40 joints: 8 is the front-left abad, 7 the rear-right knee)."""
    code, out, err = legsim(capsys, "check-model", DATA / name, "--json")
    report = json.loads(out)
    assert code == 0 and report["ok"], (err, report["problems"])
    assert report["standing"]["torque_margin"] > 1 and report["mass_matrix"]["spd"]
    assert report["ik"] == "analytic abad-hip-knee"
    joints = {j["joint"]: j["file_joint"] for j in report["joints"]}
    assert (joints["FL_abad"], joints["RR_knee"]) == (fl_abad, rr_knee)
    assert report["mapping_warnings"] == []
    assert any(note in line for line in report["import_notes"]) if note else report["import_notes"] == []


@pytest.mark.parametrize("name, words", [
    ("quadruped/minitaur.urdf",
     "2 in each quarter of the trunk: a leg driven by several motors through a closed linkage"),
    ("quadruped/minitaur_fixed_all.urdf", "found 0 legs"),
    ("mjcf/ant.xml", "leg FL has 2 revolute joints (hip_1, ankle_1): a leg with no knee"),
])
def test_file_legsim_cannot_walk_is_refused_in_one_line(capsys, name, words):
    code, out, err = legsim(capsys, "check-model", DATA / name)
    assert code == 2 and out == "" and len(err.strip().splitlines()) == 1 and words in err


@pytest.mark.parametrize("name", ["mini_cheetah/mini_cheetah.urdf", "laikago/laikago.urdf"])
def test_public_robot_trots_3_s(name):
    """`legsim run --robot FILE --set command.vx=0.3`, 3 s (1 s ramp): no fall, at least 80 % of
    the ramped command's mean speed, roll and pitch under 10°. Before: mini_cheetah could not be
    mapped, laikago.urdf blamed robot.shank_length = 0 (its legs end in meshes, no toe link)."""
    _, cfg = load_config("default", [f"robot.source={json.dumps(str(DATA / name))}", "command.vx=0.3",
                                     "sim.duration_s=3"], None, None)
    outcome = run(cfg, np.random.default_rng(cfg.sim.seed))
    s = outcome.summary
    assert outcome.status == "ok" and not s["fell"], outcome.message
    assert s["mean_speed_mps"] > 0.8 * s["commanded_speed_mps"]
    assert s["roll_max_deg"] < 10 and s["pitch_max_deg"] < 10
