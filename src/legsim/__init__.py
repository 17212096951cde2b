"""legsim: a legged-robot control sandbox on MuJoCo.

Layers (imports point one way): app -> sim -> {task, control, physics} -> {robots, core}.
Only ``legsim.physics`` imports mujoco.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("legsim")
except PackageNotFoundError:  # running from a source tree that was not installed
    __version__ = "0.0.0+unknown"
