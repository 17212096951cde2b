"""Gymnasium environments of legsim: importing this package registers ``legsim/Quadruped-v0``
(envs/quadruped.py), stepped by the one loop (sim/loop.py) through sim/external.py.

    import gymnasium, legsim.envs
    env = gymnasium.make("legsim/Quadruped-v0", scenario="default", action="joint_targets")

Needs the ``gym`` extra (``pip install 'legsim[gym]'``)."""

from legsim.core.optional import require

gymnasium = require("gymnasium", "gymnasium", "gym", "legsim.envs")

ENV_ID = "legsim/Quadruped-v0"

if ENV_ID not in gymnasium.registry:
    gymnasium.register(ENV_ID, entry_point="legsim.envs.quadruped:QuadrupedEnv")
