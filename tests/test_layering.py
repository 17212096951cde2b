"""Acceptance 9: the control and task layers (and core) never import mujoco."""

import subprocess
import sys

import pytest


@pytest.mark.parametrize("package", ["legsim.control", "legsim.task", "legsim.core", "legsim.robots"])
def test_package_does_not_load_mujoco(package):
    code = f"import sys, {package}, pkgutil, importlib\n" \
           f"for m in pkgutil.walk_packages({package}.__path__, '{package}.'): importlib.import_module(m.name)\n" \
           "print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False", f"{package} pulled in mujoco"


def test_the_check_can_fail():
    """The physics layer does import mujoco: the probe above really sees it."""
    code = "import sys, legsim.physics.plant; print('mujoco' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "True"
