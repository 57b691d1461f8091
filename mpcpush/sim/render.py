"""Offscreen rendering of the scene: the OpenGL check, a side camera, RGB frames from qpos.

MuJoCo chooses its OpenGL backend once, when ``mujoco`` is first imported, from the
environment variable ``MUJOCO_GL`` (``egl``: headless through EGL, with a GPU or Mesa's
software llvmpipe; ``osmesa``: Mesa's software OSMesa; unset: GLFW, which needs a display).
Setting ``MUJOCO_GL`` later has no effect in that process, so it is set first:
:func:`mpcpush.output.video.select_gl_backend` (called by :func:`mpcpush.output.video.check_video`) sets it
when nothing has imported mujoco yet, as at the start of the command line; from Python, set it
before ``import mujoco``.
:func:`check_rendering` cannot change the backend: it renders one tiny frame with the backend
this process has and, if that fails, raises a one-line :class:`~mpcpush.errors.ScenarioError`
(``MUJOCO_GL=...``) naming what is missing and how to get it. Jobs call it before simulating.

:class:`FrameRenderer` renders a frame from the generalised positions ``qpos`` alone: it copies
them into its own ``MjData``, runs ``mj_forward`` there and draws the scene seen by a
:class:`SideCamera` placed from that data. The simulation's ``MjData`` is only read, and a
frame depends on nothing but ``qpos`` (and the model, size, camera and settings), so frames
rendered after the run from logged ``qpos`` are the live frames, bit for bit.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Sequence
from dataclasses import dataclass
from types import TracebackType

import mujoco
import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.sim.overlay import RunMarks

_PROBE_XML = ('<mujoco><visual><global offwidth="16" offheight="16"/></visual>'
              '<worldbody><geom type="sphere" size="0.1"/></worldbody></mujoco>')
_HINTS = {
    "egl": "install Mesa's EGL (apt install libegl1 libegl-mesa0) or set MUJOCO_GL=osmesa "
           "(apt install libosmesa6) before Python imports mujoco",
    "osmesa": "install OSMesa (apt install libosmesa6) or set MUJOCO_GL=egl before Python "
              "imports mujoco",
    "glfw": "GLFW needs a display: set MUJOCO_GL=egl (or osmesa) before Python imports mujoco",
}
_working: list[str] = []  # the backend that rendered the probe frame, once it did


def gl_backend() -> str:
    """Name of the OpenGL backend mujoco uses in this process (``egl``, ``osmesa``, ``glfw``,
    ``cgl``, ``wgl``), ``"missing"`` if its libraries failed to import, ``"disabled"`` if
    ``MUJOCO_GL`` disabled rendering."""
    context = getattr(mujoco, "GLContext", None)
    if context is None:
        return "disabled"
    module = getattr(context, "__module__", "")
    return module.rsplit(".", 1)[-1] if module.startswith("mujoco.") and \
        not module.endswith("gl_context") else "missing"


def check_rendering() -> str:
    """Render one 16x16 frame offscreen; return the backend name (see :func:`gl_backend`).

    Raises:
        ScenarioError: ``MUJOCO_GL=<backend>: ...``, one line naming what is missing, if this
            process cannot render offscreen.
    """
    if _working:
        return _working[0]
    backend = gl_backend()
    try:
        with warnings.catch_warnings():  # GLFW warns on stderr before it fails
            warnings.simplefilter("ignore")
            probe = mujoco.Renderer(mujoco.MjModel.from_xml_string(_PROBE_XML), 16, 16)
        with probe:
            probe.update_scene(mujoco.MjData(probe.model))
            probe.render()
    except Exception as exc:  # ImportError, mujoco.FatalError, OpenGL errors...: all mean "no"
        cause = (str(exc).strip().splitlines() or [type(exc).__name__])[0]
        hint = _HINTS.get(backend, "set MUJOCO_GL=egl or osmesa before Python imports mujoco")
        raise ScenarioError("MUJOCO_GL", backend, f"offscreen rendering failed ({cause}); "
                            f"{hint}") from exc
    _working.append(backend)
    return backend


@dataclass(frozen=True)
class RenderSettings:
    """MuJoCo's rendering effects; all off by default (a 640x480 frame of the push scene costs
    about ten times more with shadows and reflections, see ``bench/video.py``).

    Attributes:
        shadows: shadows of the lights.
        reflections: reflective floor.
        skybox: the skybox texture (the scene has none: black sky either way).
        haze: haze at the horizon.
    """

    shadows: bool = False
    reflections: bool = False
    skybox: bool = False
    haze: bool = False

    @classmethod
    def video(cls) -> RenderSettings:
        """The videos' effects: shadows and the sky (:func:`video_model`), no reflections or
        haze."""
        return cls(shadows=True, skybox=True)

    @classmethod
    def full(cls) -> RenderSettings:
        """Every effect on (MuJoCo's own defaults)."""
        return cls(shadows=True, reflections=True, skybox=True, haze=True)

    def apply(self, scene: mujoco.MjvScene) -> None:
        """Set the render flags of ``scene``."""
        flags = mujoco.mjtRndFlag
        for flag, on in ((flags.mjRND_SHADOW, self.shadows), (flags.mjRND_REFLECTION, self.reflections),
                         (flags.mjRND_SKYBOX, self.skybox), (flags.mjRND_HAZE, self.haze)):
            scene.flags[flag] = on


@dataclass(frozen=True)
class SideCamera:
    """A free camera beside the scene that keeps the followed points in view.

    It looks at the middle of the points (in x and y; at a fixed height), horizontally along
    ``azimuth``, from far enough that the points' horizontal spread plus ``margin`` on each side
    fits the image width, and never nearer than ``min_distance``. With the default azimuth it
    looks along +y: the robot's +x (the pushing direction) points to the right of the image.
    With ``turning``, the azimuth is measured from the heading of the first point to the last
    (the robot to the object it pushes): during a turn the camera swings with the push, so the
    object stays beside the robot in the image, never behind it (docs/steering.md).

    Attributes:
        azimuth: heading of the view [deg]; 90 looks along +y.
        elevation: [deg], negative looks down.
        height: height of the point looked at [m].
        min_distance: nearest distance to that point [m].
        margin: room left beyond the outermost points, horizontally [m].
        turning: ``azimuth`` relative to the heading from the first point to the last.
    """

    azimuth: float = 90.0
    elevation: float = -10.0
    height: float = 0.7
    min_distance: float = 2.6
    margin: float = 0.9
    turning: bool = False

    def place(self, camera: mujoco.MjvCamera, points: np.ndarray, fovy: float, aspect: float) -> None:
        """Set ``camera`` (free) from ``points`` (k, 3) [m], vertical field of view ``fovy``
        [deg] and image aspect ratio ``aspect`` (width / height)."""
        lo, hi = points[:, :2].min(axis=0), points[:, :2].max(axis=0)
        middle = 0.5 * (lo + hi)
        azimuth = self.azimuth
        ahead = points[-1, :2] - points[0, :2]
        if self.turning and float(np.hypot(*ahead)) > 1e-6:
            azimuth += math.degrees(math.atan2(ahead[1], ahead[0]))
        az = math.radians(azimuth)
        right = np.array([math.sin(az), -math.cos(az)])  # the image's horizontal, on the floor
        spread = float(np.ptp(points[:, :2] @ right))
        half_fovx = math.atan(aspect * math.tan(math.radians(0.5 * fovy)))
        camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        camera.lookat[:] = (middle[0], middle[1], self.height)
        camera.azimuth, camera.elevation = azimuth, self.elevation
        camera.distance = max(self.min_distance, (0.5 * spread + self.margin) / math.tan(half_fovx))


@dataclass(frozen=True)
class View:
    """A camera choice of the videos (``--camera``).

    Attributes:
        camera: its placement. robot_only: keep the robot alone in view (not the object).
        fixed: placed once from the whole run's points (a still camera), not every frame.
    """

    camera: SideCamera
    robot_only: bool = False
    fixed: bool = False


VIEWS = {"side": View(SideCamera()),
         "follow": View(SideCamera(azimuth=125.0, elevation=-15.0, min_distance=2.2, margin=0.4),
                        robot_only=True),
         "wide": View(SideCamera(elevation=-12.0, margin=1.2), fixed=True),
         "top": View(SideCamera(elevation=-80.0, height=0.0, min_distance=3.0, margin=0.6)),
         "turn": View(SideCamera(elevation=-25.0, turning=True))}
"""The cameras by name: ``side`` (beside the scene, keeping the robot and the object in view,
the default), ``follow`` (three-quarter view close on the robot), ``wide`` (still, the whole
run in view: progress shows as motion), ``top`` (from above) and ``turn`` (beside the push,
swinging with it: the robot and the object side by side through a steering run's turns)."""


def view(name: str) -> View:
    """The camera :data:`VIEWS` ``name``; a one-line ScenarioError for another name."""
    if name not in VIEWS:
        raise ScenarioError("camera", name, f"expected one of {', '.join(VIEWS)}")
    return VIEWS[name]


SKY = ((0.55, 0.72, 0.92), (0.95, 0.97, 1.0))
"""Skybox gradient colours of the videos (RGB 0-1, zenith and horizon)."""


def video_model(xml: str) -> mujoco.MjModel:
    """The scene of MJCF ``xml`` as the videos draw it: the same bodies and joints (frames from
    the simulation's qpos), with a sky gradient, a brighter headlight so the meshes are lit and
    the shadows of the tracking spot light; the simulated model is left as it is."""
    spec = mujoco.MjSpec.from_string(xml)
    spec.add_texture(name="video_sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, rgb1=list(SKY[0]),
                     rgb2=list(SKY[1]), width=256, height=1536)
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.55, 0.55, 0.55]
    spec.visual.quality.shadowsize = 2048
    model = spec.compile()
    sun = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_LIGHT, "sun")
    if sun >= 0:  # the directional light's shadow map spans the whole floor: acne; the spot's only
        model.light_castshadow[sun] = 0
    return model


class FrameRenderer:
    """RGB frames of a model's scene from its generalised positions, offscreen.

    The camera follows the centres of mass of the ``follow`` bodies' subtrees (the robot's root
    for the whole robot, a pushed object's body). Close it (or use it as a context manager):
    it holds an OpenGL context.
    """

    def __init__(self, model: mujoco.MjModel, size: tuple[int, int] = (640, 480),
                 follow: Sequence[int] = (), camera: SideCamera | None = None,
                 settings: RenderSettings | None = None, marks: RunMarks | None = None,
                 fixed: np.ndarray | None = None) -> None:
        """Args:
            model: the compiled scene.
            size: image (width, height) [px], at most the model's offscreen buffer
                (``<visual><global offwidth offheight>``).
            follow: body ids the camera keeps in view (none: the world origin).
            camera: the camera placement (default :class:`SideCamera`).
            settings: rendering effects (default :class:`RenderSettings`: all off).
            marks: the run's overlays (:class:`~mpcpush.sim.overlay.RunMarks`), drawn in the
                frames rendered with a time.
            fixed: points (k, 3) [m] the camera is placed from once (a still camera), instead
                of the ``follow`` bodies of each frame.

        Raises:
            ScenarioError: ``video_size`` is not positive or exceeds the offscreen buffer.
        """
        width, height = size
        buffer = (model.vis.global_.offwidth, model.vis.global_.offheight)
        if not (width > 0 and height > 0):
            raise ScenarioError("video_size", f"{width}x{height}", "must be positive [px]")
        if width > buffer[0] or height > buffer[1]:
            raise ScenarioError("video_size", f"{width}x{height}", f"exceeds the scene's offscreen "
                                f"buffer {buffer[0]}x{buffer[1]} px (<visual><global offwidth "
                                "offheight>)")
        bad = [b for b in follow if not 0 < b < model.nbody]
        if bad:
            raise ValueError(f"FrameRenderer: follow={list(follow)}: body ids {bad} are not bodies "
                             f"of the model (1..{model.nbody - 1})")
        self.model = model
        self.size = (int(width), int(height))
        self.follow = list(follow)
        self.camera = SideCamera() if camera is None else camera
        self.settings = RenderSettings() if settings is None else settings
        self.marks = marks
        self.fixed = None if fixed is None else np.atleast_2d(np.asarray(fixed, dtype=float))
        self._data = mujoco.MjData(model)
        self._view = mujoco.MjvCamera()
        self._option = mujoco.MjvOption()
        self._renderer = mujoco.Renderer(model, height, width)
        self.settings.apply(self._renderer.scene)

    def render(self, qpos: np.ndarray, out: np.ndarray | None = None,
               t: float | None = None) -> np.ndarray:
        """The frame (height, width, 3) uint8 of the scene at generalised positions ``qpos``;
        with the time ``t`` [s] and :attr:`marks`, with the run's overlays at ``t``."""
        data = self._data
        data.qpos[:] = qpos
        mujoco.mj_forward(self.model, data)
        if self.fixed is not None:
            points = self.fixed
        else:
            points = data.subtree_com[self.follow] if self.follow else np.zeros((1, 3))
        width, height = self.size
        self.camera.place(self._view, points, float(self.model.vis.global_.fovy), width / height)
        self._renderer.update_scene(data, camera=self._view, scene_option=self._option)
        marks = None if self.marks is None or t is None else self.marks.decorate(self._renderer.scene, t)
        frame = self._renderer.render(out=out)
        if marks is not None:
            assert self.marks is not None
            self.marks.caption(frame, marks, self.project)
        return frame

    def points(self, qpos: np.ndarray) -> np.ndarray:
        """The followed bodies' centres of mass (n k, 3) [m] over the rows of ``qpos`` (n, nq):
        what a ``fixed`` camera is placed from."""
        data = mujoco.MjData(self.model)
        out = []
        for row in np.atleast_2d(qpos):
            data.qpos[:] = row
            mujoco.mj_kinematics(self.model, data)
            mujoco.mj_comPos(self.model, data)
            out.append(data.subtree_com[self.follow] if self.follow else np.zeros((1, 3)))
        return np.concatenate(out)

    def project(self, points: np.ndarray) -> np.ndarray:
        """Pixel coordinates (column, row) (n, 2) of world ``points`` (n, 3) [m] in the last
        rendered frame (row 0 at the top; the image centre is ``(width / 2, height / 2)``)."""
        scene = self._renderer.scene
        eye = mujoco.mjv_averageCamera(scene.camera[0], scene.camera[1])
        forward, up = np.array(eye.forward), np.array(eye.up)
        rel = np.atleast_2d(points) - np.array(eye.pos)
        x, y, z = rel @ np.cross(forward, up), rel @ up, rel @ forward
        bottom, top, near = eye.frustum_bottom, eye.frustum_top, eye.frustum_near
        width, height = self.size
        half_width = eye.frustum_width / 2 if eye.frustum_width else 0.5 * (top - bottom) * width / height
        ndc_x = (near * x / z - eye.frustum_center) / half_width
        ndc_y = (near * y / z - 0.5 * (top + bottom)) / (0.5 * (top - bottom))
        return np.column_stack([0.5 * width * (1 + ndc_x), 0.5 * height * (1 - ndc_y)])

    def close(self) -> None:
        """Free the OpenGL context."""
        self._renderer.close()

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()
