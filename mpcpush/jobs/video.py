"""Videos of the jobs' runs: the :class:`Video` a job is asked for, the :class:`Recording` of
every run, and :func:`render_directory`, the video of a finished run without simulating again.

Every push and walk records the generalised positions at the video's frame instants
(:class:`~mpcpush.video.QposRecorder`: ``t_video``, ``qpos_video`` in ``log.npz``, 30 rows per
simulated second, with the SHA-256 of the scene's MJCF text); with a :class:`Video` it also
writes the live MP4 (:class:`~mpcpush.video.VideoRecorder`). ``mpcpush render RUN_DIR --video
FILE.mp4`` rebuilds the run's scene from its ``summary.json`` (the job's options), checks that
its MJCF text is the simulated one, and renders the logged qpos
(:func:`~mpcpush.video.render_run`): the frames equal the live video's, bit for bit.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from mpcpush.control.references import Controller
from mpcpush.errors import ScenarioError
from mpcpush.jobs.harness import ClosedLoop, ProgressLine
from mpcpush.jobs.log import RunLog
from mpcpush.sim.scene import Scene
from mpcpush.video import (
    VIDEO_FPS,
    VIDEO_SIZE,
    QposRecorder,
    VideoRecorder,
    check_name,
    check_size,
    check_video,
    render_run,
)

TickHook = Callable[[float, Any], None]
"""A loop hook: called after every control step with the simulated time [s] and the MjData."""
VIDEO_LOG = ("t_video", "qpos_video", "scene_sha256")
"""The ``log.npz`` entries a run's video is rendered from."""


def scene_digest(xml: str) -> str:
    """SHA-256 (hex) of a scene's MJCF text: which model a run's ``qpos_video`` belongs to."""
    return hashlib.sha256(xml.encode()).hexdigest()


@dataclass(frozen=True)
class Video:
    """A video to make of a run: an H.264 MP4 at ``path``, 30 fps, side camera, cheap settings.

    Attributes:
        path: the ``.mp4`` to write (its directory is created).
        size: frame (width, height) [px], even.
    """

    path: Path
    size: tuple[int, int] = VIDEO_SIZE

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", check_name(Path(self.path)))
        width, height = self.size
        object.__setattr__(self, "size", (int(width), int(height)))
        check_size(self.size)

    def check(self) -> None:
        """Before simulating: the path can be written, imageio-ffmpeg and offscreen rendering
        work (:func:`~mpcpush.video.check_video`), the size fits the scenes' offscreen buffer
        (:data:`mpcpush.models.mjcf.OFFSCREEN`); a one-line ScenarioError if not."""
        from mpcpush.models.mjcf import OFFSCREEN

        width, height = self.size
        if width > OFFSCREEN[0] or height > OFFSCREEN[1]:
            raise ScenarioError("video_size", f"{width}x{height}", f"exceeds the scene's offscreen "
                                f"buffer {OFFSCREEN[0]}x{OFFSCREEN[1]} px")
        check_video(self.path, self.size)


class Recording:
    """What a job records of its run for videos, through the :attr:`hooks` it gives the loop:
    the qpos at the frame instants always, and the live MP4 when a :class:`Video` is asked.

    Build it before simulating (the renderer checks the size against the scene's offscreen
    buffer then). As a context manager it closes and names the MP4 when the block ends
    normally (a fall included) and removes it when the block raises.
    """

    def __init__(self, scene: Scene, video: Video | None = None, fps: float = VIDEO_FPS) -> None:
        """Args:
            scene: the simulated scene (its model and MJCF text).
            video: the live video to write; none if ``None``.
            fps: frames per second [1/s].
        """
        self.qpos = QposRecorder(fps)
        self.scene_sha256 = scene_digest(scene.xml)
        self.video = None if video is None else VideoRecorder(scene.model, video.path, video.size, fps)
        self.path: Path | None = None
        """The MP4 written, once closed."""

    @property
    def hooks(self) -> tuple[TickHook, ...]:
        """The hooks ``hook(t, data)`` to call after every control step."""
        return (self.qpos.on_tick,) + (() if self.video is None else (self.video.on_tick,))

    def arrays(self) -> dict[str, np.ndarray]:
        """The ``log.npz`` entries of :data:`VIDEO_LOG`."""
        return self.qpos.arrays() | {"scene_sha256": np.array(self.scene_sha256)}

    def __enter__(self) -> Recording:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if self.video is None:
            return
        if exc_type is None:
            self.path = self.video.close()
        else:
            self.video.abort()


def run_recorded(loop: ClosedLoop, controller: Controller, duration: float, label: str,
                 video: Video | None = None, viewer: bool = False, progress: bool = False,
                 hooks: Sequence[TickHook] = ()) -> tuple[RunLog, Recording]:
    """A job's run: ``controller`` in ``loop`` for ``duration`` [s] with its :class:`Recording`
    (the MP4 of ``video``, closed and named when the run ends, a fall included), the progress
    line ``label`` on stderr (``progress``), MuJoCo's passive viewer (``viewer``, checked for a
    display beforehand) and ``hooks``."""
    from mpcpush.sim.viewer import passive_viewer

    scene = loop.plant.scene
    with Recording(scene, video) as recording:
        handle, sync = passive_viewer(scene) if viewer else (None, None)
        line = ProgressLine(label, duration) if progress else None
        try:
            log = loop.run(controller, duration,
                           [h for h in (line, sync, *hooks, *recording.hooks) if h is not None])
        finally:
            if line is not None:
                line.close()
            if handle is not None:
                handle.close()
    return log, recording


def run_scene(summary: Mapping[str, Any]) -> Scene:
    """The scene a push or walk was simulated in, rebuilt from its ``summary.json``.

    Raises:
        ScenarioError: the summary's ``options`` are not those of a push or a walk.
    """
    options = summary.get("options")
    if not isinstance(options, Mapping):
        raise ScenarioError("options", None, "summary.json has no options of a push or walk run")
    if "scenario" in options:  # a walk records the scenario it walked with its options
        from mpcpush.jobs.walk import WalkOptions, walk_scene

        return walk_scene(WalkOptions.from_dict(options).robot)
    from mpcpush.jobs.push import PushOptions, push_scene

    return push_scene(PushOptions.from_dict(options))


def render_directory(run_dir: str | Path, video: Video) -> Path:
    """Write the video of the push or walk in ``run_dir`` (its ``summary.json`` and
    ``log.npz``) without simulating; return the MP4's path.

    Raises:
        ScenarioError: ``run_dir`` is not a run's output directory, its log has no
            ``qpos_video``, the scene rebuilt from its summary differs from the simulated one,
            or the video cannot be written (:meth:`Video.check`).
    """
    run_dir = Path(run_dir)
    files = {name: run_dir / name for name in ("summary.json", "log.npz")}
    for name, path in files.items():
        if not path.is_file():
            raise ScenarioError("run_dir", str(run_dir), f"no {name}: not an output directory "
                                "of mpcpush push or walk")
    try:
        summary = json.loads(files["summary.json"].read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ScenarioError("run_dir", str(run_dir), f"summary.json is not JSON ({exc})") from None
    with np.load(files["log.npz"]) as log:
        missing = [k for k in VIDEO_LOG if k not in log]
        if missing:
            raise ScenarioError("run_dir", str(run_dir), f"log.npz has no {', '.join(missing)} "
                                "(simulated by an mpcpush that did not record them)")
        t_video, qpos, digest = log["t_video"], log["qpos_video"], str(log["scene_sha256"])
    scene = run_scene(summary if isinstance(summary, Mapping) else {})
    if scene_digest(scene.xml) != digest:
        raise ScenarioError("run_dir", str(run_dir), "the scene rebuilt from summary.json is not "
                            "the simulated one (its MJCF text differs: another mpcpush version?)")
    video.check()
    return render_run(scene.model, t_video, qpos, video.path, video.size)
