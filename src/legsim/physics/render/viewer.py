"""``legsim run --viewer``: MuJoCo's own interactive viewer on the running plant, paced to real
time. It needs a display (app/cli/views.py: has_display)."""

import time

import mujoco
import mujoco.viewer

SYNC_EVERY_S = 1.0 / 60.0  # [s] wall time between viewer refreshes


class ViewerHook:
    """The loop's control-tick hook that shows the plant in mujoco.viewer (opened on the first
    tick), sleeps to keep the run at real time and stops the run when the window is closed."""

    def __init__(self):
        self.handle = None
        self.wall_start = 0.0
        self.last_sync = 0.0

    def __call__(self, loop, t: float) -> None:
        plant = loop.rig.plant
        now = time.perf_counter()
        if self.handle is None:
            self.handle = mujoco.viewer.launch_passive(plant.model, plant.data)
            self.wall_start = now - t
        if now - self.last_sync < SYNC_EVERY_S:
            return
        if not self.handle.is_running():
            loop.stop(t, by="viewer")
            return
        ahead = self.wall_start + t - now
        if ahead > 0:
            time.sleep(ahead)
        self.handle.sync()
        self.last_sync = time.perf_counter()

    def close(self) -> None:
        """Close the window (if it was opened)."""
        if self.handle is not None:
            self.handle.close()
