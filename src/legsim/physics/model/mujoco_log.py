"""Route MuJoCo's warning texts into Python logging.

Without a handler MuJoCo prints each warning and appends it to MUJOCO_LOG.TXT in the current
working directory, which would litter users' folders. The handler is process-wide (MuJoCo has one
slot); it is installed only if nobody installed one before. Divergence is detected from the state
itself (see physics/sensing.py), not from these texts.
"""

import logging

import mujoco

LOGGER = logging.getLogger("legsim.mujoco")


def _log_warning(message: str) -> None:
    LOGGER.warning("%s", message)


def route_mujoco_warnings() -> None:
    """Install the logging handler unless another warning handler is already in place."""
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_log_warning)
