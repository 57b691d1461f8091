"""The pushing-pose NLP (``mpcpush.control.pushing_pose``) against eq (1) worked by hand."""

from __future__ import annotations

import pytest

from mpcpush.control.pushing_pose import PoseModel, PushingPose
from mpcpush.lipm.model import GRAVITY

# the built-in robot's numbers (models/humanoid.py, jobs/reach.py), hands 0.34 m ahead at 0.95 m
MODEL = PoseModel(
    mass=58.0,
    sole=0.22,
    shoulder=(-0.02, 1.178),
    arm=0.51,
    chest_z=0.858,
    limits=(80.0, 200.0, 300.0),
    hand_x=0.34,
    hand_z=(0.95, 0.95),
)


def test_the_pose_puts_eq1_zmp_inside_its_margins():
    nlp = PushingPose(MODEL)
    k = 0.95 / (58.0 * GRAVITY)
    for f in (70.0, 130.0, 188.0):
        p = nlp.solve(f)
        assert p.ok and p.force == pytest.approx(f)
        assert p.zmp == pytest.approx(p.lean - k * f, abs=1e-9)  # eq (1)
        assert p.margin >= MODEL.margin - 1e-6
        # losing the release share of the force keeps the margin at the toes
        assert p.zmp + k * MODEL.release_share * f <= 0.11 - MODEL.margin + 1e-6
        # the static torques by hand: shoulder pitch (f / 2) (z_sh - z_h) over 80 N m
        assert p.torque_ratio >= 0.5 * f * (1.178 - 0.95) / 80.0 - 1e-9


def test_capacity_is_the_zmp_room_by_hand_and_names_it():
    """Side by side, hands fixed: the ZMP at the heels' margin with the full force and at the
    toes' margin with a quarter of it lost: k f / 4 = 0.22 - 2 x 0.03."""
    best = PushingPose(MODEL).capacity()
    k = 0.95 / (58.0 * GRAVITY)
    assert best.force == pytest.approx((0.22 - 2 * 0.03) / (k * 0.25), rel=1e-5)  # 383 N
    assert best.binding == "zmp" and best.torque_ratio < 1.0


def test_a_free_hand_height_and_stagger_carry_more_until_the_reach_binds():
    free = PoseModel(**{**MODEL.__dict__, "hand_z": (0.7, 1.1), "stagger": (0.0, 0.3)})
    best = PushingPose(free).capacity()
    assert best.force > PushingPose(MODEL).capacity().force
    assert best.stagger == pytest.approx(0.3, abs=1e-6) and best.binding in ("reach", "torque")
    assert best.torque_ratio <= 1.0 + 1e-6


def test_bad_bounds_are_refused():
    from mpcpush.errors import ScenarioError

    with pytest.raises(ScenarioError, match=r"pose\.bounds"):
        PoseModel(**{**MODEL.__dict__, "hand_z": (1.0, 0.9)})
