"""``legsim video`` (acceptance 3 of issue 5): an MP4 with one frame at t = 0 and one every 1/fps,
of the requested size, foot-force arrows visible; skipped, with the reason, only where MuJoCo has
no offscreen OpenGL (neither EGL nor OSMesa), and failed instead where LEGSIM_REQUIRE_RENDERING is
set (.ci/run, which installs Mesa EGL)."""

import os
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from cli_runner import legsim_process

from legsim.app.views.video import RenderingUnavailable, frame_count, render_video

DURATION_S, FPS, WIDTH, HEIGHT = 0.5, 20, 320, 240


@pytest.fixture(scope="module", params=["stand", "biped"])
def short_run(request, tmp_path_factory) -> Path:
    """A standing quadruped's run, and the biped's (in its double support before the first step)."""
    out = tmp_path_factory.mktemp("video")
    done = legsim_process("run", request.param, "--duration", str(DURATION_S), "--out", str(out), cwd=out)
    assert done.returncode == 0, done.stderr
    return Path(done.stdout.strip().splitlines()[-1])


def test_frame_count():
    """⌊T·fps⌋ + 1 frames: t = 0, 1/fps, …, T."""
    assert frame_count(0.5, 20) == 11 and frame_count(10.0, 30) == 301 and frame_count(0.49, 20) == 10


def test_video_frames_size_and_arrows(short_run):
    target = short_run / "video.mp4"
    try:
        render_video(short_run, target, FPS, WIDTH, HEIGHT)
    except RenderingUnavailable as err:
        if os.environ.get("LEGSIM_REQUIRE_RENDERING"):  # .ci/run installs Mesa EGL: rendering must work
            pytest.fail(f"offscreen rendering unavailable where it is required: {err}")
        pytest.skip(str(err))
    frames_counted, _ = imageio_ffmpeg.count_frames_and_secs(str(target))
    assert frames_counted == frame_count(DURATION_S, FPS) == 11
    reader = imageio_ffmpeg.read_frames(str(target))
    meta = next(reader)
    assert tuple(meta["size"]) == (WIDTH, HEIGHT)
    frames = [np.frombuffer(f, np.uint8).reshape(HEIGHT, WIDTH, 3).astype(int) for f in reader]
    red = (frames[-1][..., 0] > 150) & (frames[-1][..., 1] < 80) & (frames[-1][..., 2] < 80)
    assert red.sum() > 100  # the standing feet's force arrows (red) are drawn
    assert not list(short_run.glob(".video*"))  # no temporary file left behind


def test_video_command_bad_input(short_run, tmp_path):
    done = legsim_process("video", str(short_run), "--fps", "0", cwd=tmp_path)
    assert done.returncode == 2 and "--fps" in done.stderr and done.stderr.count("\n") == 1
    done = legsim_process("video", str(tmp_path), cwd=tmp_path)
    assert done.returncode == 2 and "not a run folder" in done.stderr
