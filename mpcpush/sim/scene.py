"""MuJoCo model and data of the scene: any robot profile's (:meth:`Scene.of`), the generated
humanoid's MJCF, or a given MJCF text."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import mujoco

from mpcpush.errors import ModelError
from mpcpush.models import humanoid
from mpcpush.models.mjcf import SceneOptions
from mpcpush.models.profile import RobotProfile
from mpcpush.models.spec import SceneObject, scene_spec
from mpcpush.sim import mujoco_log


@dataclass
class Scene:
    """A compiled MuJoCo scene.

    Attributes:
        model: compiled model.
        data: simulation state, reset to the ``"home"`` keyframe.
        xml: the MJCF text it was compiled from.
    """

    model: mujoco.MjModel
    data: mujoco.MjData
    xml: str

    @classmethod
    def from_xml(cls, xml: str) -> Scene:
        """Compile ``xml`` and reset to its ``"home"`` keyframe (if any)."""
        mujoco_log.record()  # MuJoCo's warnings from here on are the run's, not MUJOCO_LOG.TXT's
        try:
            model = mujoco.MjModel.from_xml_string(xml)
        except ValueError as exc:
            raise ModelError(f"Scene.from_xml: MuJoCo rejected the MJCF: {exc}") from exc
        scene = cls(model, mujoco.MjData(model), xml)
        scene.reset()
        return scene

    def reset(self) -> None:
        """Reset the state to the ``"home"`` keyframe (to ``qpos0`` without one), time 0."""
        key = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_KEY, "home")
        if key >= 0:
            mujoco.mj_resetDataKeyframe(self.model, self.data, key)
        else:
            mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)

    @classmethod
    def humanoid(cls, options: SceneOptions | None = None, extra_bodies: Sequence[str] = (),
                 extra_sensors: Sequence[str] = ()) -> Scene:
        """The generated humanoid on the floor, plus optional extra MJCF bodies and sensors."""
        return cls.from_xml(humanoid.humanoid_mjcf(options, extra_bodies, extra_sensors))

    @classmethod
    def of(cls, profile: RobotProfile, obj: SceneObject | None = None,
           options: SceneOptions | None = None) -> Scene:
        """The robot of ``profile`` on the floor with ``obj`` (anything with an ``mjcf()``
        ``<body>``) in front of it, reset to its ``"home"`` keyframe.

        The built-in robot's scene is :meth:`humanoid`'s (its MJCF text, the same model); any
        other robot's is :func:`models.spec.scene_spec`'s, compiled from the spec (``xml`` is
        the spec's export, which rounds numbers: it names the model, it does not rebuild it).
        """
        if profile.model.kind == "builtin":
            return cls.humanoid(options, extra_bodies=[obj.mjcf()] if obj is not None else [])
        spec = scene_spec(profile, obj, options)
        mujoco_log.record()
        try:
            model = spec.compile()
        except ValueError as exc:
            raise ModelError(f"Scene.of: MuJoCo cannot compile the {profile.name!r} scene: {exc}") from exc
        scene = cls(model, mujoco.MjData(model), spec.to_xml())
        scene.reset()
        return scene

    @property
    def dt(self) -> float:
        """Integration step [s]."""
        return float(self.model.opt.timestep)

    def body_id(self, name: str) -> int:
        """Index of body ``name``; raise ``ModelError`` naming it if absent."""
        i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_BODY, name)
        if i < 0:
            raise ModelError(f"no body named {name!r} in the scene")
        return i

    def site_id(self, name: str) -> int:
        """Index of site (frame) ``name``; raise ``ModelError`` naming it if absent."""
        i = mujoco.mj_name2id(self.model, mujoco.mjtObj.mjOBJ_SITE, name)
        if i < 0:
            raise ModelError(f"no site named {name!r} in the scene")
        return i
