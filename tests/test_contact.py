"""Contact settings of the scene: Coulomb friction without creep (soles and pushed object)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from mpcpush.lipm.model import GRAVITY
from mpcpush.models.mjcf import SceneOptions
from mpcpush.sim.objects import OBJECT_BODY, PushedObject
from mpcpush.sim.scene import Scene

BOX = PushedObject(mass=30.0, friction=0.3, near_face=2.0)  # far from the robot


def push_box(force: float, duration: float, options: SceneOptions | None = None) -> tuple[float, float]:
    """A constant force along x on the resting box: (displacement [m], final speed [m/s])."""
    scene = Scene.humanoid(options, extra_bodies=[BOX.mjcf()])
    body = scene.body_id(OBJECT_BODY)
    for _ in range(100):  # settle on the floor
        mujoco.mj_step(scene.model, scene.data)
    x0 = float(scene.data.xpos[body, 0])
    scene.data.xfrc_applied[body, 0] = force
    for _ in range(round(duration / scene.dt)):
        mujoco.mj_step(scene.model, scene.data)
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(scene.model, scene.data, mujoco.mjtObj.mjOBJ_BODY, body, vel, 0)
    return float(scene.data.xpos[body, 0]) - x0, float(vel[3])


def test_box_below_coulomb_limit_does_not_creep() -> None:
    """80 % of mu m g for 2 s moves the box less than 0.1 mm."""
    moved, _ = push_box(0.8 * BOX.friction_force, 2.0)
    assert abs(moved) < 1e-4


def test_default_mujoco_contacts_creep() -> None:
    """With MuJoCo's own contact defaults the same push creeps more than 1 mm (what the scene avoids)."""
    moved, _ = push_box(0.8 * BOX.friction_force, 2.0, SceneOptions(cone="pyramidal", impratio=1.0))
    assert moved > 1e-3


def test_box_above_coulomb_limit_slides_at_the_coulomb_acceleration() -> None:
    """At 1.5 mu m g the box accelerates at (F - mu m g) / m = 0.5 mu g (3 %)."""
    duration = 0.5
    _, speed = push_box(1.5 * BOX.friction_force, duration)
    assert speed / duration == pytest.approx(0.5 * BOX.friction * GRAVITY, rel=0.03)


def test_bad_contact_options_are_refused() -> None:
    """An unknown cone, impratio < 1 or negative no-slip iterations raise naming the field."""
    from mpcpush.models.description import ModelError

    for bad, name in (({"cone": "round"}, "cone"), ({"impratio": 0.5}, "impratio"),
                      ({"noslip_iterations": -1}, "noslip_iterations")):
        with pytest.raises(ModelError, match=name):
            SceneOptions(**bad)


def test_standing_soles_hold_a_push_reaction() -> None:
    """Standing with 70 N pushing the pelvis back (a push's reaction) for 3 s, the soles move < 0.5 mm."""
    from mpcpush.control.interface import FeetTarget
    from mpcpush.control.scripted import ScriptedController
    from mpcpush.loop.closed_loop import ClosedLoop
    from mpcpush.sim.perturbations import PelvisPush

    sim = ClosedLoop.humanoid(perturbations=[PelvisPush(0.5, 3.0, -70.0, 0.0)])
    robot = sim.robot
    feet = FeetTarget(robot.get_T_world_left().copy(), robot.get_T_world_right().copy(), 0.5)
    com = robot.com_world()[:2].copy()
    log = sim.run(ScriptedController(lambda t: (com, np.zeros(2)), lambda t: feet), 3.5)
    assert not log.fell
    t = log["t"]
    for side in ("left", "right"):
        x = log[f"{side}_foot"][:, 0]
        assert abs(x[-1] - x[np.searchsorted(t, 0.5)]) < 5e-4
