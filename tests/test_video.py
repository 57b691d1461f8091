"""Videos of a run: a 1 s clip of the humanoid and a pushed box, live and rendered after the fact."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
import pytest
from video_checks import contrast, decode

from mpcpush.errors import ScenarioError
from mpcpush.output.video import (
    VIDEO_FPS,
    QposRecorder,
    VideoRecorder,
    VideoWriter,
    check_video,
    choose_gl_backend,
    parse_size,
    render_run,
)
from mpcpush.sim.objects import OBJECT_BODY, PushedObject
from mpcpush.sim.render import check_rendering
from mpcpush.sim.scene import Scene

iio = pytest.importorskip("imageio.v3", reason='the video extra: pip install ".[video]"')

DURATION = 1.0  # [s]
PUSH = 20.0  # [N] on the box, above its friction force mu m g = 14.7 N: it slides ~0.5 m
SIZE = (640, 480)


@dataclass
class Clip:
    scene: Scene
    live: Path
    after: Path
    live_frames: list[np.ndarray]
    after_frames: list[np.ndarray]
    log: dict[str, np.ndarray]


@pytest.fixture(scope="module")
def clip(tmp_path_factory) -> Clip:
    """1 s of the scene with the box pushed along +x: live video, qpos log, video from the log."""
    try:
        check_rendering()
    except ScenarioError as exc:
        pytest.skip(f"no offscreen rendering here: {exc}")
    out = tmp_path_factory.mktemp("video")
    assert check_video(out / "live.mp4", SIZE) == out / "live.mp4"  # what a job checks first
    scene = Scene.humanoid(extra_bodies=[PushedObject().mjcf()])
    model, data = scene.model, scene.data
    box = scene.body_id(OBJECT_BODY)
    live_frames: list[np.ndarray] = []
    qpos = QposRecorder()
    with VideoRecorder(model, out / "live.mp4", SIZE, on_frame=live_frames.append) as video:
        for _ in range(round(DURATION / scene.dt)):
            data.xfrc_applied[box, 0] = PUSH
            mujoco.mj_step(model, data)
            video.on_tick(data.time, data)
            qpos.on_tick(data.time, data)
    channels = qpos.arrays()  # through the log file, as a job keeps it
    np.savez(out / "log.npz", t_video=channels["t_video"], qpos_video=channels["qpos_video"])
    log = dict(np.load(out / "log.npz"))
    after_frames: list[np.ndarray] = []
    render_run(model, log["t_video"], log["qpos_video"], out / "after.mp4", SIZE,
               on_frame=after_frames.append)
    return Clip(scene, out / "live.mp4", out / "after.mp4", live_frames, after_frames, log)


def test_clip_has_30_frames_per_second_and_the_size(clip):
    """The decoded clip has duration x 30 frames (+-1), 640x480 RGB, at 30 fps."""
    frames = decode(clip.live)
    assert abs(len(frames) - DURATION * VIDEO_FPS) <= 1
    assert frames.shape[1:] == (480, 640, 3)
    assert iio.immeta(clip.live, plugin="FFMPEG")["fps"] == pytest.approx(VIDEO_FPS)


def test_robot_and_box_are_visible(clip):
    """In the first and last decoded frames, the robot's torso and head and the box differ
    from the floor-only frame (same qpos, robot and box hidden) by > 25 levels around their
    projected centres, while a floor-only patch differs by < 4 (the codec's noise)."""
    decoded = decode(clip.live)
    ends = [0, len(decoded) - 1]
    shown, corner = contrast(clip.scene.xml, SIZE, decoded[ends], clip.log["qpos_video"][ends])
    assert shown.min() > 25.0, shown
    assert corner.max() < 4.0, corner


def test_after_the_fact_frames_equal_the_live_frames(clip):
    """Frames rendered from the logged qpos equal the live frames bit for bit, as do the
    decoded videos."""
    assert len(clip.after_frames) == len(clip.live_frames) == len(clip.log["t_video"])
    assert all(np.array_equal(a, b) for a, b in zip(clip.live_frames, clip.after_frames, strict=True))
    assert np.array_equal(decode(clip.after), decode(clip.live))


def test_decoded_frames_are_the_rendered_frames(clip):
    """The H.264 video holds the rendered frames: each frame's mean absolute difference < 2
    levels of 255."""
    decoded = decode(clip.live)
    errors = [np.abs(d.astype(np.int16) - f).mean() for d, f in zip(decoded, clip.live_frames,
                                                                    strict=True)]
    assert max(errors) < 2.0


def test_frames_show_the_first_state_at_or_after_each_frame_time():
    """Ticks after each step of 20 s at 500 Hz give 601 frames; frame k shows the state at t_k
    in [k / 30, k / 30 + dt] (to 1 ns)."""
    dt, recorder = 0.002, QposRecorder()

    class Data:
        time = 0.0
        qpos = np.zeros(1)

    for _ in range(10000):
        Data.time += dt  # accumulated, as MuJoCo does
        Data.qpos = np.array([Data.time])
        recorder.on_tick(Data.time, Data)  # type: ignore[arg-type]
    log = recorder.arrays()
    lag = log["t_video"] - np.arange(len(log["t_video"])) / VIDEO_FPS
    assert len(log["t_video"]) == 601
    assert lag.min() >= -1e-9 and lag.max() <= dt + 1e-9
    assert np.array_equal(log["qpos_video"][:, 0], log["t_video"])


def test_mp4_gets_its_name_only_when_complete(tmp_path):
    """While recording NAME.mp4 does not exist; closed, it replaces NAME.part.mp4; aborted by an
    exception, neither is left."""
    frame = np.zeros((48, 64, 3), dtype=np.uint8)
    writer = VideoWriter(tmp_path / "a.mp4", (64, 48))
    writer.append(frame)
    assert not (tmp_path / "a.mp4").exists()
    writer.close()
    assert (tmp_path / "a.mp4").exists() and not (tmp_path / "a.part.mp4").exists()
    with pytest.raises(KeyboardInterrupt), VideoWriter(tmp_path / "b.mp4", (64, 48)) as broken:
        broken.append(frame)
        raise KeyboardInterrupt
    assert not list(tmp_path.glob("b*"))


def test_missing_imageio_ffmpeg_is_one_line_error(monkeypatch, tmp_path):
    """Without imageio-ffmpeg the check names the extra to install."""
    monkeypatch.setitem(sys.modules, "imageio_ffmpeg", None)
    with pytest.raises(ScenarioError, match=r'^video=.*: needs imageio and imageio-ffmpeg .*'
                                            r'pip install "mpcpush\[video\]"'):
        check_video(tmp_path / "push.mp4")


@pytest.mark.parametrize("bad", ["push.avi", "push"])
def test_video_must_be_an_mp4(bad, tmp_path):
    """A video path not ending in .mp4 is refused, naming it."""
    with pytest.raises(ScenarioError, match=r"^video=.*must end in \.mp4"):
        check_video(tmp_path / bad)


@pytest.mark.parametrize("bad", ["641x480", "640x0", "640", "big"])
def test_bad_video_size_is_refused(bad):
    """A size that is not two positive even integers WxH is refused, naming it."""
    with pytest.raises(ScenarioError, match=r"^video_size="):
        parse_size(bad)
    assert parse_size("320x240") == (320, 240)


def found(*names: str):
    return lambda library: f"lib{library}.so" if library in names else None


@pytest.mark.parametrize(("environ", "libraries", "expected"), [
    ({}, ("EGL", "OSMesa"), "egl"),
    ({}, ("OSMesa",), "osmesa"),
    ({"DISPLAY": ":0"}, ("EGL", "OSMesa"), None),
    ({"MUJOCO_GL": "osmesa"}, ("EGL",), "osmesa"),
])
def test_backend_choice_is_egl_then_osmesa_without_display(environ, libraries, expected):
    """Without a display: EGL if installed, else OSMesa; with one: MuJoCo's default; a
    MUJOCO_GL already set is kept."""
    assert choose_gl_backend(environ, found(*libraries), platform="linux") == expected


def test_no_backend_library_is_one_line_error():
    """No display and neither libEGL nor libOSMesa: one line naming both and what to install."""
    with pytest.raises(ScenarioError, match=r"^MUJOCO_GL=None: no display, and neither libEGL "
                                            r"nor libOSMesa .*apt install"):
        choose_gl_backend({}, found(), platform="linux")


def test_backend_is_selected_before_mujoco_is_imported():
    """At process start without a display or MUJOCO_GL, mujoco then renders through EGL."""
    environ = {k: v for k, v in os.environ.items()
               if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM", "DISPLAY", "WAYLAND_DISPLAY")}
    code = ("from mpcpush.output.video import select_gl_backend\n"
            "print(select_gl_backend())\n"
            "import mujoco\n"
            "print(mujoco.GLContext.__module__)\n")
    run = subprocess.run([sys.executable, "-c", code], env=environ, capture_output=True, text=True,
                         timeout=60)
    if not sys.platform.startswith("linux") or run.stdout.split()[:1] == ["osmesa"]:
        pytest.skip("EGL is not the choice here")
    assert run.stdout.split() == ["egl", "mujoco.egl"], run.stderr


def test_recorder_closed_twice_keeps_its_video(tmp_path):
    """Closing a recorder, then leaving its with-block, leaves the one complete MP4."""
    try:
        check_rendering()
    except ScenarioError as exc:
        pytest.skip(f"no offscreen rendering here: {exc}")
    scene = Scene.humanoid()
    with VideoRecorder(scene.model, tmp_path / "v.mp4", (64, 48)) as video:
        video.on_tick(0.0, scene.data)
        assert video.close() == tmp_path / "v.mp4"
    assert len(decode(tmp_path / "v.mp4")) == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["v.mp4"]
