"""Compiled MuJoCo models kept for the life of a process (a campaign worker), one per model key.

A run changes fields of its MjModel while it steps (joint friction owns ``dof_damping``, backlash
``dof_armature``), so each run gets its own copy of the pristine compiled model: copying takes
~0.4 ms where compiling the quadruped takes ~2.5 ms, and the copy starts from the same bytes."""

import copy
from typing import Callable, Hashable

import mujoco


class ModelCache:
    """Pristine compiled models by key; ``hits`` and ``builds`` count how each request was served."""

    def __init__(self):
        self._models: dict[Hashable, mujoco.MjModel] = {}
        self.hits = self.builds = 0

    def get(self, key: Hashable, build: Callable[[], mujoco.MjModel]) -> mujoco.MjModel:
        """A private copy of the model for ``key``, compiled by ``build()`` the first time."""
        model = self._models.get(key)
        if model is None:
            model = self._models[key] = build()
            self.builds += 1
        else:
            self.hits += 1
        return copy.copy(model)
