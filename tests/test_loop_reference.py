"""The closed loop's fast paths give the log of a plain reference loop, bit for bit.

The reference below is the loop written the straightforward way (as it was before its fast
paths): every array copied out of MuJoCo on its own, the floor reaction summed over the
contacts in Python, the wrist forces one hand at a time, the whole body on numpy arrays with
``np.hstack`` and ``np.linalg.solve``, every IK target set at every step, fresh sole poses,
the DCM logged row by row. A short push and a one-step walk run once through the library and
once with these reference methods patched in; every log channel must be equal (the measured
ZMP to 1e-12 m: the contact loop sums its moment in another order than MuJoCo's sensor).
"""

from __future__ import annotations

import math
from typing import Any

import mujoco
import numpy as np
import placo
import pytest

import mpcpush.loop.closed_loop as harness
import mpcpush.sim.plant as plant_module
from mpcpush.control.feet import TimelineFeet, cubic_blend, min_jerk, sole_pose
from mpcpush.control.interface import FeetTarget
from mpcpush.control.plan_reference import PlanReference
from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.lipm.model import dcm
from mpcpush.loop.closed_loop import HAND_CHANNELS, LOOP_CHANNELS, OBJECT_CHANNELS
from mpcpush.loop.log import RunLog
from mpcpush.sim.measurement import JointCommand, Measurement
from mpcpush.sim.plant import Plant
from mpcpush.sim.sensors import FloorContactSensor, measured_com
from mpcpush.wholebody.anchors import ON_FLOOR, FootAnchors
from mpcpush.wholebody.controller import Command, WholeBody
from mpcpush.wholebody.feedforward import GravityFeedForward

pytestmark = pytest.mark.kernels  # stored data / same-process equality: also run under other kernels

ZMP_TOL = 1e-12
"""[m] the two floor sensors' centres of pressure (tests/test_floor_sensors.py)."""


# --- the plant ------------------------------------------------------------------------------
def ref_measure(self: Plant) -> Measurement:
    model, data, t = self.scene.model, self.scene.data, self.time
    for p in self.perturbations:
        p.impulse(data, t)
    mujoco.mj_step1(model, data)
    com, com_vel = measured_com(model, data, self.jmap.root_body)
    sites, hands = data.site_xpos, self._hands
    force = None
    if self.hand_sensor is not None:
        sensor = self.hand_sensor
        per_hand = np.empty((len(sensor._sites), 3))
        for k, sid in enumerate(sensor._sites):
            adr = sensor._sensors[3 * k]
            per_hand[k] = data.site_xmat[sid].reshape(3, 3) @ data.sensordata[adr:adr + 3] \
                + sensor._weight[k]
        force = per_hand.sum(axis=0)
    zz = float(data.xmat[self.jmap.root_body, 8])
    return Measurement(
        t, com, com_vel, float(data.xpos[self.jmap.root_body, 2]),
        float(np.arccos(min(max(zz, -1.0), 1.0))), sites[self.sole_sites[0]].copy(),
        sites[self.sole_sites[1]].copy(), self._floor, force,
        sites[hands[0]].copy() if hands else None, sites[hands[1]].copy() if hands else None,
        data.xpos[self.object_body].copy() if self.object_body >= 0 else None)


def ref_actuate_joints(self: Plant, command: JointCommand) -> np.ndarray:
    data, jmap = self.scene.data, self.jmap
    q_target = command.q[jmap.pin_q]
    data.ctrl[jmap.mj_actuator] = q_target
    data.qfrc_applied[:] = 0.0
    if command.tau is not None:
        data.qfrc_applied[jmap.mj_dof] = command.tau[jmap.pin_v]
    return q_target


def ref_advance(self: Plant) -> None:
    model, data, t = self.scene.model, self.scene.data, self.time
    bad = mujoco.mjtWarning.mjWARN_BADQACC
    before = int(data.warning[bad].number)
    mujoco.mj_step2(model, data)
    if self.options.control_every > 1:
        mujoco.mj_step(model, data, self.options.control_every - 1)
    if int(data.warning[bad].number) > before:
        self.diverged_at = t
    self._floor = self.contacts.measure(data)


# --- the whole body -------------------------------------------------------------------------
def ref_feedforward(ff: GravityFeedForward, robot: placo.HumanoidRobot, share: float) -> np.ndarray:
    """The feed-forward torques as the weighted minimum-norm solve, written with np.hstack and
    np.linalg.solve (the formula the preallocated one replaced)."""
    g = robot.generalized_gravity()
    jac = [robot.frame_jacobian(f, "local_world_aligned") for f in ff.feet]
    a = np.hstack([j[:, :6].T for j in jac])
    aw = a * np.concatenate([s * ff._metric for s in (share, 1.0 - share)])
    wrench = aw.T @ np.linalg.solve(aw @ a.T, g[:6])
    tau = g - jac[0].T @ wrench[:6] - jac[1].T @ wrench[6:]
    tau[:6] = 0.0
    return tau


def ref_command(self: WholeBody, refs: Any, m: Measurement) -> Command:
    s = refs.feet.left_share
    ml, mr = m.left_sole.tolist(), m.right_sole.tolist()
    pl, pr = refs.feet.left[:2, 3].tolist(), refs.feet.right[:2, 3].tolist()
    drift = np.array([(s * ml[a] + (1 - s) * mr[a]) - (s * pl[a] + (1 - s) * pr[a]) for a in range(2)])
    com_meas = m.com[:2] - drift if self.options.feet_relative else m.com[:2]
    com_cmd = self.stabilizer.command(refs.com, refs.com_vel, com_meas, m.com_vel[:2])
    feet = refs.feet if self.anchors is None else self.anchors.update(refs.feet, m)
    ik = self.ik
    ik.com.target_world = np.array([com_cmd[0], com_cmd[1], self.com_height])
    ik.left_foot.T_world_frame = feet.left
    ik.right_foot.T_world_frame = feet.right
    if refs.hand_weight is not None:
        ik.set_hand_weight(refs.hand_weight)
    for frame, pose in (refs.hands or {}).items():
        ik.set_hand(frame, pose)
    ik.solver.solve(True)
    ik.robot.update_kinematics()
    share = min(max(float(refs.feet.left_share), 0.0), 1.0)
    tau = ref_feedforward(self.feedforward, self.robot, share) if self.options.feedforward else None
    return Command(JointCommand(ik.q, tau), com_cmd, drift)


def ref_anchors(self: FootAnchors, feet: FeetTarget, m: Measurement) -> FeetTarget:
    step = self.dt / self.options.fade
    forces = (m.floor.left_force_z, m.floor.right_force_z)
    soles = (m.left_sole, m.right_sole)
    poses = []
    for i, pose in enumerate((feet.left, feet.right)):
        if pose[2, 3] > ON_FLOOR:
            if self.planted[i]:
                self.planted[i], self.weight[i] = False, 1.0
            self.weight[i] = max(self.weight[i] - step, 0.0)
        elif not self.planted[i] and forces[i] > self.options.touchdown_force:
            self.planted[i], self.weight[i] = True, 0.0
            self.offset[i] = soles[i][:2] - pose[:2, 3]
        elif self.planted[i]:
            self.weight[i] = min(self.weight[i] + step, 1.0)
        w = min_jerk(self.weight[i])
        if w == 0.0:
            poses.append(pose)
            continue
        anchored = pose.copy()
        anchored[:2, 3] += w * self.offset[i]
        poses.append(anchored)
    return FeetTarget(poses[0], poses[1], feet.left_share)


# --- the references -------------------------------------------------------------------------
def ref_feet(self: TimelineFeet, t: float) -> FeetTarget:
    p = self.timeline.phase_at(t)
    s = min(max((t - p.t_begin) / p.duration, 0.0), 1.0)
    (lx, ly), (rx, ry) = p.left, p.right
    lift = {"left": 0.0, "right": 0.0}
    if p.swing is not None and p.landing is not None:
        blend, (gx, gy) = min_jerk(s), p.landing
        if p.swing == "left":
            lx, ly = lx + (gx - lx) * blend, ly + (gy - ly) * blend
        else:
            rx, ry = rx + (gx - rx) * blend, ry + (gy - ry) * blend
        lift[p.swing] = self.step_height * math.sin(math.pi * s) ** 2
        share = 0.0 if p.swing == "left" else 1.0
    else:
        (bx, by), (ex, ey), blend = p.zmp_begin, p.zmp_end, cubic_blend(s)
        zmp = np.array((bx + (ex - bx) * blend, by + (ey - by) * blend))
        axis = np.asarray(p.left, dtype=float) - np.asarray(p.right, dtype=float)
        norm2 = float(axis @ axis)
        share = 0.5 if norm2 < 1e-12 else \
            min(max(float((zmp - np.asarray(p.right)) @ axis / norm2), 0.0), 1.0)
    return FeetTarget(sole_pose(lx, ly, self.z + lift["left"], self.yaw),
                      sole_pose(rx, ry, self.z + lift["right"], self.yaw), share)


def ref_sample(self: PlanReference, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    x = (t - self.t0) / self.dt
    if x >= len(self.com) - 1:
        i, a = len(self.com) - 1, 0.0
    else:
        i = max(math.floor(x), 0)
        a = min(max(x - i, 0.0), 1.0)
    if i == len(self.com) - 1 and t > self.tf:
        return self.com[i].copy(), np.zeros(2), self.zmp[i].copy()
    if a == 0.0:
        return self.com[i].copy(), self.com_vel[i].copy(), self.zmp[i].copy()
    return tuple((1.0 - a) * v[i] + a * v[i + 1] for v in (self.com, self.com_vel, self.zmp))  # type: ignore[return-value]


# --- the loop -------------------------------------------------------------------------------
def ref_run_loop(plant: Plant, controller: Any, body: WholeBody, duration: float,
                 hooks: Any = ()) -> RunLog:
    refs = controller.start()
    plant.reset(body.start(refs))
    log = RunLog(joint_names=list(plant.jmap.names), dt=plant.dt_control)
    shapes = dict(LOOP_CHANNELS, q_target=(len(plant.jmap.names),))
    hands, objects = plant.hand_sensor is not None, plant.object_body >= 0
    shapes |= (HAND_CHANNELS if hands else {}) | (OBJECT_CHANNELS if objects else {})
    log.start(shapes | dict(controller.channels))
    for _ in range(round(duration / plant.dt_control)):
        m = plant.measure()
        refs = controller.step(m)
        cmd = body.command(refs, m)
        q_target = plant.actuate(cmd.joints, m.t)
        plant.advance()
        f, feet = m.floor, refs.feet
        row = [m.t, refs.com, refs.com_vel, refs.zmp, cmd.com_cmd, m.com, m.com_vel,
               dcm(m.com[:2], m.com_vel[:2], body.omega), f.zmp, f.force, f.left_force_z,
               f.right_force_z, feet.left[:3, 3], feet.right[:3, 3], feet.left_share,
               m.left_sole, m.right_sole, cmd.drift, q_target, m.base_tilt]
        row += [m.left_hand, m.right_hand] if hands else []
        row += [m.object_pos] if objects else []
        log.add(*row, *controller.row)
        for hook in hooks:
            hook(plant.time, plant.scene.data)
        if plant.diverged_at is not None or plant.fallen(m) is not None:
            break
    log.sim_time = plant.time
    return log


def patch_reference(monkeypatch: pytest.MonkeyPatch) -> None:
    """Patch the reference methods in (undone after the test)."""
    for cls, name, fn in ((Plant, "measure", ref_measure), (Plant, "_actuate_joints", ref_actuate_joints),
                          (Plant, "advance", ref_advance), (WholeBody, "command", ref_command),
                          (FootAnchors, "update", ref_anchors), (TimelineFeet, "__call__", ref_feet),
                          (PlanReference, "sample", ref_sample)):
        monkeypatch.setattr(cls, name, fn)
    monkeypatch.setattr(plant_module, "floor_sensor", FloorContactSensor)
    monkeypatch.setattr(harness, "run_loop", ref_run_loop)


def assert_same_log(fast: dict[str, np.ndarray], slow: dict[str, np.ndarray]) -> None:
    assert fast.keys() == slow.keys()
    for name in fast:
        if name in ("zmp", "zmp_margin"):
            np.testing.assert_allclose(fast[name], slow[name], rtol=0, atol=ZMP_TOL, err_msg=name)
        else:
            np.testing.assert_array_equal(fast[name], slow[name], err_msg=name)


def test_push_log_is_the_reference_loops(monkeypatch: pytest.MonkeyPatch) -> None:
    """A 2 s push (approach, transfer, pushing): the same log, channel by channel."""
    options = PushOptions(duration=2.0)
    fast = run_push(options).arrays
    patch_reference(monkeypatch)
    slow = run_push(options).arrays
    assert len(fast["t"]) == 1000 and fast["pushing"].max() == 1.0
    assert_same_log(fast, slow)


def test_walk_log_is_the_reference_loops(monkeypatch: pytest.MonkeyPatch) -> None:
    """A one-step walk (double and single supports, landings, anchors): the same log."""
    options = WalkOptions(steps=1, settle=0.0, progress=False, plots=False)
    fast = walk(None, options).log.arrays()
    patch_reference(monkeypatch)
    slow = walk(None, options).log.arrays()
    assert_same_log(fast, slow)
