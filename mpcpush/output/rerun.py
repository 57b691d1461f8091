"""A run in rerun (https://rerun.io): the robot's bodies, the object, the hand force, the ZMP,
the support polygon, the COG and the plan over the simulated time, written to an ``.rrd`` file
(``mpcpush push/walk --rerun FILE.rrd``; open it with ``rerun FILE.rrd``).

:func:`write_rrd` takes plain arrays: the run's qpos at the video's frame instants (30 per
simulated second, ``t_video``/``qpos_video`` of ``log.npz``) with the scene's model for the
bodies, and the log channels for the rest (:class:`~mpcpush.sim.overlay.RunMarks`, the marks
of the video). Entities, in world coordinates (z up, metres): ``robot/bodies/NAME``
(``Transform3D``), ``robot/skeleton`` (``LineStrips3D`` from each body to its parent),
``object`` (``Boxes3D``), ``forces/hands`` (``Arrows3D``, 5 mm per newton), ``zmp/measured``
and ``zmp/planned`` (``Points3D`` on the floor), ``support`` (``LineStrips3D``), ``com/measured``
and ``com/planned`` (``Points3D``), ``plan/com`` and ``plan/footsteps`` (a walk's whole plan,
static), and the time series ``plots/...`` (``Scalars``). The timeline is ``sim_time``.

Needs the ``rerun`` extra: ``pip install "mpcpush[rerun]"`` (``".[rerun]"`` in a checkout).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.output.video import default_follow
from mpcpush.sim.objects import OBJECT_BODY
from mpcpush.sim.overlay import COLORS, FLOOR_Z, FORCE_SCALE, RunMarks

INSTALL_HINT = 'pip install "mpcpush[rerun]" (or ".[rerun]" in a checkout)'
TIMELINE = "sim_time"
"""The rerun timeline of a run: the simulated time [s]."""


def rerun_module() -> Any:
    """The ``rerun`` package, or a one-line ScenarioError naming the extra to install."""
    try:
        import rerun  # the rerun extra
    except ImportError as exc:
        raise ScenarioError("rerun", None, f"needs rerun-sdk ({exc}): {INSTALL_HINT}") from None
    return rerun


def check_rrd(path: str | Path) -> Path:
    """Before simulating: ``path`` ends in ``.rrd``, its folder exists, rerun is installed."""
    path = Path(path)
    if path.suffix.lower() != ".rrd":
        raise ScenarioError("rerun", str(path), "must end in .rrd (a rerun recording is written)")
    if not path.absolute().parent.is_dir():
        raise ScenarioError("rerun", str(path), "its directory does not exist")
    rerun_module()
    return path


def write_rrd(path: str | Path, model: mujoco.MjModel, t_video: np.ndarray, qpos: np.ndarray,
              log: Mapping[str, np.ndarray], sole: tuple[float, float],
              phases: Sequence[str] = (), plan: Mapping[str, np.ndarray] | None = None,
              name: str = "mpcpush") -> Path:
    """Write the rerun recording of a run to ``path`` and return it.

    Args:
        path: the ``.rrd`` to write.
        model: the scene the run was simulated in.
        t_video, qpos: the run's frame instants (N,) [s] and generalised positions (N, nq).
        log: the run's log channels (``log.npz``).
        sole: sole (length, width) [m] (the support polygon).
        phases: the names of the log's ``phase`` codes (a push's).
        plan: a walk's plan (``plan_com`` (n, 2) [m], ``footsteps`` (k, 2) [m]), logged static.
        name: the recording's application id.
    """
    rr = rerun_module()
    rec = rr.RecordingStream(name)
    rec.log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
    marks = RunMarks(log, sole, phases)
    bodies = _robot_bodies(model)
    names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) or f"body{b}" for b in bodies]
    obj = _object(model)
    com_height = float(np.median(np.asarray(log["com"])[:, 2]))
    if plan is not None:
        if "plan_com" in plan:
            com = np.asarray(plan["plan_com"], dtype=float)
            rec.log("plan/com", rr.LineStrips3D([np.column_stack([com, np.full(len(com), com_height)])],
                                                colors=[COLORS["com"]]), static=True)
        if "footsteps" in plan:
            steps = np.asarray(plan["footsteps"], dtype=float)
            rec.log("plan/footsteps", rr.Points3D(np.column_stack([steps, np.full(len(steps), FLOOR_Z)]),
                                                  radii=0.02), static=True)
    data = mujoco.MjData(model)
    t_log = np.asarray(log["t"], dtype=float)
    for t, row in zip(np.asarray(t_video, dtype=float), np.asarray(qpos, dtype=float), strict=True):
        rec.set_time(TIMELINE, duration=float(t))
        data.qpos[:] = row
        mujoco.mj_kinematics(model, data)
        for body, label in zip(bodies, names, strict=True):
            w, x, y, z = data.xquat[body]
            rec.log(f"robot/bodies/{label}", rr.Transform3D(translation=data.xpos[body],
                                                            quaternion=[x, y, z, w]))
        parents = [(data.xpos[model.body_parentid[b]], data.xpos[b]) for b in bodies
                   if model.body_parentid[b] in bodies]
        rec.log("robot/skeleton", rr.LineStrips3D([np.array(p) for p in parents], radii=0.01))
        if obj is not None:
            body, half = obj
            w, x, y, z = data.xquat[body]
            rec.log("object", rr.Boxes3D(centers=[data.xpos[body]], half_sizes=[half],
                                         quaternions=[[x, y, z, w]]))
        _log_marks(rr, rec, marks.at(float(t)), log, int(np.clip(
            np.searchsorted(t_log, t + 1e-9) - 1, 0, len(t_log) - 1)))
    rec.save(str(path))
    return Path(path)


def _log_marks(rr: Any, rec: Any, marks: Any, log: Mapping[str, np.ndarray], i: int) -> None:
    """The ZMP, support polygon, COG, plan references, hand force and scalars of log row ``i``."""
    if np.all(np.isfinite(marks.zmp)):
        rec.log("zmp/measured", rr.Points3D([[*marks.zmp, FLOOR_Z]], colors=[COLORS["zmp"]], radii=0.02))
    plan_zmp = np.asarray(log["zmp_plan"][i], dtype=float)
    rec.log("zmp/planned", rr.Points3D([[*plan_zmp, FLOOR_Z]], colors=[(150, 0, 0)], radii=0.015))
    if len(marks.support):
        loop = np.vstack([marks.support, marks.support[:1]])
        rec.log("support", rr.LineStrips3D([np.column_stack([loop, np.full(len(loop), FLOOR_Z)])],
                                           colors=[COLORS["support"]]))
    rec.log("com/measured", rr.Points3D([marks.com], colors=[COLORS["com"]], radii=0.03))
    rec.log("com/planned", rr.Points3D([[*np.asarray(log["com_ref"][i], dtype=float), marks.com[2]]],
                                       colors=[(0, 40, 140)], radii=0.02))
    rec.log("plots/com_x", rr.Scalars(float(marks.com[0])))
    if marks.force is not None and marks.origin is not None:
        rec.log("forces/hands", rr.Arrows3D(origins=[marks.origin], vectors=[FORCE_SCALE * marks.force],
                                            colors=[COLORS["force"]]))
        rec.log("plots/hand_force_x", rr.Scalars(float(marks.force[0])))


def _robot_bodies(model: mujoco.MjModel) -> list[int]:
    """The bodies of the robot: those under the free joint's body (the world's first subtree)."""
    follow = default_follow(model)
    if not follow:
        return list(range(1, model.nbody))
    root = follow[0]
    return [b for b in range(1, model.nbody) if model.body_rootid[b] == model.body_rootid[root]]


def _object(model: mujoco.MjModel) -> tuple[int, np.ndarray] | None:
    """The pushed object's body and its box's half sizes [m], if the scene has one."""
    body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, OBJECT_BODY)
    if body < 0:
        return None
    geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == body
             and model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX]
    return (body, np.array(model.geom_size[geoms[0]])) if geoms else None
