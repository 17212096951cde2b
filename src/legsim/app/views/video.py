"""``legsim video RUN``: an MP4 of a run rendered offscreen by MuJoCo (physics/render/offscreen.py), encoded
by the ffmpeg that imageio-ffmpeg ships.

MuJoCo picks its GL backend (MUJOCO_GL) when first imported, so each backend is tried in a child
process of its own: EGL first, then OSMesa. A child that cannot make a GL context exits with
NO_GL_EXIT and its reason on stderr; when no backend works the caller gets one line with both
reasons. Frames are at t = k / fps, k = 0 … ⌊duration·fps⌋, each showing the last logged row at or
before t."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np

BACKENDS = ("egl", "osmesa")
NO_GL_EXIT = 3
ARROW_PER_WEIGHT_M = 0.6  # [m] arrow size of a foot force equal to the robot's weight (length ∝ force)


class RenderingUnavailable(RuntimeError):
    """No offscreen GL backend works on this machine."""


def frame_count(duration_s: float, fps: float) -> int:
    """Frames of a video of ``duration_s`` [s] at ``fps``: one at t = 0 and one every 1/fps."""
    return int(np.floor(duration_s * fps + 1e-9)) + 1


def render_video(run: Path, out: Path, fps: float, width: int, height: int) -> Path:
    """Render ``run`` to ``out`` (written under a temporary name, renamed when complete); returns
    ``out``. Raises RenderingUnavailable with each backend's reason, RuntimeError if a child failed
    otherwise."""
    reasons = []
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    try:
        for backend in BACKENDS:
            env = os.environ | {"MUJOCO_GL": backend, "PYOPENGL_PLATFORM": backend}
            args = [sys.executable, "-m", "legsim.app.views.video", str(run), str(tmp), str(fps), str(width), str(height)]
            done = subprocess.run(args, env=env, capture_output=True, text=True)
            if done.returncode == 0:
                return tmp.replace(out)
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            if done.returncode != NO_GL_EXIT:
                raise RuntimeError(f"rendering with MUJOCO_GL={backend} failed: {last}")
            reasons.append(f"MUJOCO_GL={backend}: {last}")
    finally:
        tmp.unlink(missing_ok=True)
    raise RenderingUnavailable(
        "no offscreen OpenGL for MuJoCo (" + "; ".join(reasons) + "); install EGL (Debian: libegl1 libegl-mesa0) "
        "or OSMesa (libosmesa6)"
    )


def _child(run: Path, out: Path, fps: float, width: int, height: int) -> None:
    """In the child process: render every frame and pipe it to ffmpeg."""
    import imageio_ffmpeg

    from legsim.app.output.geometry import qpos_rows, robot_model
    from legsim.app.output.run_folder import run_config
    from legsim.app.output.views import read_run
    from legsim.core.constants import GRAVITY
    from legsim.core.layout import layout_of
    from legsim.physics.render.offscreen import render_frames

    cfg = run_config(run)
    layout = layout_of(cfg.robot.source)
    columns, _ = read_run(run)
    keep, qpos = qpos_rows(columns, layout.joint_names)
    t = np.asarray(columns["time_s"])[keep]
    times = t[0] + np.arange(frame_count(t[-1] - t[0], fps)) / fps
    rows = np.clip(np.searchsorted(t, times + 1e-9, side="right") - 1, 0, len(t) - 1)
    feet, forces = (np.stack([[columns[f"{leg}_foot_{kind}_w_{a}_{unit}"] for a in "xyz"] for leg in layout.legs])
                    .transpose(2, 0, 1)[keep] for kind, unit in (("pos", "m"), ("force", "N")))  # (rows, feet, 3)
    robot, _, model = robot_model(cfg)
    m_per_N = ARROW_PER_WEIGHT_M / (robot.total_mass * GRAVITY)
    try:
        frames = render_frames(model, layout.joint_names, qpos[rows], feet[rows], np.nan_to_num(forces[rows]), m_per_N,
                               width, height)
        first = next(frames)
    except Exception as err:  # no GL context: the parent tries the next backend
        print(f"{type(err).__name__}: {' '.join(str(err).split())}", file=sys.stderr)
        sys.exit(NO_GL_EXIT)
    writer = imageio_ffmpeg.write_frames(str(out), (width, height), fps=fps, codec="libx264", pix_fmt_out="yuv420p",
                                         macro_block_size=1, ffmpeg_log_level="error")  # fmt: skip
    writer.send(None)
    writer.send(first)
    for frame in frames:
        writer.send(frame)
    writer.close()


if __name__ == "__main__":
    _child(Path(sys.argv[1]), Path(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), int(sys.argv[5]))
