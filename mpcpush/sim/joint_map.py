"""Map configurations and velocities between pinocchio (placo) and MuJoCo, by joint name.

Conventions handled here:

- joint order differs (pinocchio sorts the URDF tree its own way): revolute joints are matched
  by name;
- free-flyer quaternion: pinocchio ``q[3:7]`` is (x, y, z, w), MuJoCo ``qpos[3:7]`` is
  (w, x, y, z);
- free-flyer velocity: pinocchio ``v[0:3]`` is the base linear velocity in the base frame,
  MuJoCo ``qvel[0:3]`` is in the world frame; both give the angular velocity in the base frame.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pinocchio as pin

from mpcpush.errors import ModelError
from mpcpush.models.mjcf import ROOT_JOINT


class JointMapError(ModelError):
    """The pinocchio and MuJoCo models do not have the same joints."""


def _quat_to_matrix_xyzw(quat_xyzw: np.ndarray) -> np.ndarray:
    return pin.Quaternion(np.asarray(quat_xyzw, dtype=float)).toRotationMatrix()


class JointMap:
    """Index maps between a pinocchio free-flyer model and a MuJoCo model with a free joint.

    Attributes:
        names: revolute joint names, in pinocchio order.
        pin_q: pinocchio ``q`` index of each joint in ``names``.
        pin_v: pinocchio ``v`` index of each joint.
        mj_qpos: MuJoCo ``qpos`` address of each joint.
        mj_dof: MuJoCo ``qvel`` / ``qfrc`` address of each joint.
        mj_actuator: MuJoCo actuator index driving each joint (-1 if none).
    """

    def __init__(self, pin_model: pin.Model, mj_model: mujoco.MjModel,
                 free_joint: str = ROOT_JOINT) -> None:
        """Build the maps; raise :class:`JointMapError` naming the joints that differ."""
        pin_names = [pin_model.names[i] for i in range(1, pin_model.njoints)
                     if pin_model.joints[i].nq == 1]
        free = [pin_model.names[i] for i in range(1, pin_model.njoints)
                if pin_model.joints[i].shortname() == "JointModelFreeFlyer"]
        if len(free) != 1 or pin_model.joints[pin_model.getJointId(free[0])].idx_q != 0:
            raise JointMapError(f"pinocchio model needs one free flyer at q[0:7], got {free}")
        mj_hinges = {mj_model.joint(i).name for i in range(mj_model.njnt)
                     if mj_model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE}
        if set(pin_names) != mj_hinges:
            raise JointMapError(
                f"joints only in pinocchio: {sorted(set(pin_names) - mj_hinges)}; "
                f"only in MuJoCo: {sorted(mj_hinges - set(pin_names))}")
        try:
            root = mj_model.joint(free_joint)
        except KeyError as exc:
            raise JointMapError(f"MuJoCo model has no free joint named {free_joint!r}") from exc
        if root.type[0] != mujoco.mjtJoint.mjJNT_FREE:
            raise JointMapError(f"MuJoCo joint {free_joint!r} is not a free joint")
        self.root_qpos = int(root.qposadr[0])
        self.root_dof = int(root.dofadr[0])
        self.root_body = int(root.bodyid[0])
        self.names = pin_names
        self.nq_pin, self.nv_pin = pin_model.nq, pin_model.nv
        self.nq_mj, self.nv_mj = mj_model.nq, mj_model.nv
        self.pin_q = np.array([pin_model.joints[pin_model.getJointId(n)].idx_q
                               for n in pin_names])
        self.pin_v = np.array([pin_model.joints[pin_model.getJointId(n)].idx_v
                               for n in pin_names])
        self.mj_qpos = np.array([mj_model.joint(n).qposadr[0] for n in pin_names])
        self.mj_dof = np.array([mj_model.joint(n).dofadr[0] for n in pin_names])
        act_of_joint = {int(mj_model.actuator_trnid[a, 0]): a for a in range(mj_model.nu)
                        if mj_model.actuator_trntype[a] == mujoco.mjtTrn.mjTRN_JOINT}
        self.mj_actuator = np.array([act_of_joint.get(mj_model.joint(n).id, -1)
                                     for n in pin_names])

    def qpos_from_q(self, q: np.ndarray, qpos: np.ndarray | None = None) -> np.ndarray:
        """MuJoCo ``qpos`` of a pinocchio ``q`` (other MuJoCo joints kept from ``qpos``)."""
        out = np.zeros(self.nq_mj) if qpos is None else np.array(qpos, dtype=float)
        r = self.root_qpos
        out[r:r + 3] = q[0:3]
        out[r + 3] = q[6]
        out[r + 4:r + 7] = q[3:6]
        out[self.mj_qpos] = q[self.pin_q]
        return out

    def q_from_qpos(self, qpos: np.ndarray) -> np.ndarray:
        """Pinocchio ``q`` of a MuJoCo ``qpos``."""
        q = np.zeros(self.nq_pin)
        r = self.root_qpos
        q[0:3] = qpos[r:r + 3]
        q[3:6] = qpos[r + 4:r + 7]
        q[6] = qpos[r + 3]
        q[self.pin_q] = qpos[self.mj_qpos]
        return q

    def v_from_qvel(self, qpos: np.ndarray, qvel: np.ndarray) -> np.ndarray:
        """Pinocchio ``v`` of a MuJoCo ``qvel`` (base linear velocity rotated into the base)."""
        r, d = self.root_qpos, self.root_dof
        quat_xyzw = np.array([qpos[r + 4], qpos[r + 5], qpos[r + 6], qpos[r + 3]])
        v = np.zeros(self.nv_pin)
        v[0:3] = _quat_to_matrix_xyzw(quat_xyzw).T @ qvel[d:d + 3]
        v[3:6] = qvel[d + 3:d + 6]
        v[self.pin_v] = qvel[self.mj_dof]
        return v

    def qvel_from_v(self, q: np.ndarray, v: np.ndarray,
                    qvel: np.ndarray | None = None) -> np.ndarray:
        """MuJoCo ``qvel`` of a pinocchio ``v`` (other MuJoCo dofs kept from ``qvel``)."""
        out = np.zeros(self.nv_mj) if qvel is None else np.array(qvel, dtype=float)
        d = self.root_dof
        out[d:d + 3] = _quat_to_matrix_xyzw(q[3:7]) @ v[0:3]
        out[d + 3:d + 6] = v[3:6]
        out[self.mj_dof] = v[self.pin_v]
        return out
