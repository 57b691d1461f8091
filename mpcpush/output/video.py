"""Videos of a run: H.264 MP4 at 30 frames per second, live or rendered after the fact.

A job records a video with hooks called after every MuJoCo step with the simulated time ``t``
[s] of the state in ``data`` (since the start of the run):

* :class:`VideoRecorder` renders a frame when one is due and streams it to the MP4;
* :class:`QposRecorder` keeps the generalised positions at the same instants (the log channels
  ``t_video`` (N,) and ``qpos_video`` (N, nq)), from which :func:`render_run` makes the same
  video later without simulating again.

Frame ``k`` shows the first state at or after ``k / fps`` (:class:`FrameClock`), so both hooks
take the same states, and a frame is a function of ``qpos`` alone
(:class:`~mpcpush.sim.render.FrameRenderer`): the after-the-fact frames equal the live ones.

Before simulating, a job calls :func:`check_video`: the file name, whether it can be written,
the size, imageio-ffmpeg and offscreen rendering are checked there, each failure a one-line
:class:`~mpcpush.errors.ScenarioError`. The OpenGL backend must be chosen before mujoco is
imported (see :mod:`mpcpush.sim.render`); :func:`select_gl_backend` does it, and importing
this module does not import mujoco. How the jobs use all this: :mod:`mpcpush.output.recording`.

Needs the ``video`` extra: ``pip install "mpcpush[video]"`` (``pip install ".[video]"`` in a
checkout), which brings imageio and imageio-ffmpeg (an ffmpeg binary with libx264).
"""

from __future__ import annotations

import ctypes.util
import math
import os
import re
import sys
from collections.abc import Callable, Mapping, MutableMapping, Sequence
from pathlib import Path
from types import TracebackType
from typing import TYPE_CHECKING, Any

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.models.mjcf import ROOT_JOINT
from mpcpush.sim.objects import OBJECT_BODY

if TYPE_CHECKING:
    import mujoco

    from mpcpush.sim.overlay import RunMarks
    from mpcpush.sim.render import FrameRenderer, RenderSettings, SideCamera

VIDEO_FPS = 30.0
"""Frames per second of the videos [1/s]."""
VIDEO_SIZE = (640, 480)
"""Default (width, height) of a frame [px]."""
INSTALL_HINT = 'pip install "mpcpush[video]" (or ".[video]" in a checkout)'
FrameHook = Callable[[np.ndarray], None]


def parse_size(text: str) -> tuple[int, int]:
    """``"WxH"`` → (W, H) [px]; both even (H.264 in yuv420p needs it) and positive."""
    match = re.fullmatch(r"\s*(\d+)\s*[xX×]\s*(\d+)\s*", text)
    if match is None:
        raise ScenarioError("video_size", text, "expected WIDTHxHEIGHT in pixels, e.g. 640x480")
    size = (int(match[1]), int(match[2]))
    check_size(size)
    return size


def check_size(size: tuple[int, int]) -> None:
    """Refuse a frame size that is not positive and even [px]."""
    width, height = size
    if not (width > 0 and height > 0 and width % 2 == 0 and height % 2 == 0):
        raise ScenarioError("video_size", f"{width}x{height}",
                            "width and height must be positive and even (H.264) [px]")


def choose_gl_backend(environ: Mapping[str, str], find_library: Callable[[str], str | None] =
                      ctypes.util.find_library, platform: str = sys.platform) -> str | None:
    """The ``MUJOCO_GL`` offscreen rendering needs: EGL when there is no display, then OSMesa.

    A ``MUJOCO_GL`` already in ``environ`` is kept. On Linux without a display (``DISPLAY``
    and ``WAYLAND_DISPLAY`` unset) it is ``egl`` if libEGL is installed, else ``osmesa`` if
    libOSMesa is; elsewhere ``None``: MuJoCo's default (GLFW, CGL or WGL) renders offscreen.

    Raises:
        ScenarioError: no display and neither libEGL nor libOSMesa is installed.
    """
    if environ.get("MUJOCO_GL"):
        return environ["MUJOCO_GL"]
    if not platform.startswith("linux") or environ.get("DISPLAY") or environ.get("WAYLAND_DISPLAY"):
        return None
    for backend, library in (("egl", "EGL"), ("osmesa", "OSMesa")):
        if find_library(library):
            return backend
    raise ScenarioError("MUJOCO_GL", None, "no display, and neither libEGL nor libOSMesa is "
                        "installed for offscreen rendering: apt install libegl1 libegl-mesa0 "
                        "(or libosmesa6)")


def select_gl_backend(environ: MutableMapping[str, str] | None = None) -> str | None:
    """Set ``MUJOCO_GL`` to :func:`choose_gl_backend`'s choice, if mujoco is not imported yet.

    Call it at process start, before anything imports mujoco (MuJoCo reads ``MUJOCO_GL`` once,
    at import); once mujoco is imported it changes nothing and returns ``MUJOCO_GL`` as it is.
    :func:`~mpcpush.sim.render.check_rendering` then tells whether the backend really renders.

    Args:
        environ: the environment to read and set (default ``os.environ``).

    Returns:
        The ``MUJOCO_GL`` value in force, ``None`` for MuJoCo's default.
    """
    env = os.environ if environ is None else environ
    if "mujoco" in sys.modules:
        return env.get("MUJOCO_GL") or None
    backend = choose_gl_backend(env)
    if backend is not None:
        env["MUJOCO_GL"] = backend
    return backend


def check_video(path: str | Path, size: tuple[int, int] = VIDEO_SIZE) -> Path:
    """Check, before simulating, that a video can be written to ``path``; return it.

    ``path`` must end in ``.mp4``; ``size`` must be even (the scene's offscreen buffer is
    checked when the renderer is built); imageio-ffmpeg must be installed; this process must
    render offscreen (choosing the backend first if mujoco is not imported yet).

    Raises:
        ScenarioError: one line naming the field (``video``, ``video_size``, ``MUJOCO_GL``).
    """
    path = check_name(Path(path))
    _check_writable(path)
    check_size(size)
    _ffmpeg(path)
    select_gl_backend()
    from mpcpush.sim.render import check_rendering  # mujoco: after the backend is chosen

    check_rendering()
    return path


def check_name(path: Path) -> Path:
    """Refuse a video path that does not end in ``.mp4``; return it."""
    if path.suffix.lower() != ".mp4":
        raise ScenarioError("video", str(path), "must end in .mp4 (an H.264 MP4 is written)")
    return path


def _check_writable(path: Path) -> None:
    """Refuse a path that is a directory, a symbolic link (or whose temporary ``.part.mp4`` is
    one: ffmpeg would write through it), or whose directory cannot be made or written."""
    for link in (path, partial_path(path)):
        if link.is_symlink():
            raise ScenarioError("video", str(path), f"{link.name} is a symbolic link; it is not "
                                "written through (name the file itself)")
    if path.is_dir():
        raise ScenarioError("video", str(path), "is a directory")
    if path.exists() and not os.access(path, os.W_OK):
        raise ScenarioError("video", str(path), "exists and is not writable")
    folder = path.absolute().parent
    while not folder.exists():  # the writer creates the missing directories
        folder = folder.parent
    if not folder.is_dir():
        raise ScenarioError("video", str(path), f"cannot create a directory under {folder}: a file")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ScenarioError("video", str(path), f"cannot write in {folder}")


def _ffmpeg(path: Path) -> Any:
    """imageio's FFMPEG plugin module, or a one-line error naming the extra to install."""
    try:
        import imageio.v2 as imageio  # the video extra
        import imageio_ffmpeg

        imageio_ffmpeg.get_ffmpeg_exe()
    except (ImportError, RuntimeError) as exc:
        raise ScenarioError("video", str(path), f"needs imageio and imageio-ffmpeg ({exc}): "
                            f"{INSTALL_HINT}") from exc
    return imageio


class FrameClock:
    """When frames are due: frame ``k`` shows the first state at or after ``k / fps``."""

    TOLERANCE = 1e-9
    """Slack on the frame times [s], far below a time step, for the rounding of ``data.time``."""

    def __init__(self, fps: float = VIDEO_FPS) -> None:
        if not (math.isfinite(fps) and fps > 0.0):
            raise ScenarioError("video_fps", fps, "must be positive [1/s]")
        self.fps = fps
        self.count = 0

    def due(self, t: float) -> int:
        """Number of frames due at time ``t`` [s] (0, 1, or more after a long step); counts them."""
        n = 0
        while t >= self.count / self.fps - self.TOLERANCE:
            self.count += 1
            n += 1
        return n


class QposRecorder:
    """Hook ``on_tick(t, data)``: the generalised positions at the video's frame instants.

    Its :meth:`arrays` are the log channels ``t_video`` (N,) [s] and ``qpos_video`` (N, nq),
    one row per frame, from which :func:`render_run` renders the run's video.
    """

    def __init__(self, fps: float = VIDEO_FPS) -> None:
        self.clock = FrameClock(fps)
        self._t: list[float] = []
        self._qpos: list[np.ndarray] = []

    def on_tick(self, t: float, data: mujoco.MjData) -> None:
        """Record ``data.qpos`` once per frame due at ``t`` [s]."""
        for _ in range(self.clock.due(t)):
            self._t.append(t)
            self._qpos.append(np.array(data.qpos))

    __call__ = on_tick

    def arrays(self) -> dict[str, np.ndarray]:
        """``{"t_video": (N,), "qpos_video": (N, nq)}``."""
        qpos = np.array(self._qpos) if self._qpos else np.zeros((0, 0))
        return {"t_video": np.array(self._t), "qpos_video": qpos}


def partial_path(path: Path) -> Path:
    """The temporary name ffmpeg writes a video ``NAME.mp4`` under: ``NAME.part.mp4``."""
    return path.with_name(path.stem + ".part.mp4")


class VideoWriter:
    """An H.264 MP4 written frame by frame (streamed to ffmpeg) under the temporary name
    ``NAME.part.mp4`` and renamed to ``NAME.mp4`` when closed; removed if aborted."""

    def __init__(self, path: str | Path, size: tuple[int, int], fps: float = VIDEO_FPS) -> None:
        self.path = Path(path)
        self.partial = partial_path(self.path)
        _check_writable(self.path)  # again: no link made since the check before simulating
        check_size(size)
        imageio = _ffmpeg(self.path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.frames = 0
        self._writer = imageio.get_writer(self.partial, format="FFMPEG", mode="I", fps=fps,
                                          codec="libx264", macro_block_size=2,
                                          ffmpeg_log_level="error")

    def append(self, frame: np.ndarray) -> None:
        """Add one RGB frame (height, width, 3) uint8."""
        self._writer.append_data(frame)
        self.frames += 1

    def close(self) -> Path:
        """Finish the file and give it its name; return the path."""
        self._writer.close()
        self.partial.replace(self.path)
        return self.path

    def abort(self) -> None:
        """Stop and delete the partial file."""
        try:
            self._writer.close()
        finally:
            self.partial.unlink(missing_ok=True)

    def __enter__(self) -> VideoWriter:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        if exc_type is None:
            self.close()
        else:
            self.abort()


def default_follow(model: mujoco.MjModel) -> list[int]:
    """Bodies the camera keeps in view: the robot (body of the free joint ``root``) and the
    pushed object, when the scene has them."""
    import mujoco  # this module does not import mujoco (MUJOCO_GL is chosen first)

    joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, ROOT_JOINT)
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    return ([int(model.jnt_bodyid[joint])] if joint >= 0 else []) + ([body] if body >= 0 else [])


class _FrameSink:
    """Frames from qpos rows to an MP4: one home for the renderer, writer and frame hook."""

    def __init__(self, renderer: FrameRenderer, path: str | Path, fps: float,
                 on_frame: FrameHook | None) -> None:
        self.renderer = renderer
        size = renderer.size
        try:
            self.writer = VideoWriter(path, size, fps)
        except BaseException:
            renderer.close()
            raise
        self.on_frame = on_frame
        self._frame = np.empty((size[1], size[0], 3), dtype=np.uint8)
        self._finished = False

    def emit(self, qpos: np.ndarray, copies: int = 1, t: float | None = None) -> None:
        frame = self.renderer.render(qpos, out=self._frame, t=t)
        for _ in range(copies):
            self.writer.append(frame)
            if self.on_frame is not None:
                self.on_frame(frame.copy())

    def finish(self, ok: bool) -> Path:
        """Close (``ok``) or abort the MP4 and free the renderer; later calls do nothing."""
        if self._finished:
            return self.writer.path
        self._finished = True
        try:
            if ok:
                return self.writer.close()
            self.writer.abort()
            return self.writer.path
        finally:
            self.renderer.close()


class VideoRecorder:
    """Hook ``on_tick(t, data)``: the live video of a run, rendered offscreen at ``fps``.

    Build it before simulating (the size is checked against the scene's offscreen buffer
    then), call it after every step, and close it (or use it as a context manager: the MP4
    gets its name only when closed without an exception).
    """

    def __init__(self, model: mujoco.MjModel, path: str | Path, size: tuple[int, int] = VIDEO_SIZE,
                 fps: float = VIDEO_FPS, settings: RenderSettings | None = None,
                 camera: SideCamera | None = None, follow: Sequence[int] | None = None,
                 on_frame: FrameHook | None = None) -> None:
        """Args:
            model: the simulated scene.
            path: the ``.mp4`` to write.
            size: frame (width, height) [px].
            fps: frames per second [1/s].
            settings: rendering effects (default: all off).
            camera: camera placement (default side view).
            follow: body ids the camera keeps in view (default :func:`default_follow`).
            on_frame: called with a copy of each RGB frame (tests, a GIF).
        """
        self.clock = FrameClock(fps)
        self._sink = _FrameSink(_renderer(model, size, settings, camera, follow), path, fps, on_frame)
        self.path = Path(path)

    @property
    def frames(self) -> int:
        """Frames written so far."""
        return self._sink.writer.frames

    def on_tick(self, t: float, data: mujoco.MjData) -> None:
        """Render and write the frames due at ``t`` [s] from ``data.qpos``."""
        n = self.clock.due(t)
        if n:
            self._sink.emit(data.qpos, n)

    __call__ = on_tick

    def close(self) -> Path:
        """Finish the MP4 and give it its name; return the path."""
        return self._sink.finish(ok=True)

    def abort(self) -> None:
        """Stop and delete the partial MP4."""
        self._sink.finish(ok=False)

    def __enter__(self) -> VideoRecorder:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self._sink.finish(ok=exc_type is None)


def render_run(model: mujoco.MjModel, t_video: np.ndarray, qpos: np.ndarray, out_mp4: str | Path,
               size: tuple[int, int] = VIDEO_SIZE, fps: float = VIDEO_FPS,
               settings: RenderSettings | None = None, camera: SideCamera | None = None,
               follow: Sequence[int] | None = None, on_frame: FrameHook | None = None,
               marks: RunMarks | None = None, fixed: bool = False) -> Path:
    """The video of a logged run, without simulating: one frame per row of ``qpos``.

    Args:
        model: the scene the run was simulated in (same bodies, same ``nq``).
        t_video: the log's ``t_video`` (N,) [s], non-decreasing.
        qpos: the log's ``qpos_video`` (N, nq).
        out_mp4: the ``.mp4`` to write.
        size, fps, settings, camera, follow, on_frame: as for :class:`VideoRecorder`; with the
            same values, the frames equal the live video's.
        marks: the run's overlays at each frame's time (none if ``None``).
        fixed: a still camera, placed once so that every frame's followed bodies are in view.

    Raises:
        ScenarioError: arrays that do not match the model or each other.
    """
    check_rows(model, t_video, qpos)
    renderer = _renderer(model, size, settings, camera, follow, marks)
    if fixed:
        renderer.fixed = renderer.points(qpos)
    return render_frames(renderer, t_video, qpos, out_mp4, fps, on_frame)


def render_frames(renderer: FrameRenderer, t_video: np.ndarray, qpos: np.ndarray,
                  out_mp4: str | Path, fps: float = VIDEO_FPS, on_frame: FrameHook | None = None,
                  ) -> Path:
    """The MP4 of ``renderer``'s frames of the rows of ``qpos`` at the times ``t_video`` [s]
    (:func:`check_rows`); the renderer is closed at the end."""
    t_video, qpos = check_rows(renderer.model, t_video, qpos)
    sink = _FrameSink(renderer, out_mp4, fps, on_frame)
    ok = False
    try:
        for t, row in zip(t_video, qpos, strict=True):
            sink.emit(row, t=float(t))
        ok = True
    finally:
        path = sink.finish(ok)
    return path


def check_rows(model: mujoco.MjModel, t_video: np.ndarray, qpos: np.ndarray,
               ) -> tuple[np.ndarray, np.ndarray]:
    """``t_video`` (N,) [s] and ``qpos`` (N, nq) as float arrays; a ScenarioError if they do not
    match the model or each other or the times decrease."""
    t_video, qpos = np.asarray(t_video, dtype=float), np.asarray(qpos, dtype=float)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq or len(qpos) == 0:
        raise ScenarioError("qpos_video", f"shape {qpos.shape}", f"expected (N > 0, nq = {model.nq})")
    if t_video.shape != (len(qpos),) or np.any(np.diff(t_video) < 0.0):
        raise ScenarioError("t_video", f"shape {t_video.shape}",
                            f"expected ({len(qpos)},) non-decreasing times [s]")
    return t_video, qpos


def _renderer(model: mujoco.MjModel, size: tuple[int, int], settings: RenderSettings | None,
              camera: SideCamera | None, follow: Sequence[int] | None,
              marks: RunMarks | None = None) -> FrameRenderer:
    """The frame renderer of ``model`` at ``size`` (checked) with ``follow`` (default
    :func:`default_follow`), ``camera``, ``settings`` and the overlays ``marks``."""
    from mpcpush.sim.render import FrameRenderer  # mujoco: after the backend is chosen

    check_size(size)
    return FrameRenderer(model, size, default_follow(model) if follow is None else follow, camera,
                         settings, marks)
