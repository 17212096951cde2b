"""The run configuration (core/config/), its TOML I/O (core/config/io.py) and the per-joint-kind
expansion of gains (core/layout.py)."""

import tomllib

import numpy as np
import pytest
from pydantic import BaseModel

from legsim.app.scenarios import build_robot_config, load_config
from legsim.core.config import Config
from legsim.core.config.io import apply_override, build_config, parse_override, to_toml
from legsim.core.errors import LegsimInputError
from legsim.core.layout import BIPED, JOINT_KINDS, JOINT_NAMES, QUADRUPED

OVERRIDES = {
    "description": 'trot on a slope, "fast" µ·° \\ check',
    "sim": {"physics_dt": 0.0005, "control_dt": 0.002, "planner_dt": 0.02, "log_dt": 0.0025, "seed": 42,
            "duration_s": 3},  # an int for a float field
    "robot": {"body_size": [0.5, 0.25, 0.12], "knee_range_rad": [-2.5, -0.3], "thigh_length": 0.25},
    "contact": {"mu_static": 1.0, "mu_dynamic": 0.5, "stiffness": 100000},
    "terrain": {"slope_deg": -12.345678901234},  # more digits than %g keeps
    "control": {"feedforward": "none", "pid": {"kp": [10, 20.5, 30], "ki": 2.0, "anti_windup": "back_calculation"}},
    "gait": {"body_height": 0.3, "duty_factor": 0.6},
}


def leaf_fields(model: type[BaseModel], path=()):
    """(table path, field name, FieldInfo) of every non-section field, recursively."""
    for name, info in model.model_fields.items():
        annotation = info.annotation
        if isinstance(annotation, type) and issubclass(annotation, BaseModel):
            yield from leaf_fields(annotation, path + (name,))
        else:
            yield path, name, info


def toml_lines_by_key(text: str) -> dict:
    """{(table path, key): comment} from to_toml's output, tracking the [a.b] headers; an unset
    optional key is printed commented out, '# key = (unset)  # comment'."""
    table, out = (), {}
    for line in text.splitlines():
        if line.startswith("["):
            table = tuple(line.strip("[]").split("."))
        elif " = " in line:
            key, _, rest = line.removeprefix("# ").partition(" = ")
            out[(table, key)] = rest.rpartition("  # ")[2]
    return out


# -- defaults, round trip, printing ------------------------------------------------------------
def test_defaults_validate():
    cfg = build_config({})
    assert cfg == Config()
    assert cfg.sim.physics_dt == 0.001 and cfg.contact.stiffness == 1.2e5 and cfg.control.pid.kp == (80.0, 80.0, 60.0)


@pytest.mark.parametrize("raw", [{}, OVERRIDES], ids=["defaults", "overrides"])
def test_to_toml_round_trips(raw):
    """to_toml(cfg) is valid TOML (tomllib) and re-validates to an equal Config; the overrides
    really are in it (int 3 -> 3.0, list -> tuple)."""
    cfg = build_config(raw)
    back = build_config(tomllib.loads(to_toml(cfg)))
    assert back == cfg
    if raw:
        assert back.sim.duration_s == 3.0 and back.control.pid.kp == (10.0, 20.5, 30.0)
        assert back.description == OVERRIDES["description"]
        assert back != Config()


def test_to_toml_round_trips_non_bmp_description():
    """A description with a character outside the Basic Multilingual Plane (U+1F916), and DEL,
    which TOML basic strings must escape."""
    cfg = build_config({"description": "robot \U0001F916 \x7f tab\t"})
    assert build_config(tomllib.loads(to_toml(cfg))) == cfg


def test_to_toml_prints_every_field_with_its_unit():
    """Every leaf field of every section appears once, in its [section] table, with the comment
    '[unit] description' when it has a unit and just 'description' when its unit is '-'."""
    printed = toml_lines_by_key(to_toml(Config()))
    expected_keys = set()
    for path, name, info in leaf_fields(Config):
        expected_keys.add((path, name))
        assert (path, name) in printed, f"{'.'.join(path + (name,))} missing from to_toml"
        unit = info.json_schema_extra["unit"]
        comment = printed[(path, name)]
        if unit == "-":
            assert comment == info.description
        else:
            assert comment == f"[{unit}] {info.description}"
    assert set(printed) == expected_keys
    assert len(expected_keys) > 60  # the walk found the nested sections (control.pid included)
    assert printed[(("control", "pid"), "kd")].startswith("[N*m*s/rad] ")


# -- overrides -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "text, value",
    [
        ("1", 1),
        ("-2.5", -2.5),
        ("1e-3", 0.001),
        ("[1.0, 2, 3]", [1.0, 2, 3]),
        ("true", True),
        ("false", False),
        ('"quoted words"', "quoted words"),
        ("'literal'", "literal"),
        ("back_calculation", "back_calculation"),  # bare word: kept as a string
        ("plane", "plane"),
    ],
)
def test_parse_override_reads_toml_values(text, value):
    key, got = parse_override(f" control.pid.kp = {text} ")
    assert key == "control.pid.kp"
    assert got == value and type(got) is type(value)


@pytest.mark.parametrize("bad", ["noequals", "=1", "a..b=1", ".a=1", "a.=1"])
def test_parse_override_rejects_malformed_assignments(bad):
    with pytest.raises(LegsimInputError, match="expected dotted.key=value"):
        parse_override(bad)


def test_apply_override_builds_nested_tables():
    raw = {"sim": {"seed": 1}}
    apply_override(raw, "control.pid.kp", [1.0, 2.0, 3.0])
    apply_override(raw, "control.pid.ki", 0.5)
    apply_override(raw, "sim.physics_dt", 0.0005)
    apply_override(raw, "description", "x")
    assert raw == {
        "sim": {"seed": 1, "physics_dt": 0.0005},
        "control": {"pid": {"kp": [1.0, 2.0, 3.0], "ki": 0.5}},
        "description": "x",
    }
    assert build_config({**raw, "sim": {**raw["sim"], "control_dt": 0.001}}).control.pid.ki == 0.5


@pytest.mark.parametrize("raw, key, named", [
    ({"sim": {"seed": 1}}, "sim.seed.x", "sim.seed"),
    ({"sim": {"seed": 1}}, "sim.seed.x.y", "sim.seed"),
    ({"sim": 5}, "sim.physics_dt", "sim"),
])
def test_apply_override_refuses_to_descend_into_a_value(raw, key, named):
    before = repr(raw)
    with pytest.raises(LegsimInputError, match=f"{named} is a value, not a table"):
        apply_override(raw, key, 2)
    assert repr(raw) == before  # nothing overwritten


# -- cross-field validation ------------------------------------------------------------------
def error_of(raw: dict) -> str:
    with pytest.raises(LegsimInputError) as info:
        build_config(raw)
    message = str(info.value)
    assert "\n" not in message and message.startswith("config error: ")
    return message


@pytest.mark.parametrize("sim, names", [
    ({"control_dt": 0.0015}, ("sim.control_dt", "sim.physics_dt")),  # ratio 1.5
    ({"control_dt": 0.0005}, ("sim.control_dt", "sim.physics_dt")),  # ratio 0.5 (faster than physics)
    ({"control_dt": 0.002, "planner_dt": 0.015}, ("sim.planner_dt", "sim.control_dt")),  # 7.5
    ({"log_dt": 0.0025}, ("sim.log_dt", "sim.physics_dt")),  # 2.5
])
def test_rates_must_divide_and_the_message_names_both_keys(sim, names):
    message = error_of({"sim": sim})
    assert all(name in message for name in names), message
    assert "whole multiple" in message


def test_rates_that_divide_are_accepted():
    """control 0.0003/0.0001 = 2.9999999999999996 in floating point still counts as 3 (the check
    has a relative tolerance); log_dt only needs to divide by physics_dt (0.0025/0.0005 = 5), not
    by control_dt (0.0025/0.003 is not whole)."""
    cfg = build_config({"sim": {"physics_dt": 0.0005, "control_dt": 0.003, "planner_dt": 0.03, "log_dt": 0.0025}})
    assert cfg.sim.log_dt == 0.0025
    assert 0.0003 / 0.0001 != 3.0
    cfg = build_config({"sim": {"physics_dt": 0.0001, "control_dt": 0.0003, "planner_dt": 0.003, "log_dt": 0.0003}})
    assert cfg.sim.control_dt == 0.0003


def test_dynamic_friction_above_static_is_rejected():
    message = error_of({"contact": {"mu_static": 0.9, "mu_dynamic": 1.0}})
    assert "contact.mu_dynamic" in message and "contact.mu_static" in message
    assert build_config({"contact": {"mu_static": 0.9, "mu_dynamic": 0.9}}).contact.mu_dynamic == 0.9


@pytest.mark.parametrize("upper", [0.1, 0.0])
def test_knee_range_must_stay_negative(upper):
    assert "robot.knee_range_rad" in error_of({"robot": {"knee_range_rad": [-2.7, upper]}})


def test_knee_range_negative_is_accepted():
    assert build_config({"robot": {"knee_range_rad": [-2.7, -0.05]}}).robot.knee_range_rad == (-2.7, -0.05)


def test_body_height_must_be_below_leg_reach():
    """reach = thigh + shank + foot radius = 0.2 + 0.2 + 0.02 = 0.42 m by default:
    0.43 is rejected, 0.41 accepted; with thigh_length = 0.3 the reach is 0.52 so 0.45 is fine."""
    message = error_of({"gait": {"body_height": 0.43}})
    assert "gait.body_height" in message and "0.42" in message
    assert build_config({"gait": {"body_height": 0.41}}).gait.body_height == 0.41
    assert build_config({"gait": {"body_height": 0.45}, "robot": {"thigh_length": 0.3}}).gait.body_height == 0.45
    assert "0.38" in error_of({"gait": {"body_height": 0.4}, "robot": {"shank_length": 0.16}})


# -- error messages: one line naming the dotted key -------------------------------------------
@pytest.mark.parametrize("raw, key, says", [
    ({"sim": {"physics_dt": 0}}, "sim.physics_dt", "must be >= 1e-05 [s]"),
    ({"sim": {"seed": 1.5}}, "sim.seed", "whole number"),
    ({"sim": {"seed": -1}}, "sim.seed", ">= 0"),
    ({"contact": {"stiffness": "high"}}, "contact.stiffness", "expected a number [N/m]"),
    ({"contact": {"stiffness": True}}, "contact.stiffness", "expected a number"),
    ({"contact": {"mu_statc": 1.0}}, "contact.mu_statc", "did you mean contact.mu_static?"),
    ({"zzz": 1}, "zzz", "allowed: description, sim"),
    ({"terrain": {"kind": "hill"}}, "terrain.kind", "allowed values"),
    ({"robot": {"body_size": [0.4, 0.2]}}, "robot.body_size", "list of numbers [m]"),
    ({"robot": {"body_size": [0.4, 0.2, -0.1]}}, "robot.body_size", ">= 0.001 m"),
    ({"robot": {"hip_range_rad": [1.0, -1.0]}}, "robot.hip_range_rad", "low < high"),
    ({"control": {"pid": {"kp": -1.0}}}, "control.pid.kp", ">= 0"),
    ({"control": {"pid": {"kq": 1.0}}}, "control.pid.kq", "did you mean control.pid.kp?"),
    ({"control": {"pid": {"anti_windup": "off"}}}, "control.pid.anti_windup", "'none', 'clamping' or 'back_calculation'"),
    ({"gait": {"duty_factor": 0.99}}, "gait.duty_factor", "must be < 0.95"),
    ({"sim": 5}, "sim", "expected a table"),
    ({"description": 3}, "description", "quoted string"),
    ({"sim": {"duration_s": 0.0015}}, "sim.duration_s", "sim.physics_dt"),
    ({"control": {"joint": "lqr"}}, "control.joint", "'pid', 'smc', 'task_smc', 'adrc', 'fopid' or 'hybrid'"),
    ({"control": {"joint": "hybrid", "hybrid": {"walking": "pid"}}}, "control.hybrid.walking", "different"),
    ({"control": {"smc": {"k2_min": 60.0}}}, "control.smc.k2_min", "must not exceed k2_max = 50"),
    ({"control": {"smc": {"lam": [40, -1, 70]}}}, "control.smc.lam", ">= 0"),
    ({"control": {"adrc": {"bandwidth_hz": 0}}}, "control.adrc.bandwidth_hz", "> 0"),
    ({"control": {"fopid": {"mu": 1.5}}}, "control.fopid.mu", "< 1.5"),
    ({"control": {"fopid": {"oustaloup_band_rad_s": [10, 1]}}}, "control.fopid.oustaloup_band_rad_s", "low < high"),
    ({"control": {"fopid": {"method": "oustaloup", "oustaloup_band_rad_s": [0.01, 5000]}}},
     "control.fopid.oustaloup_band_rad_s", "pi/sim.control_dt = 3141.59"),
    ({"control": {"pid": {"derivative_filter_hz": 500}}}, "control.pid.derivative_filter_hz", "Nyquist frequency 500"),
    ({"control": {"pid": {"schedule": {"kp_scale": [[1.0, 1.0]]}}}}, "control.pid.schedule.kp_scale",
     "3 rows (pitch_deg) of 2 values"),
    ({"control": {"pid": {"schedule": {"pitch_deg": [5, 0, 10]}}}}, "control.pid.schedule.pitch_deg", "increasing"),
])
def test_error_messages_are_one_line_and_name_the_key(raw, key, says):
    message = error_of(raw)
    assert key in message, message
    assert says in message, message


# -- per-joint-kind expansion ----------------------------------------------------------------
def test_per_joint_kind_expands_scalar_and_triple_leg_major():
    """A scalar fills all 12 joints; (abad, hip, knee) values repeat for FL, FR, RL, RR, so joint
    j = 3·leg + kind gets values[kind], matching JOINT_NAMES[j] = '<leg>_<kind>'."""
    per_joint_kind = QUADRUPED.per_kind
    scalar = per_joint_kind(80.0)
    assert scalar.shape == (12,) and scalar.dtype == np.float64
    np.testing.assert_array_equal(scalar, np.full(12, 80.0))
    values = (1.0, 2.0, 3.0)
    triple = per_joint_kind(values)
    assert triple.shape == (12,)
    for name, got in zip(JOINT_NAMES, triple, strict=True):
        assert got == values[JOINT_KINDS.index(name.split("_")[1])], name
    np.testing.assert_array_equal(triple, [1, 2, 3] * 4)
    assert JOINT_NAMES[:4] == ("FL_abad", "FL_hip", "FL_knee", "FR_abad")


def test_per_kind_values_follow_the_robots_own_joint_kinds():
    """The biped's six kinds map by name (L_hip_yaw gets values[0] ... R_ankle_roll values[5]); a
    list of another length is refused for the robot it is given to, naming the key and the kinds
    (the quadruped's [abad, hip, knee] spread onto the biped gave L_knee the abad's gain)."""
    six = BIPED.per_kind([1, 2, 3, 4, 5, 6])
    for name, got in zip(BIPED.joint_names, six, strict=True):
        assert got == 1 + BIPED.joint_kinds.index(name.split("_", 1)[1]), name
    with pytest.raises(ValueError, match="biped has 6 joint kinds"):
        BIPED.per_kind([1, 2, 3], "control.pid.kp")
    message = robot_error_of({"robot": {"source": "builtin:biped"}, "control": {"pid": {"kp": [1.0, 2.0, 3.0]}}})
    assert "control.pid.kp = [1.0, 2.0, 3.0]" in message and "hip_yaw, hip_roll, hip_pitch, knee" in message, message
    message = error_of({"control": {"fopid": {"kd": [1.0, 2.0, 3.0, 4.0, 5.0, 6.0]}}})
    assert "control.fopid.kd" in message and "the quadruped has 3 joint kinds (abad, hip, knee)" in message, message
    ok = load_config("biped", ["control.pid.kp=[1,2,3,4,5,6]"], None, 1.0)[1]
    assert ok.control.pid.kp == (1, 2, 3, 4, 5, 6)


@pytest.mark.parametrize("raw, says", [
    ({"robot": {"source": "builtin:biped"}, "faults": [{"at_s": 1.0, "kind": "leg_failure", "leg": "FL"}]},
     "faults[0].leg = 'FL': the biped has the legs L, R"),
    ({"faults": [{"at_s": 1.0, "kind": "encoder_dropout", "joint": "L_knee"}]}, "faults[0].joint = 'L_knee'"),
    ({"robot": {"source": "builtin:biped"}, "control": {"joint": "task_smc"}}, "task_smc acts on the quadruped's"),
])
def test_targets_and_controllers_the_robot_does_not_have_are_refused(raw, says):
    assert says in robot_error_of(raw)


def robot_error_of(raw: dict) -> str:
    """The config error of ``raw`` laid over its robot's defaults, as a scenario is."""
    with pytest.raises(LegsimInputError) as info:
        build_robot_config(raw)
    return str(info.value)


@pytest.mark.parametrize("raw", [
    {"control": {"backlash_compensation": True}},  # no backlash
    {"control": {"backlash_compensation": True}, "actuator": {"backlash": {"enabled": True}}},  # link-side
])
def test_backlash_compensation_needs_backlash_and_motor_side_encoders(raw):
    assert "control.backlash_compensation" in error_of(raw)
    ok = {"control": {"backlash_compensation": True}, "actuator": {"backlash": {"enabled": True}},
          "sensors": {"encoder": {"side": "motor"}}}
    assert Config.model_validate(ok).control.backlash_compensation
