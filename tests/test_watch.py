"""Watching a run: ``mpcpush push --video`` without a display, ``mpcpush render`` of a finished
run, the walk's video, and the one-line refusals before anything is simulated."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from video_checks import contrast, decode

from mpcpush.cli import main
from mpcpush.jobs.push import PushOptions, push_scene
from mpcpush.jobs.render import render_directory
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.output.recording import Video
from mpcpush.output.video import VIDEO_FPS, default_follow
from mpcpush.sim.render import FrameRenderer

iio = pytest.importorskip("imageio.v3", reason='the video extra: pip install ".[video]"')

DURATION = 1.0  # [s] of the push: the palms reach the box
SIZE = (320, 240)
HEADLESS = {k: v for k, v in os.environ.items()
            if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
"""This process's environment without a display and without a chosen OpenGL backend."""


def cli(*args: str, cwd: Path, env: dict[str, str] = HEADLESS) -> subprocess.CompletedProcess:
    """``python -m mpcpush ARGS`` in a fresh process (by default without a display or MUJOCO_GL)."""
    return subprocess.run([sys.executable, "-m", "mpcpush", *args], capture_output=True, text=True,
                          timeout=300, cwd=cwd, env=env)


@dataclass
class Filmed:
    out: Path
    live: np.ndarray
    after: np.ndarray
    log: dict[str, np.ndarray]


@pytest.fixture(scope="module")
def filmed(gl, tmp_path_factory) -> Filmed:
    """``mpcpush push --duration 1 --video live.mp4 --video-size 320x240 --out p`` in a process
    without a display or MUJOCO_GL, then ``mpcpush render p --video after.mp4``."""
    out = tmp_path_factory.mktemp("watch")
    size = f"{SIZE[0]}x{SIZE[1]}"
    push = cli("push", "--duration", str(DURATION), "--video", "live.mp4", "--video-size", size,
               "--quiet", "--out", "p", cwd=out)
    assert push.returncode == 0, push.stderr
    assert "wrote live.mp4" in push.stdout
    assert main(["render", str(out / "p"), "--video", str(out / "after.mp4"), "--video-size", size]) == 0
    return Filmed(out, decode(out / "live.mp4"), decode(out / "after.mp4"),
                  dict(np.load(out / "p" / "log.npz")))


def test_push_video_has_30_frames_per_second_and_the_size(filmed):
    """The headless push's MP4 has one frame per 1/30 s (31 for 1 s, one per logged qpos row),
    320x240 RGB, at 30 fps."""
    assert len(filmed.live) == round(DURATION * VIDEO_FPS) + 1 == len(filmed.log["qpos_video"])
    assert filmed.live.shape[1:] == (SIZE[1], SIZE[0], 3)
    assert iio.immeta(filmed.out / "live.mp4", plugin="FFMPEG")["fps"] == pytest.approx(VIDEO_FPS)


def test_push_video_shows_robot_and_box(filmed):
    """In the first and last frames the torso, the head and the box differ from the floor-only
    scene at the same qpos by > 25 levels around their projected centres, a floor-only corner
    by < 4 (the codec's noise)."""
    ends = [0, len(filmed.live) - 1]
    scene = push_scene(PushOptions(duration=DURATION))
    shown, corner = contrast(scene.xml, SIZE, filmed.live[ends], filmed.log["qpos_video"][ends])
    assert shown.min() > 25.0, shown
    assert corner.max() < 4.0, corner


def test_render_reproduces_the_live_frames(filmed):
    """``mpcpush render`` of the run directory decodes to the live video's frames, bit for bit."""
    assert filmed.after.shape == filmed.live.shape
    assert np.array_equal(filmed.after, filmed.live)


def test_live_frames_are_the_logged_states(filmed, gl):
    """Each decoded live frame is the frame rendered from the log's qpos row of that instant:
    mean absolute difference < 2 levels of 255 (H.264's loss)."""
    model = push_scene(PushOptions(duration=DURATION)).model
    with FrameRenderer(model, SIZE, default_follow(model)) as renderer:
        errors = [np.abs(frame.astype(int) - renderer.render(q).astype(int)).mean()
                  for frame, q in zip(filmed.live, filmed.log["qpos_video"], strict=True)]
    assert max(errors) < 2.0, max(errors)


@pytest.fixture(scope="module")
def walked(gl, tmp_path_factory):  # 4.8 s walked, 145 frames rendered twice: -m slow
    """A one-step walk with a 160x120 video (Python API), then its video rendered from ``out``."""
    out = tmp_path_factory.mktemp("walk")
    result = walk(None, WalkOptions(steps=1, progress=False, plots=False), out / "run",
                  video=Video(out / "live.mp4", (160, 120)))
    render_directory(out / "run", Video(out / "after.mp4", (160, 120)))
    return result, decode(out / "live.mp4"), decode(out / "after.mp4")


@pytest.mark.slow
def test_walk_video_has_a_frame_per_logged_qpos(walked):
    """The walk's MP4 has one 160x120 frame per qpos row of its log (30 per second) and is
    listed among the walk's files."""
    result, live, _ = walked
    assert len(live) == len(result.video_log["t_video"]) == round(result.log.sim_time * VIDEO_FPS) + 1
    assert live.shape[1:] == (120, 160, 3)
    assert result.files["video"].name == "live.mp4"


@pytest.mark.slow
def test_walk_render_reproduces_the_live_frames(walked):
    """The walk's video rendered from its output directory equals the live one, bit for bit."""
    _, live, after = walked
    assert np.array_equal(after, live)


def refused(capsys: pytest.CaptureFixture, argv: list[str], needle: str) -> str:
    assert main(argv) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("mpcpush: error: ") and needle in err[0], err
    return err[0]


@pytest.mark.parametrize(("args", "needle"), [
    (["--video", "v.avi"], "video='v.avi': must end in .mp4"),
    (["--video-size", "320x240"], "video_size='320x240': given without --video"),
    (["--video", "v.mp4", "--video-size", "641x480"], "video_size='641x480': width and height must be"),
    (["--video", "v.mp4", "--video-size", "1920x1080"], "exceeds the scene's offscreen buffer"),
    (["--video", "file/v.mp4"], "cannot create a directory under"),
])
@pytest.mark.parametrize("job", ["push", "walk"])
def test_bad_video_is_refused_before_simulating(job, args, needle, gl, tmp_path, capsys,
                                                monkeypatch):
    """A bad --video or --video-size: exit 2, one line naming it, no output, no MP4."""
    monkeypatch.chdir(tmp_path)
    (tmp_path / "file").write_text("a file, not a directory")
    steps = ["--steps", "1"] if job == "walk" else ["--duration", "0.5"]
    refused(capsys, [job, *steps, "--quiet", *args, "--out", "out"], needle)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["file"]


def test_missing_imageio_ffmpeg_is_refused(tmp_path, capsys, monkeypatch):
    """Without imageio-ffmpeg, --video names the extra to install; nothing is written."""
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    refused(capsys, ["push", "--duration", "0.5", "--video", str(tmp_path / "v.mp4"),
                     "--out", str(tmp_path / "out")], 'pip install "mpcpush[video]"')
    assert list(tmp_path.iterdir()) == []


def test_no_rendering_backend_is_refused(tmp_path):
    """No display and MUJOCO_GL=glfw: exit 2 and one line naming MUJOCO_GL, nothing written."""
    proc = cli("push", "--duration", "0.5", "--video", "v.mp4", "--out", "out", cwd=tmp_path,
               env=HEADLESS | {"MUJOCO_GL": "glfw"})
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2 and len(lines) == 1, proc.stderr
    assert lines[0].startswith("mpcpush: error: MUJOCO_GL='glfw': offscreen rendering failed")
    assert list(tmp_path.iterdir()) == []


def test_render_refuses_a_directory_that_is_not_a_run(tmp_path, capsys):
    """``mpcpush render`` of a directory without summary.json: one line naming it."""
    refused(capsys, ["render", str(tmp_path), "--video", str(tmp_path / "v.mp4")],
            "no summary.json: not an output directory")


def test_render_refuses_a_log_without_qpos(filmed, tmp_path, capsys):
    """A log without the video's qpos (an older run): one line naming what is missing."""
    shutil.copy(filmed.out / "p" / "summary.json", tmp_path)
    np.savez(tmp_path / "log.npz", t=filmed.log["t"])
    refused(capsys, ["render", str(tmp_path), "--video", str(tmp_path / "v.mp4")],
            "log.npz has no t_video, qpos_video, scene_sha256")
    assert not (tmp_path / "v.mp4").exists()


def test_render_refuses_a_scene_that_is_not_the_simulated_one(filmed, tmp_path, capsys):
    """A summary whose options build another scene (a 6 kg box) than the logged qpos's."""
    summary = json.loads((filmed.out / "p" / "summary.json").read_text())
    summary["options"]["mass"] = 6.0
    (tmp_path / "summary.json").write_text(json.dumps(summary))
    shutil.copy(filmed.out / "p" / "log.npz", tmp_path)
    refused(capsys, ["render", str(tmp_path), "--video", str(tmp_path / "v.mp4")],
            "is not the simulated one")
    assert not (tmp_path / "v.mp4").exists()

