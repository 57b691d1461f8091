"""Stop-and-push that steers the object to a goal pose or along a path (Figs 2 and 6, turning).

The cycles of :class:`~mpcpush.control.pushing.PushingController` (step without pushing, then
push in double support, replan at the push end), with three changes:

- **Per-hand impedance**: each hand runs eq (4) along the push direction ``u`` with half the
  arm impedance (``m/2``, ``c/2``: both hands together are the paper's eq 3) from its own wrist
  force, towards its own desired force ``f_xd/2 -+ df/2``; the difference ``df`` (right minus
  left) comes from the :class:`~mpcpush.control.steer_path.PathFollower` at every control step
  and turns the object against its floor friction (the torque ``df hand_y``). Both desired
  forces stay >= 0: the robot never pulls. The hands' targets follow the object's face: the
  contact points of each push are on the face as it is at the push start, the palms turn with
  the measured object heading. The push ends when the hands' mean travel reaches the phase's
  push amount (the cap scaled by the follower).
- **Turning footsteps from the object's pose** (:mod:`mpcpush.control.turning`): at each push
  end the next stance is planned in the world from the measured object pose, facing its face
  at the start stand-off, each foot's step limited (:class:`StepLimits`); the support polygons
  of the plan are the rotated soles, eq (1)'s lean acts along ``u`` (eqs 1-2 with the hand
  force rotated into world x and y), and the trunk turns with the feet.
- The push amount logged is the hands' mean travel; the steps are what the object's pose asks.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, replace
from typing import ClassVar

import numpy as np

from mpcpush.control.feet import min_jerk
from mpcpush.control.hands import PALM_FORWARD, hand_pose
from mpcpush.control.impedance import ArmImpedance
from mpcpush.control.interface import References, Replan
from mpcpush.control.pushing import PushingController, PushingSetup, StartPose
from mpcpush.control.steer_path import PathFollower, Pose, SteerCommand, Steering
from mpcpush.control.turning import (
    Foothold,
    TurningCycle,
    YawedFeet,
    heading,
    stance_footholds,
    turning_cycle,
    turning_margins,
    wrap,
    yaw,
)
from mpcpush.lipm.model import LIPMState, hand_force_zmp_shift
from mpcpush.lipm.trajectory import state_at
from mpcpush.planning.planner import Planner
from mpcpush.scenario.types import Side
from mpcpush.sim.measurement import Measurement

__all__ = ["SteeringController", "StepLimits"]


@dataclass(frozen=True)
class StepLimits:
    """The largest step of one foot towards its planned foothold, in the foot's own frame.

    Attributes:
        forward: [m] (backward: ``back``). back: [m]. lateral: either side [m].
        turn: yaw change [deg]. palm_turn: how far the palms turn with the object within one
            push, either way [deg].
    """

    forward: float = 0.22
    back: float = 0.1
    lateral: float = 0.1
    turn: float = 25.0
    palm_turn: float = 20.0

    def clip(self, start: Foothold, goal: Foothold) -> Foothold:
        """``goal`` moved towards ``start`` until the step from ``start`` is within the limits."""
        c, s = math.cos(start.yaw), math.sin(start.yaw)
        dx, dy = goal.x - start.x, goal.y - start.y
        fx, fy = c * dx + s * dy, -s * dx + c * dy
        fx, fy = min(max(fx, -self.back), self.forward), min(max(fy, -self.lateral), self.lateral)
        turn = math.radians(self.turn)
        dyaw = min(max(wrap(goal.yaw - start.yaw), -turn), turn)
        return Foothold(start.x + c * fx - s * fy, start.y + s * fx + c * fy, start.yaw + dyaw)


class SteeringController(PushingController):
    """The stop-and-push cycles steering the object (module docstring)."""

    channels: ClassVar[Mapping[str, tuple[int, ...]]] = {
        **PushingController.channels, "desired_force_lr": (2,), "steer": (3,)}
    """Besides the pushing controller's: the left and right desired forces [N] and the
    follower's cross-track error [m], heading error [rad] and path left [m]."""

    def __init__(self, planner: Planner, setup: PushingSetup, pose: StartPose, dt: float,
                 omega: float, steering: Steering, depth: float,
                 limits: StepLimits | None = None) -> None:
        """Args as :class:`~mpcpush.control.pushing.PushingController`'s, and:
            steering: the goal or the path.
            depth: the object's depth along the push [m] (its centre is ``depth/2`` behind
                the face).
            limits: step limits.
        """
        self.steering, self.depth = steering, depth
        self.limits = StepLimits() if limits is None else limits
        (lx, ly), (rx, ry) = pose.left_foot, pose.right_foot
        self.footholds = (Foothold(lx, ly, 0.0), Foothold(rx, ry, 0.0))
        self.half_width = 0.5 * (ly - ry)
        self.standoff = setup.near_face - 0.5 * (lx + rx)
        self.box: Pose = (setup.near_face + 0.5 * depth, 0.5 * (ly + ry), 0.0)
        imp = setup.impedance
        self.follower = PathFollower(steering.object_path(self.box), steering, imp.desired_force,
                                     imp.max_push)
        half = replace(imp, mass=0.5 * imp.mass, damping=0.5 * imp.damping)
        x0 = setup.contact_x - 0.5 * (lx + rx)
        self.arms = [ArmImpedance(half, dt, x0) for _ in range(2)]
        self.command = SteerCommand(0.0, 1.0, self.follower.path.length, 0.0, 0.0, 0.0)
        self.desired_lr = (0.0, 0.0)
        self.hand_forces: np.ndarray | None = None
        self.cap = imp.max_push
        # per hand: the contact point (x, y) of this cycle's push, the palms' yaw and push frame
        y0 = 0.5 * (ly + ry)
        self.contacts = [np.array([setup.contact_x, y0 + setup.hand_y]),
                         np.array([setup.contact_x, y0 - setup.hand_y])]
        self.frame = (np.array([0.5 * (lx + rx), y0]), 0.0)  # feet middle and heading of the push
        self.previous = (list(self.contacts), 0.0)  # where the hands left the object last
        self.targets = [c.copy() for c in self.contacts]
        self.palm_yaw = 0.0
        super().__init__(planner, setup, pose, dt, omega)

    # --- planning -------------------------------------------------------------------------
    def _new_cycle(self, state: LIPMState, step: float) -> float:
        s = self.setup
        first = not self.cycles
        start = self.footholds
        x, y, yaw = self.box
        u, n = heading(yaw), np.array([-math.sin(yaw), math.cos(yaw)])
        face = np.array([x, y]) - 0.5 * self.depth * u
        command = self.follower(self.box)
        done = command.push_scale <= 0.0 and command.turn == 0.0
        goal = start
        if not first and not done:
            planned = stance_footholds(tuple(face - self.standoff * u), yaw, self.half_width)
            goal = (self.limits.clip(start[0], planned[0]), self.limits.clip(start[1], planned[1]))
        moved = max(math.hypot(g.x - a.x, g.y - a.y) for g, a in zip(goal, start, strict=True))
        turned = max(abs(wrap(g.yaw - a.yaw)) for g, a in zip(goal, start, strict=True))
        stepping = moved >= s.timing.min_step or turned >= math.radians(1.0)
        if not stepping:
            goal = start
        heading_yaw = 0.5 * (goal[0].yaw + goal[1].yaw)
        side: Side = "left" if wrap(heading_yaw - 0.5 * (start[0].yaw + start[1].yaw)) > 0.0 else "right"
        desired = 0.0 if done else s.impedance.desired_force
        lean = 0.0 if done else self.lean
        t0 = state.t + s.approach if first else state.t
        cycle = turning_cycle(t0, start, goal, side, tuple(state.zmp), lean, heading_yaw, desired,
                              s.timing, *s.sole, stepping=stepping)
        solve = self._plan(cycle, state)  # the COG plan, as a straight cycle's; the feet turn:
        self.feet_schedule = self.yawed_feet = YawedFeet(self.timelines[-1], cycle.yaws, s.step_height)
        self.footholds = goal
        middle = 0.5 * (np.array(goal[0].xy) + np.array(goal[1].xy))
        if not first:
            self.previous = ([t.copy() for t in self.targets], self.palm_yaw)
            if stepping:  # the hands go onto the face as it is now
                back = s.palm_reach + s.approach_gap
                self.contacts = [face + s.hand_y * n - back * u, face - s.hand_y * n - back * u]
                self.frame = (middle, heading_yaw)
            else:  # no step: they stay where they pushed to
                self.contacts = [t.copy() for t in self.targets]
        return solve

    def replan(self, t: float) -> Replan:
        """End the pushing phase at ``t`` [s]: plan the next cycle from the measured object
        pose and connect it to the current plan at ``t``."""
        amount = 0.5 * (self.arms[0].travel + self.arms[1].travel)
        self.push_amounts.append(amount)
        old = self.pieces[-1]
        solve = self._new_cycle(state_at(old, t), amount)
        event = Replan.between(old, self.pieces[-1], t, solve, "push end", amount)
        self.replans.append(event)
        return event

    def steps_taken(self, t_end: float) -> list[float]:
        """The step lengths [m] (the first foot's) of the cycles whose push began by ``t_end``."""
        return [c.step_length for c in self.cycles[1:] if c.step_length != 0.0 and c.push_begin <= t_end]

    def gait_summary(self, t_end: float) -> dict[str, object]:
        """The gait and the object's path (what the figures draw)."""
        path = self.follower.path.points
        keep = path[:: max(1, len(path) // 100)]
        return {"gait": "stop-and-push", "steer_path": np.vstack([keep, path[-1:]]).tolist()}

    def planned_margin(self, t_end: float) -> float:
        """The smallest planned ZMP margin [m] of the connected plans up to ``t_end``, against
        the rotated soles (:func:`~mpcpush.control.turning.turning_margins`)."""
        ends = [*self.starts[1:], t_end]
        margins = []
        for c, p, a, b in zip(self.cycles, self.pieces, self.starts, ends, strict=True):
            b = min(b, c.push_end)
            if b > a and isinstance(c, TurningCycle):
                t = np.append(np.arange(a, b, 0.002), b)
                margins.append(float(turning_margins(c, p.evaluate(t).zmp(p.omega), t).min()))
        return min(margins) if margins else float("nan")

    # --- one control step -----------------------------------------------------------------
    def step(self, m: Measurement) -> References:
        """Read the object's pose and the hands' forces, replan if the push has ended, then
        the references."""
        if m.object_pos is not None and m.object_quat is not None:
            heading = float(yaw(np.asarray(m.object_quat)[None])[0])
            self.box = (float(m.object_pos[0]), float(m.object_pos[1]), heading)
        self.hand_forces = m.hand_forces
        if m.t >= self.cycles[-1].push_end:
            self.replan(self.cycles[-1].push_end)
        return self._references(m.t, m.hand_force)

    def _references(self, t: float, force: np.ndarray | None) -> References:
        assert self.reference is not None
        com, com_vel, zmp = self.reference.sample(t)
        feet = self.feet_schedule(t)
        desired, contact = self._hands_step(t, force)
        s = self.setup
        if t < s.approach:
            hands = self.hands(t, s.contact_x)
        else:
            rot = np.array([[math.cos(self.palm_yaw), -math.sin(self.palm_yaw), 0.0],
                            [math.sin(self.palm_yaw), math.cos(self.palm_yaw), 0.0], [0.0, 0.0, 1.0]])
            hands = {f: hand_pose(float(p[0]), float(p[1]), s.hand_height, rot @ PALM_FORWARD)
                     for f, p in zip(("left_hand", "right_hand"), self.targets, strict=True)}
        u = heading(self.frame[1])
        shift = hand_force_zmp_shift(desired, s.hand_height, s.robot_mass)
        expected = (float(zmp[0]) + shift * float(u[0]), float(zmp[1]) + shift * float(u[1]))
        phase = self.feet_schedule.phase_at(t).kind
        stage = 3 if self.cycles[-1].pushing(t) else {"stop": 0, "double": 1, "single": 2}.get(phase, 3)
        mean = 0.5 * (self.arms[0].x + self.arms[1].x)
        c = self.command
        self.row = (force if force is not None else np.zeros(3), desired, expected, mean,
                    float(self._pushing), float(len(self.cycles) - 1), float(stage),
                    self.desired_lr, (c.cross_track, c.heading_error, c.remaining))
        weight = s.free_hand_weight + (s.hand_weight - s.free_hand_weight) * contact
        left, right = self.yawed_feet.yaw_at(t)
        return References(t, com, com_vel, zmp, feet, hands, phase, weight,
                          trunk_yaw=left + 0.5 * wrap(right - left))

    def _start_push(self, middle: np.ndarray, u: np.ndarray) -> None:
        """Start both hands' eq (4) at their contact points, each with its own push cap: the
        phase's push amount (the cap scaled by the follower) minus (left) and plus (right)
        ``hand_y`` times the turn asked, so that the hand that stops first holds the face
        (pushing, never pulling) while the other turns the object about it."""
        s = self.setup
        mean = s.impedance.max_push * self.command.push_scale
        turn = self.command.turn
        inner = max(mean - s.hand_y * abs(turn), 0.0)
        outer = inner + 2.0 * s.hand_y * abs(turn)
        caps = (inner, outer) if turn >= 0.0 else (outer, inner)
        self.cap = 0.5 * (inner + outer)
        lower, upper = s.hand_reach
        for arm, c, cap in zip(self.arms, self.contacts, caps, strict=True):
            x0 = float((c - middle) @ u)
            reach = max(upper + self.lean, x0)
            arm.reset(x0, (min(lower, x0), reach))
            arm.upper = min(arm.x_start + cap, reach)

    def _hands_step(self, t: float, force: np.ndarray | None) -> tuple[float, float]:
        """Move the hand targets for ``t``; returns the total desired force [N] and how much
        the hands are in contact, from 0 (backed off) to 1."""
        s, cycle = self.setup, self.cycles[-1]
        begin = cycle.push_begin + s.timing.transfer
        pushing = force is not None and cycle.pushing(t) and t >= begin
        middle, yaw = self.frame
        u = heading(yaw)
        if pushing and not self._pushing:
            self.command = self.follower(self.box)
            self._start_push(middle, u)
        self._pushing = pushing
        contact = 1.0
        desired = 0.0
        if pushing:
            self.command = self.follower(self.box)
            desired = cycle.desired_force(t)
            full = max(cycle.full_force, 1e-9)
            diff = self.command.difference * desired / full
            self.desired_lr = (0.5 * (desired - diff), 0.5 * (desired + diff))
            forces = (np.zeros((2, 3)) if self.hand_forces is None else self.hand_forces)
            for k, arm in enumerate(self.arms):
                arm.step(float(forces[k][:2] @ u), self.desired_lr[k])
            for k, (arm, c) in enumerate(zip(self.arms, self.contacts, strict=True)):
                self.targets[k] = c + (arm.x - float((c - middle) @ u)) * u
            turn = math.radians(self.limits.palm_turn)
            self.palm_yaw = yaw + min(max(wrap(self.box[2] - yaw), -turn), turn)
        elif cycle.step_length != 0.0 and t < begin:
            self.desired_lr = (0.0, 0.0)
            old, old_yaw = self.previous
            u_old = heading(old_yaw)
            t0 = cycle.timeline.t0
            if t < cycle.push_begin:  # back off, then over to the new contact points
                contact = 1.0 - min_jerk((t - t0) / s.back_off_time)
                move = min_jerk((t - t0 - s.back_off_time) / (cycle.push_begin - t0 - s.back_off_time))
                # on the way, a further back_off_gap back (the object's corner may lie between)
                between = heading(old_yaw + 0.5 * wrap(yaw - old_yaw))
                clear = s.back_off_gap * math.sin(math.pi * move) * between
                for k in range(2):
                    away = old[k] - s.back_off_gap * (1.0 - contact) * u_old
                    new = self.contacts[k] - s.back_off_gap * u
                    self.targets[k] = away + move * (new - away) - clear
                self.palm_yaw = old_yaw + move * wrap(yaw - old_yaw)
            else:  # transfer: onto the object
                contact = min_jerk((t - cycle.push_begin) / s.timing.transfer)
                self.targets = [c - s.back_off_gap * (1.0 - contact) * u for c in self.contacts]
                self.palm_yaw = yaw
        else:
            self.desired_lr = (0.0, 0.0)
        return desired, contact
