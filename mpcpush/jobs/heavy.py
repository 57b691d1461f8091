"""Leaning into a heavy object: the stop-and-push gait's options for a desired force above what
the paper's plan carries (eq 1), and the capacity of that lean.

The paper's plan leans for at most the force whose sudden loss keeps the real ZMP 3 cm behind the
toes (48 N on the built-in robot) and lowers ``f_xd`` to what the support carries both ways
(96 N, :func:`~mpcpush.control.force_plan.planned_force`): 24 kg at mu 0.3 is too heavy. A
heavy object keeps the hand force at ``f_xd`` whether it sticks or slides (eq 3), so
:func:`lean_into` plans for losing only ``RELEASE_SHARE`` of it at once, the lean then reaching
eq (1)'s full offset for up to 4 x 48 = 192 N (0.32 m), and adapts the cycle to that lean
(measured on the built-in robot, ``python bench/heavy_push.py``):

- the force and the lean ramp over ``FORCE_RAMP`` (1.2 s; 0.3 s made the COG lag its plan by
  5 cm at 125 N, the stabiliser's saturation, and rock the robot onto its heels), in a pushing
  phase of ``PUSH`` (4.8 s: 1.6 s holding the force);
- the object starts ``DISTANCE`` (0.36 m) ahead of the feet instead of 0.28 m, the hands' travel
  capped at ``MAX_PUSH`` (0.12 m) to stay in reach: at 0.28 m the chest leaning 0.2 m forward
  crowded the arms, the palm force oscillated at 10 Hz between 0 and 160 N and hit 545 N;
- the push amount is at most the palms' measured travel
  (:attr:`~mpcpush.control.force_plan.ForcePlan.measured_travel`): at 188 N the arms' servos
  yield and the hand targets travelled 8 to 12 cm into a 100 kg object that moved 7 mm, and
  the robot stepped into it and fell.

:func:`capacity` is the largest force that lean carries on the robot's support (the binding
limit is the ZMP: the reach and the torques were not binding in the cases measured).
"""

from __future__ import annotations

import typing
from collections.abc import Mapping
from dataclasses import replace

import numpy as np

from mpcpush.control.balance import ForceBalance
from mpcpush.control.cycle import PushingTiming
from mpcpush.control.force_plan import planned_force
from mpcpush.control.impedance import ImpedanceParams
from mpcpush.control.leaning import LeaningController
from mpcpush.control.pushing_pose import PoseModel, PushingPose
from mpcpush.jobs.metrics import loaded_support_margin
from mpcpush.jobs.push_options import MIN_STEP, TRANSFER, PushOptions
from mpcpush.jobs.reach import ArmReach
from mpcpush.lipm.support import double_support_polygon
from mpcpush.loop.torques import PeakTorque

RELEASE_SHARE = 0.25
"""Share of the expected force whose sudden loss the heavy lean must survive [-]."""
FORCE_RAMP = 1.2
"""Rise and fall of the desired force and the lean [s]."""
PUSH = 4.8
"""The pushing phase [s]."""
DISTANCE = 0.36
"""The object's near face ahead of the feet's sole centres [m]."""
MAX_PUSH = 0.12
"""Cap of the hands' travel per pushing phase [m]."""
PUSH_END = "cap"
"""The pushing phase ends before the hands reach the cap (:mod:`~mpcpush.control.push_end`)."""
ADAPTIVE_RATE = 100.0
"""The adaptive desired force's ramp [N/s] (``--force adaptive``): 188 N over 1.2 s (157 N/s)
kept the COG on its plan, 125 N over 0.3 s (417 N/s) did not."""
POSE_JOINTS = ("left_shoulder_pitch", "chest_pitch", "left_ankle_pitch")
"""The joints of the pushing pose's torque limits (:class:`~mpcpush.control.pushing_pose.PoseModel`)."""
TORQUE_FROM = 0.1
"""[s]: the peak torque is recorded from then on (the first rows settle the robot on its feet)."""


def lean_into(options: PushOptions, force: float | None) -> PushOptions:
    """``options`` made to lean into the push with the desired force ``force`` [N] (module
    docstring), or with ``None`` the adaptive force (:mod:`mpcpush.control.leaning`: a ramp of
    :data:`ADAPTIVE_RATE` to the lean's :func:`capacity` until the object moves); the object
    distance is :data:`DISTANCE` unless ``options`` gives one."""
    timing = PushingTiming(push=PUSH, transfer=TRANSFER, force_ramp=FORCE_RAMP, min_step=MIN_STEP)
    plan = replace(options.force_plan, release_share=RELEASE_SHARE, measured_travel=True, lean=True,
                   adaptive_rate=0.0 if force is not None else ADAPTIVE_RATE)
    leaning = replace(options, timing=timing, force_plan=plan, push_end=PUSH_END,
                      distance=DISTANCE if options.distance is None else options.distance)
    desired = capacity(leaning)[0] if force is None else force
    return replace(leaning, impedance=ImpedanceParams(desired_force=desired, max_push=MAX_PUSH))


def pose_model(options: PushOptions, hand_z: tuple[float, float] | None = None,
               stagger: tuple[float, float] = (0.0, 0.0)) -> PoseModel:
    """The :class:`~mpcpush.control.pushing_pose.PoseModel` of ``options``' robot and object (the
    joints' torque limits from the robot model's efforts); ``hand_z`` [m] defaults to the push's
    hand height (what the stop-and-push gait applies), ``stagger`` [m] to side-by-side feet."""
    r = options.resolved()
    body, setup = r.body, r.setup()
    arms = typing.cast(ArmReach, body.arms)
    model = body.placo().model
    effort = [float(model.effortLimit[model.joints[model.getJointId(name)].idx_v])
              for name in POSE_JOINTS]
    robot = body.placo()
    chest = float(robot.get_T_world_frame(POSE_JOINTS[1])[2, 3])
    plan = setup.force_plan
    return PoseModel(setup.robot_mass, setup.sole[0], (arms.shoulder[0] - body.mid_x, arms.shoulder[1]),
                     arms.arm_length, chest, (effort[0], effort[1], effort[2]),
                     setup.contact_x - body.mid_x,
                     (setup.hand_height, setup.hand_height) if hand_z is None else hand_z, stagger,
                     margin=plan.margin, release_share=plan.release_share)


def lean_hooks(controller: object, options: PushOptions) -> tuple[PeakTorque, ...]:
    """The ``run_push`` hooks of a leaning controller (the peak joint torque), none otherwise;
    an adaptive one gets its pushing-pose NLP (:func:`pose_model`, solved per cycle)."""
    if not isinstance(controller, LeaningController):
        return ()
    if controller.adaptive:
        controller.pose = PushingPose(pose_model(options))
    return (PeakTorque(start=TORQUE_FROM),)


def lean_summary(controller: object, arrays: Mapping[str, np.ndarray], sole: tuple[float, float],
                 hooks: tuple[object, ...]) -> dict[str, object]:
    """What a leaning push adds to ``summary.json`` (``{"lean": ...}``; nothing for another
    controller), measured from the log ``arrays``: the largest desired force and the mean
    measured hand force while the desired force was within 1 % of it, the capacity, whether the
    object was too heavy (its x travel below ``min_step``: no step) and each limit's use at that
    force: the ZMP (1 - the measured ZMP's smallest margin in the soles in contact over half the
    sole length), the torque (the peak actuator force over its limit, :class:`PeakTorque`) and
    the reach (the hand target's largest x ahead of the feet over the impedance's upper bound);
    the binding limit is the most used one."""
    if not isinstance(controller, LeaningController):
        return {}
    desired = arrays["desired_force"]
    top = float(desired.max())
    at_top = desired >= 0.99 * top
    obj = arrays.get("object_pos")
    travel = 0.0 if obj is None else float(obj[-1, 0] - obj[0, 0])
    margin = loaded_support_margin(arrays, *sole)[at_top]
    feet = 0.5 * (arrays["left_foot"][at_top, 0] + arrays["right_foot"][at_top, 0])
    setup = controller.setup
    upper = setup.hand_reach[1] + controller.lean
    torque = next((h for h in hooks if isinstance(h, PeakTorque)), None)
    use = {"zmp": 1.0 - float(np.nanmin(margin)) / (0.5 * sole[0]) if margin.size else 0.0,
           "torque": torque.ratio()[0] if torque is not None else float("nan"),
           "reach": float(np.max(arrays["hand_target_x"][at_top] - feet)) / upper}
    record = controller.gait_summary(0.0)["lean"]
    assert isinstance(record, dict)
    return {"lean": {**record,
                     "desired_force_max_n": top,
                     "hand_force_at_max_n": float(arrays["hand_force"][at_top, 0].mean()),
                     "object_travel_m": travel,
                     "too_heavy": travel < setup.timing.min_step,
                     "limit_use": use,
                     "peak_torque_joint": torque.ratio()[1] if torque is not None else "",
                     "binding_limit": max(use, key=lambda k: -1.0 if np.isnan(use[k]) else use[k])}}


def capacity(options: PushOptions) -> tuple[float, float]:
    """The largest hand force [N] ``options``' lean carries with the feet side by side, and the
    force it leans for then (:func:`~mpcpush.control.force_plan.planned_force` of an unbounded
    desired force): ``f_xd`` beyond the first is lowered to it (the ZMP is the binding limit)."""
    setup = options.setup()
    plan = setup.force_plan
    balance = ForceBalance(setup.hand_height, setup.robot_mass, plan.margin)
    # the room along x from the middle of side-by-side feet does not depend on their spacing
    support = double_support_polygon((0.0, setup.sole[1]), (0.0, -setup.sole[1]), *setup.sole)
    expected, force = planned_force(np.inf, np.inf, balance, support, np.zeros(2), plan.release_share)
    return force, expected
