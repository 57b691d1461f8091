"""Videos of the jobs' runs: the :class:`Video` a job is asked for and the :class:`Recording` of
every run (:func:`run_recorded`); :func:`mpcpush.jobs.render.render_directory` renders a finished
run's video without simulating again.

Every push and walk records the generalised positions at the video's frame instants
(:class:`~mpcpush.output.video.QposRecorder`: ``t_video``, ``qpos_video`` in ``log.npz``, 30 rows per
simulated second, with the SHA-256 of the scene's MJCF text); with a :class:`Video` it also
writes the live MP4 (:class:`~mpcpush.output.video.VideoRecorder`). ``mpcpush render RUN_DIR --video
FILE.mp4`` rebuilds the run's scene from its ``summary.json`` (the job's options), checks that
its MJCF text is the simulated one, and renders the logged qpos
(:func:`~mpcpush.output.video.render_run`): the frames equal the live video's, bit for bit.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np

from mpcpush.control.interface import Controller
from mpcpush.errors import ScenarioError
from mpcpush.loop.closed_loop import ClosedLoop, ProgressLine
from mpcpush.loop.log import RunLog
from mpcpush.models.mjcf import OFFSCREEN
from mpcpush.output.video import (
    VIDEO_FPS,
    VIDEO_SIZE,
    QposRecorder,
    VideoRecorder,
    check_name,
    check_size,
    check_video,
)
from mpcpush.sim.scene import Scene
from mpcpush.sim.viewer import passive_viewer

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
        work (:func:`~mpcpush.output.video.check_video`), the size fits the scenes' offscreen buffer
        (:data:`mpcpush.models.mjcf.OFFSCREEN`); a one-line ScenarioError if not."""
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
