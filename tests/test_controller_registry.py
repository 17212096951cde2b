"""One list of joint controllers (core/config/control.py CONTROLLERS): what the config accepts
for control.joint and control.hybrid, what `legsim compare` and `legsim analyze joint` offer, and
the builders of sim/controllers.py all follow it; a builder without a name or a name without a
builder stops the import of sim/controllers.py."""

import inspect
import subprocess
import sys
import textwrap

import pytest

from legsim.app.cli.run import compare_command
from legsim.app.scenarios import load_config
from legsim.app.studies.compare import parse_controllers
from legsim.core.config.control import CONTROLLERS, HYBRID_PARTS, check_builders, controllers_for
from legsim.core.errors import LegsimInputError
from legsim.core.layout import BIPED, QUADRUPED
from legsim.sim.controllers import BUILDERS

ALLOWED = ", ".join(repr(name) for name in CONTROLLERS)  # 'pid', 'smc', ... as the config error lists them


@pytest.mark.parametrize("name", list(CONTROLLERS))
def test_every_registered_controller_is_a_control_joint(name):
    assert load_config("default", [f"control.joint={name}"], None, None)[1].control.joint == name


def test_a_name_outside_the_registry_is_refused_with_the_registry_as_the_allowed_values():
    with pytest.raises(LegsimInputError, match="control.joint") as err:
        load_config("default", ["control.joint=lqr"], None, None)
    listed = ALLOWED.rsplit(", ", 1)[0] + " or " + ALLOWED.rsplit(", ", 1)[1]  # pydantic's "'a', 'b' or 'c'"
    assert listed in str(err.value)


def test_hybrid_switches_between_every_other_controller_but_not_itself():
    assert set(HYBRID_PARTS) == set(CONTROLLERS) - {"hybrid"}
    for name in HYBRID_PARTS:
        other = "pid" if name != "pid" else "smc"
        sets = ["control.joint=hybrid", f"control.hybrid.walking={name}", f"control.hybrid.standing={other}"]
        assert load_config("default", sets, None, None)[1].control.hybrid.walking == name
    with pytest.raises(LegsimInputError, match="control.hybrid.walking"):
        load_config("default", ["control.hybrid.walking=hybrid"], None, None)


def test_compare_offers_and_by_default_runs_every_controller_the_robot_takes():
    """Unset, --controllers is every registered controller the robot takes: all of them on the
    quadruped, all but the foot-space task_smc on the biped."""
    assert inspect.signature(compare_command).parameters["controllers"].default is None
    assert controllers_for(QUADRUPED) == list(CONTROLLERS)
    assert controllers_for(BIPED) == [name for name in CONTROLLERS if name != "task_smc"]
    with pytest.raises(LegsimInputError, match="allowed: " + ", ".join(CONTROLLERS) + "$"):
        parse_controllers("lqr")


def test_the_builders_are_the_registry():
    assert list(BUILDERS) == list(CONTROLLERS)


@pytest.mark.parametrize("change, named", [("drop", "no builder for ['fopid']"), ("add", "not in CONTROLLERS: ['lqr']")])
def test_a_builder_table_that_differs_from_the_registry_is_an_error(change, named):
    builders = {name: object() for name in CONTROLLERS if not (change == "drop" and name == "fopid")}
    if change == "add":
        builders["lqr"] = object()
    with pytest.raises(RuntimeError, match=r"BUILDERS does not match") as err:
        check_builders(builders, "BUILDERS")
    assert named in str(err.value)


def test_a_registered_name_without_builder_stops_the_import_of_the_builders():
    """A fresh interpreter where CONTROLLERS gained a name that sim/controllers.py does not build."""
    code = textwrap.dedent("""
        from legsim.core.config import control
        control.CONTROLLERS["lqr"] = "linear-quadratic regulator"
        import legsim.sim.controllers
    """)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode != 0
    assert "RuntimeError" in done.stderr and "no builder for ['lqr']" in done.stderr
