"""Leg mapping by geometry (robots/imported/leg_mapping.py, robots/imported/trunk_frame.py) and legsim's joint
convention on imported legs (robots/imported/leg_convention.py): joints named by numbers in any order
map by where their legs leave the trunk, names only confirm, robot_file.joint_map overrides,
and legs drawn with flipped axes or a slanted thigh become analytic legs whose FK is MuJoCo's."""

import mujoco
import numpy as np
import pytest
from robot_files import quadruped_urdf, write

from legsim.core.config.robot_file import RobotFileConfig
from legsim.core.layout import JOINT_KINDS, JOINT_NAMES, LEG_FRONT, LEG_SIDE, LEGS
from legsim.physics.model.import_file import build_imported_spec
from legsim.physics.terrain.surfaces import PlaneTerrain
from legsim.robots.imported.leg_mapping import leg_of
from legsim.robots.imported.trunk_frame import trunk_rotation
from legsim.sim.robots.registry import import_robot
from legsim.task.quadruped.kinematics import leg_fk

FILE_ORDER = ("RL", "FR", "RR", "FL")  # legs written in this order
KIND_OF = dict(zip(("hip", "thigh", "calf"), JOINT_KINDS))  # the generator's names for abad, hip, knee


def scrambled(template: str, first: int, seed: int) -> tuple[str, dict[str, str]]:
    """A URDF whose 12 joints are named ``template`` with numbers first..first+11 in a random
    order, legs written in FILE_ORDER and links named link<n>_<part>: nothing names a leg.
    Returns the text and the expected mapping (our joint -> the file's)."""
    numbers = np.random.default_rng(seed).permutation(12) + first
    text = quadruped_urdf(legs=FILE_ORDER, joint_name=template, numbering=list(numbers), link_name="link{n}_{part}")
    expected = {f"{leg}_{kind}": template.format(n=numbers[3 * i + k])
                for i, leg in enumerate(FILE_ORDER) for k, kind in enumerate(JOINT_KINDS)}
    return text, expected


@pytest.mark.parametrize("template, first, seed", [("j{n}", 0, 1), ("{n}", 1, 2), ("joint_{n}", 1, 3)])
def test_joints_named_by_numbers_map_by_position(tmp_path, template, first, seed):
    """Each leg's chain is found from the trunk out (abad, hip, knee by order) and its leg from
    where its first joint sits: front of the hips' middle along x, left along y."""
    text, expected = scrambled(template, first, seed)
    assert all(leg_of(name) is None for name in expected.values())
    robot = import_robot(str(write(tmp_path, "numbers.urdf", text)), RobotFileConfig())
    assert robot.desc.mapping == expected and robot.desc.warnings == []
    geo = robot.desc.legs
    assert geo.analytic
    np.testing.assert_array_equal(np.sign(geo.hip_pos_b[:, 0]), LEG_FRONT)
    np.testing.assert_array_equal(geo.side, LEG_SIDE)


def test_names_that_contradict_positions_warn_and_position_wins(tmp_path):
    """FL's joints named FR_* and FR's named FL_*: mapped by position, one warning per leg."""
    swapped = {"FL": "FR", "FR": "FL", "RL": "RL", "RR": "RR"}
    text = quadruped_urdf()
    for leg in ("FL", "FR"):
        for kind in KIND_OF:
            text = text.replace(f'name="{leg}_{kind}_joint"', f'name="tmp_{swapped[leg]}_{kind}_joint"')
    text = text.replace('name="tmp_', 'name="')
    robot = import_robot(str(write(tmp_path, "swapped.urdf", text)), RobotFileConfig())
    assert robot.desc.mapping["FL_abad"] == "FR_hip_joint" and robot.desc.mapping["FR_knee"] == "FL_calf_joint"
    assert len(robot.desc.warnings) == 2
    assert "the names say leg FR, their position on the trunk says FL" in robot.desc.warnings[0]


def test_joint_map_moves_a_leg_and_the_left_over_chain_takes_its_place(tmp_path):
    """joint_map gives FL the FR chain: FR gets the chain left over (FL's), joint by joint."""
    path = write(tmp_path, "gen.urdf", quadruped_urdf())
    fr_chain = {"FL_abad": "FR_hip_joint", "FL_hip": "FR_thigh_joint", "FL_knee": "FR_calf_joint"}
    robot = import_robot(str(path), RobotFileConfig(joint_map=fr_chain))
    assert {k: robot.desc.mapping[k] for k in fr_chain} == fr_chain
    assert [robot.desc.mapping[f"FR_{kind}"] for kind in JOINT_KINDS] == ["FL_hip_joint", "FL_thigh_joint",
                                                                          "FL_calf_joint"]
    assert robot.desc.legs.side[0] == -1  # "FL" now stands where FR's chain leaves the trunk


def test_y_up_trunk_turns_into_x_forward_z_up():
    """Hips spread along file z (long) and x, in a plane normal to y, the feet below them in -y:
    legsim's x = file +z, z = file +y, y = z × x = file +x (a rotation: det +1)."""
    hips_f = np.array([[0.08, 0.0, 0.24], [-0.08, 0.0, 0.24], [0.08, 0.0, -0.19], [-0.08, 0.0, -0.19]])
    feet_f = hips_f + [0.0, -0.45, 0.0]
    rot = trunk_rotation(hips_f, feet_f)
    np.testing.assert_array_equal(rot, [[0, 0, 1], [1, 0, 0], [0, 1, 0]])
    assert np.linalg.det(rot) == pytest.approx(1.0)
    hips_b, feet_b = hips_f @ rot.T, feet_f @ rot.T
    np.testing.assert_array_equal(trunk_rotation(hips_b, feet_b), np.eye(3))  # a REP 103 file stays
    upside_down = trunk_rotation(hips_b, 2 * hips_b - feet_b)  # legs drawn pointing up: z flips
    np.testing.assert_array_equal(upside_down, np.diag([1.0, -1.0, -1.0]))


@pytest.mark.parametrize("hip_axis, knee_xyz, foot_xyz, knee_limits", [
    ("0 -1 0", "0 0 -0.18", "0 0 -0.18", "-2.6 -0.6"),  # mini cheetah: hip axes along -y
    ("0 1 0", "0.04 0 -0.1755", "0 0 -0.18", "-2.6 -0.6"),  # the thigh slanted forwards at q = 0
    ("0 -1 0", "-0.18 0 0", "0.18 0 0", "0 3.14159"),  # spirit40: drawn folded flat, knee range [0, π]
])
def test_flipped_axes_and_slanted_legs_become_analytic_legs(tmp_path, hip_axis, knee_xyz, foot_xyz, knee_limits):
    """legsim's convention (q = 0 straight down, +y hip and knee axes) via the axis sign and
    MuJoCo's joint ref: the analytic FK leg_fk then equals MuJoCo's foot site at 50 random
    postures (to 1e-9 m), and the thigh is |knee − hip| = 0.18 m however it was drawn."""
    text = quadruped_urdf(hip_axis=hip_axis, knee_xyz=knee_xyz, foot_xyz=foot_xyz, knee_limits=knee_limits)
    robot = import_robot(str(write(tmp_path, "drawn.urdf", text)), RobotFileConfig())
    geo = robot.desc.legs
    assert geo.analytic, robot.structure
    assert geo.thigh_length == pytest.approx(np.linalg.norm(np.array(knee_xyz.split(), float)), abs=1e-9)
    assert geo.shank_length == pytest.approx(0.18, abs=1e-9)
    assert np.all(geo.q_upper[:, 2] <= 1e-9)  # the knees bend backwards in legsim's convention
    model = build_imported_spec(robot.file, robot.plan, 0.001, PlaneTerrain(), 0.0).compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    qpos_of = [model.jnt_qposadr[model.joint(name).id] for name in JOINT_NAMES]
    sites = [model.site(f"{leg}_foot").id for leg in LEGS]
    for _ in range(50):
        q = rng.uniform(np.maximum(geo.q_lower, -1.0), np.minimum(geo.q_upper, 1.0))
        data.qpos[:] = 0.0
        data.qpos[3] = 1.0
        data.qpos[qpos_of] = q.reshape(-1)
        mujoco.mj_kinematics(model, data)
        trunk_pos = data.xpos[model.body("trunk").id]
        np.testing.assert_allclose(data.site_xpos[sites] - trunk_pos, leg_fk(q, geo) + geo.hip_pos_b, atol=1e-9)


def test_check_model_names_how_the_file_was_read(tmp_path, capsys):
    """The sign and zero legsim gives a flipped, slanted joint are printed (check-model)."""
    from test_robot_import import legsim

    path = write(tmp_path, "drawn.urdf", quadruped_urdf(hip_axis="0 -1 0"))
    code, out, _ = legsim(capsys, "check-model", path)
    assert code == 0
    assert "import note     FL_hip (hip): legsim's angle = −(file angle)\n" in out


def test_leg_with_a_fourth_joint_needs_joint_map_and_then_imports(tmp_path, capsys):
    """A revolute joint below each knee (a toe joint): four joints per chain is not a leg legsim
    can place by itself (one line); robot_file.joint_map naming the first three of each chain
    imports it, the toe joint left passive."""
    from test_robot_import import legsim

    text = quadruped_urdf().replace('_foot_fixed" type="fixed">', '_foot_fixed" type="revolute"><axis xyz="0 1 0"/>'
                                    '<limit effort="1" lower="-0.5" upper="0.5" velocity="1"/>')
    path = write(tmp_path, "toes.urdf", text)
    code, _, err = legsim(capsys, "check-model", path)
    assert code == 2 and "leg FL has 4 revolute joints" in err
    names = {f"{leg}_{kind}": f"{leg}_{theirs}_joint" for leg in LEGS for kind, theirs in
             zip(JOINT_KINDS, KIND_OF)}
    robot = import_robot(str(path), RobotFileConfig(joint_map=names))
    assert robot.desc.mapping == names and robot.desc.feet["FL"] == "FL_calf"
