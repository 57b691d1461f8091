"""Videos of the jobs' runs: the :class:`Video` a job is asked for and the :class:`Recording` of
every run (:func:`run_recorded`); :func:`mpcpush.jobs.render.render_directory` renders a finished
run's video without simulating again.

Every push and walk records the generalised positions at the video's frame instants
(:class:`~mpcpush.output.video.QposRecorder`: ``t_video``, ``qpos_video`` in ``log.npz``, 30 rows
per simulated second, with the SHA-256 of the scene's MJCF text); with a :class:`Video`, the MP4
is filmed from them and the run's log once the run ends (:func:`film`: the overlays need the
log), and ``mpcpush render RUN_DIR --video FILE.mp4`` films the same frames later from
``log.npz``, bit for bit.
"""

from __future__ import annotations

import hashlib
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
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
    check_name,
    check_size,
    check_video,
    default_follow,
    render_frames,
)
from mpcpush.scenario.gait import PHASES
from mpcpush.sim.overlay import RunMarks
from mpcpush.sim.render import FrameRenderer, RenderSettings, video_model, view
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
    """A video to make of a run: an H.264 MP4 at ``path``, 30 fps, that explains itself: the
    time, the phase, the hand force, the ZMP, the support polygon and the COG's ground
    projection drawn in (:mod:`mpcpush.sim.overlay`), a sky and shadows
    (:func:`~mpcpush.sim.render.video_model`).

    Attributes:
        path: the ``.mp4`` to write (its directory is created).
        size: frame (width, height) [px], even.
        camera: ``side``, ``follow``, ``wide`` or ``top`` (:data:`~mpcpush.sim.render.VIEWS`).
    """

    path: Path
    size: tuple[int, int] = VIDEO_SIZE
    camera: str = "side"

    def __post_init__(self) -> None:
        object.__setattr__(self, "path", check_name(Path(self.path)))
        width, height = self.size
        object.__setattr__(self, "size", (int(width), int(height)))
        check_size(self.size)
        view(self.camera)  # a one-line error for an unknown camera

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
    the qpos at the frame instants, from which :meth:`film` makes the MP4 of a :class:`Video`
    once the run's log is complete (its overlays come from the log), the very frames
    ``mpcpush render`` makes later from ``log.npz``.
    """

    def __init__(self, scene: Scene, video: Video | None = None, fps: float = VIDEO_FPS) -> None:
        """Args:
            scene: the simulated scene (its model and MJCF text).
            video: the video to write; none if ``None``.
            fps: frames per second [1/s].
        """
        self.qpos = QposRecorder(fps)
        self.xml = scene.xml
        self.scene_sha256 = scene_digest(scene.xml)
        self.video = video
        self.path: Path | None = None
        """The MP4 written, once filmed."""

    @property
    def hooks(self) -> tuple[TickHook, ...]:
        """The hooks ``hook(t, data)`` to call after every control step."""
        return (self.qpos.on_tick,)

    def arrays(self) -> dict[str, np.ndarray]:
        """The ``log.npz`` entries of :data:`VIDEO_LOG`."""
        return self.qpos.arrays() | {"scene_sha256": np.array(self.scene_sha256)}

    def film(self, log: Mapping[str, np.ndarray], sole: tuple[float, float],
             progress: bool = False) -> Path | None:
        """Write the :class:`Video` (if one was asked) from the recorded qpos and the run's
        ``log`` arrays; the soles are (length, width) [m]; ``progress``: a progress line on
        stderr."""
        if self.video is None:
            return None
        qpos = self.qpos.arrays()
        self.path = film(self.xml, qpos["t_video"], qpos["qpos_video"], log, sole, self.video,
                         progress=progress)
        return self.path


def video_renderer(xml: str, qpos: np.ndarray, log: Mapping[str, np.ndarray],
                   sole: tuple[float, float], video: Video) -> FrameRenderer:
    """The renderer of a run's video: its scene (MJCF ``xml``) as the videos draw it, the
    camera of ``video``, the overlays of the ``log`` arrays with the soles (length, width) [m];
    ``qpos`` (N, nq), the frames' generalised positions, place a still camera."""
    chosen = view(video.camera)
    model = video_model(xml)
    follow = default_follow(model)
    renderer = FrameRenderer(model, video.size, follow[:1] if chosen.robot_only else follow,
                             chosen.camera, RenderSettings.video(), RunMarks(log, sole, PHASES))
    if chosen.fixed:
        renderer.fixed = renderer.points(qpos)
    return renderer


def film(xml: str, t_video: np.ndarray, qpos: np.ndarray, log: Mapping[str, np.ndarray],
         sole: tuple[float, float], video: Video, on_frame: Callable[[np.ndarray], None] | None = None,
         progress: bool = False) -> Path:
    """The MP4 of ``video`` from a run's scene (its MJCF ``xml``), its qpos at the frame
    instants (``t_video`` [s], ``qpos``) and its ``log`` arrays (the overlays), the soles
    (length, width) [m] (:func:`video_renderer`): what both a job and ``mpcpush render`` write.
    ``on_frame`` is called with each frame; ``progress`` shows the frames' simulated time on
    stderr (:class:`~mpcpush.loop.closed_loop.ProgressLine`: a frame with shadows takes
    ~0.1 s, a 20 s run's 601 frames a minute or more)."""
    times = iter(np.asarray(t_video, dtype=float))
    line = ProgressLine(f"video {video.path.name}", float(t_video[-1])) if progress else None

    def frame_done(frame: np.ndarray) -> None:
        if line is not None:
            line(next(times))
        if on_frame is not None:
            on_frame(frame)

    try:
        return render_frames(video_renderer(xml, qpos, log, sole, video), t_video, qpos, video.path,
                             on_frame=frame_done)
    finally:
        if line is not None:
            line.close()


def run_recorded(loop: ClosedLoop, controller: Controller, duration: float, label: str,
                 sole: tuple[float, float], video: Video | None = None, viewer: bool = False,
                 progress: bool = False, hooks: Sequence[TickHook] = ()) -> tuple[RunLog, Recording]:
    """A job's run: ``controller`` in ``loop`` for ``duration`` [s] with its :class:`Recording`
    (the MP4 of ``video`` filmed when the run ends, a fall included, its soles (length, width)
    ``sole`` [m] drawn), the progress line ``label`` on stderr (``progress``), MuJoCo's passive
    viewer (``viewer``, checked for a display beforehand) and ``hooks``."""
    scene = loop.plant.scene
    recording = Recording(scene, video)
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
    if video is not None:  # the overlays read the log: copied only for a video
        recording.film(log.arrays(), sole, progress)
    return log, recording
