"""``legsim run --viewer`` without a display: one line naming the option and what to use instead,
exit 2, nothing written (with a display it opens mujoco.viewer, which needs a desktop to test)."""

import os
import subprocess
import sys


def test_viewer_without_display(tmp_path):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    done = subprocess.run([sys.executable, "-m", "legsim", "run", "--viewer", "--duration", "0.1"], cwd=tmp_path,
                          env=env, capture_output=True, text=True, timeout=120)  # fmt: skip
    assert done.returncode == 2
    assert done.stderr.count("\n") == 1 and "--viewer: no display" in done.stderr and "legsim replay" in done.stderr
    assert list(tmp_path.iterdir()) == []
