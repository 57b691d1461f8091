"""An ideal plant for the pushing controllers: the robot follows its COG plan exactly (the
ideal LIPM) and the hands push a 1-D box with Coulomb friction through a stiff contact.

Fast (no MuJoCo, no IK): a controller's logic (replans, steps, force limits) is tested on it in
a second. ``dcm_kick`` adds a COG velocity to the measurement from a time on (the robot off
its plan, to exercise the step adjustment).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from mpcpush.control.interface import Controller, References
from mpcpush.control.pushing import PushingSetup, StartPose
from mpcpush.lipm.model import GRAVITY
from mpcpush.models import humanoid
from mpcpush.sim.measurement import FloorReaction, Measurement

DT = 0.002
LEFT, RIGHT = (0.02, 0.09), (0.02, -0.09)
COM = np.array([0.017, 0.0])
COM_HEIGHT = 0.744
NEAR_FACE = 0.30


def start_pose() -> StartPose:
    """Feet side by side, the COG between them, hands in front of the chest."""
    hands = {}
    for f in humanoid.HAND_FRAMES:
        pose = np.eye(4)
        pose[:3, 3] = (0.15, 0.2 if f.startswith("left") else -0.2, 0.9)
        hands[f] = pose
    return StartPose(LEFT, RIGHT, COM.copy(), hands)


def setup() -> PushingSetup:
    return PushingSetup(NEAR_FACE, robot_mass=58.0)


@dataclass
class IdealRun:
    """What a run recorded: the log rows, the references and the box."""

    t: list[float] = field(default_factory=list)
    rows: list[tuple] = field(default_factory=list)
    refs: list[References] = field(default_factory=list)
    box: list[float] = field(default_factory=list)

    def channel(self, names: tuple[str, ...], name: str) -> np.ndarray:
        k = names.index(name)
        return np.array([np.asarray(r[k], dtype=float) for r in self.rows])


def run(ctl: Controller, duration: float, mass: float, mu: float = 0.3,
        hold: tuple[float, float] | None = None, dcm_kick: tuple[float, float] | None = None,
        stiffness: float = 2e4) -> IdealRun:
    """Run ``ctl`` for ``duration`` [s] against a box of ``mass`` [kg] (0: none) on friction
    ``mu``; ``hold = (t0, t1)`` sticks the box in place meanwhile; ``dcm_kick = (t, dv)``
    measures the COG ``dv`` [m/s] faster than planned along x from ``t`` on."""
    out = IdealRun()
    refs = ctl.start()
    x_box, v_box = NEAR_FACE, 0.0
    offset = 0.0
    for i in range(round(duration / DT)):
        t = i * DT
        hand = refs.hands[humanoid.HAND_FRAMES[0]] if refs.hands else None
        palm = -np.inf if hand is None else float(hand[0, 3]) + 0.02
        pen = palm - x_box
        f = stiffness * pen if (pen > 0 and mass > 0) else 0.0
        held = hold is not None and hold[0] <= t < hold[1]
        if mass > 0:
            friction = mu * mass * GRAVITY
            if held:
                v_box = 0.0
            elif v_box > 1e-9 or f > friction:
                v_box = max(0.0, v_box + DT * (f - friction) / mass)
            x_box += DT * v_box
        vel = np.asarray(refs.com_vel, dtype=float).copy()
        if dcm_kick is not None and t >= dcm_kick[0]:
            offset += DT * dcm_kick[1]
            vel[0] += dcm_kick[1]
        com = np.array([refs.com[0] + offset, refs.com[1], COM_HEIGHT])
        m = Measurement(t, com, np.array([vel[0], vel[1], 0.0]), 0.6, 0.0,
                        refs.feet.left[:3, 3].copy(), refs.feet.right[:3, 3].copy(),
                        FloorReaction(np.zeros(3), np.asarray(refs.zmp, dtype=float), 290.0, 290.0, 8),
                        hand_force=np.array([f, 0.0, 0.0]))
        refs = ctl.step(m)
        out.t.append(t)
        out.rows.append(ctl.row)
        out.refs.append(refs)
        out.box.append(x_box)
    return out
