"""The force-controlled pushing controller of Figs 2 and 6 on the whole-body simulation.

Cycles of :func:`~mpcpush.control.cycle.pushing_cycle` follow each other: a stepping phase
(two steps of the last push amount, no pushing) then a pushing phase (double support, Tp) in
which only the hands move. In ``"force"`` mode the hands follow the arm impedance (eqs 3-4)
driven by the wrist force sensors; the hand travel of the phase, capped at 0.17 m, is the push
amount. When a pushing phase ends the next cycle is built from that push amount and the
selected planner connects its COG trajectory to the current one: from the current plan state
(COG position and velocity, ZMP position and velocity) at the connection time, so the COG and
ZMP commands stay continuous (Section V). While pushing, the pendulum follows a virtual ZMP
leaning forward by eq (1)'s offset for the desired force (:mod:`mpcpush.control.lean`), bounded
inside the toes (:attr:`PushingSetup.lean`), so the hand force does not push the real ZMP out of
the feet.

In ``"position"`` mode (Fig. 1, the baseline) every step has a fixed length, so the cycles are
those of a gait planned in advance, and the hands move by that length in every pushing phase
whatever the force.

:class:`PushController` supplies the three callables of
:meth:`~mpcpush.sim.loop.WholeBodySimulation.run`; it runs one control step (force
measurement, impedance, disturbance, connection) in ``hands(t)``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from mpcpush.control.cycle import PushingCycle, PushingTiming, pushing_cycle
from mpcpush.control.impedance import ArmImpedance, ImpedanceParams
from mpcpush.control.lean import lean_offset
from mpcpush.errors import ScenarioError
from mpcpush.gait import Phase, PhaseTimeline
from mpcpush.lipm import LIPMState, hand_force_zmp_shift
from mpcpush.models import humanoid
from mpcpush.planner import Planner, PlanningProblem
from mpcpush.sim.log import Channels
from mpcpush.sim.loop import FeetTarget, WholeBodySimulation
from mpcpush.sim.pushed import OBJECT_BODY, HandForceSensor, PushedObject
from mpcpush.sim.reference import PlanReference
from mpcpush.sim.walking import TimelineFeet, cubic_blend, min_jerk
from mpcpush.support import double_support_polygon
from mpcpush.trajectory import Trajectory, state_at

PALM_REACH = 0.02
"""Distance from the hand frame (palm centre) to the palm's contact face [m]."""
PALM_FORWARD = np.array([[0.0, 0.0, -1.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0]])
"""Hand orientation with the palm (hand -z) facing forward (+x)."""
ROW_SHAPES: dict[str, tuple[int, ...]] = {
    "ctrl_t": (), "hand_force": (3,), "desired_force": (), "zmp_expected": (2,),
    "hand_target_x": (), "pushing": (), "left_hand": (3,), "right_hand": (3,), "object_pos": (3,),
    "com_plan": (2,), "zmp_plan": (2,), "cycle": (),
}
"""Channels of :attr:`PushController.rows`, one row per control step."""


@dataclass(frozen=True)
class Disturbance:
    """A force holding the object back, ``force`` [N] along -x between ``t0`` and ``t1`` [s]."""

    t0: float
    t1: float
    force: float

    def __post_init__(self) -> None:
        values = (self.t0, self.t1, self.force)
        if not all(math.isfinite(v) for v in values):
            raise ScenarioError("disturb", values, "values must be finite")
        if self.t0 < 0.0 or self.t1 <= self.t0:
            raise ScenarioError("disturb", values, "needs 0 <= T0 < T1 [s]")
        if self.force < 0.0:
            raise ScenarioError("disturb", values, "FORCE holds the object back: it must be >= 0 N")

    def at(self, t: float) -> float:
        return -self.force if self.t0 <= t < self.t1 else 0.0


@dataclass(frozen=True)
class PushingSetup:
    """What the controller needs besides the simulation and the planner.

    Attributes:
        obj: the pushed object.
        mode: ``"force"`` (impedance, steps = push amounts) or ``"position"`` (fixed steps).
        impedance: eqs 3-4 parameters (``f_xd``, cap).
        timing: cycle durations (Tp, Ts).
        hand_height: palm centre height [m]. hand_y: lateral palm offset from the feet [m].
        approach: time to bring the palms onto the object before the first push [s].
        position_step: step length and hand travel of the position baseline [m].
        plan_dt: control period given to the planners [s].
        disturbance: optional force holding the object back.
        step_height: swing-foot apex [m].
        approach_gap: gap left between the palms and the object after the approach [m].
        terminal: terminal condition of each cycle's plan (``"dcm"``: converges after the
            push end without the ZMP bump that ``"rest"`` needs in the short final ramp).
        lean_margin: distance the planned lean keeps from the toes [m] (see :attr:`lean`).
    """

    obj: PushedObject
    mode: str = "force"
    impedance: ImpedanceParams = field(default_factory=ImpedanceParams)
    timing: PushingTiming = field(default_factory=PushingTiming)
    hand_height: float = 0.95
    hand_y: float = 0.2
    approach: float = 1.0
    position_step: float = 0.17
    plan_dt: float = 0.01
    disturbance: Disturbance | None = None
    step_height: float = 0.05
    approach_gap: float = 0.0
    terminal: str = "dcm"
    lean_margin: float = 0.03

    @property
    def lean(self) -> float:
        """Forward COG shift while pushing [m]: eq (1)'s offset for ``f_xd``, at most
        ``lean_margin`` inside the toes, so that the ZMP stays in the feet for any hand force
        between 0 (the object slid away from the palms stopped at the push cap) and ``f_xd``
        (an object that does not move): with f_xd = 70 N at 0.95 m, eq (1) asks 0.117 m, the
        sole reaches 0.11 m ahead of the feet's middle; 0.08 m leaves the ZMP in
        [-0.037, 0.08] m."""
        mass = humanoid.humanoid_description().total_mass()
        full = lean_offset(self.impedance.desired_force, self.hand_height, mass)
        return min(full, 0.5 * humanoid.SOLE_LENGTH - self.lean_margin)


@dataclass(frozen=True)
class Connection:
    """One replan: time [s], planner wall time [s], push amount [m], command jumps at ``t``."""

    t: float
    solve_time: float
    push_amount: float
    jump_com: float
    jump_com_vel: float
    jump_zmp: float


def _hand_pose(x: float, y: float, z: float, rotation: np.ndarray = PALM_FORWARD) -> np.ndarray:
    pose = np.eye(4)
    pose[:3, :3] = rotation
    pose[:3, 3] = (x, y, z)
    return pose


class PushController:
    """COG, feet and hand references of the push/step cycles, replanned at each push end."""

    def __init__(self, sim: WholeBodySimulation, planner: Planner, setup: PushingSetup) -> None:
        self.sim, self.planner, self.setup = sim, planner, setup
        robot = sim.robot
        self.mass = humanoid.humanoid_description().total_mass()
        self.lean = setup.lean
        left, right = robot.get_T_world_left(), robot.get_T_world_right()
        self.feet_xy = ((float(left[0, 3]), float(left[1, 3])), (float(right[0, 3]), float(right[1, 3])))
        com0 = robot.com_world()[:2].copy()
        self.com0 = com0
        self.start = {f: robot.get_T_world_frame(f).copy() for f in humanoid.HAND_FRAMES}
        self.x_contact = setup.obj.near_face - PALM_REACH - setup.approach_gap
        self.impedance = ArmImpedance(setup.impedance, sim.dt_control, self.x_contact)
        self.hand_x = self.x_contact
        self.object_body = sim.scene.body_id(OBJECT_BODY)
        self.sensor = HandForceSensor(sim.scene.model)
        self.hand_sites = [sim.scene.site_id(f) for f in humanoid.HAND_FRAMES]
        self.pieces: list[Trajectory] = []
        self.reference: PlanReference | None = None  # the last piece on the control grid
        self.cycles: list[PushingCycle] = []
        self.connections: list[Connection] = []
        self.push_amounts: list[float] = []
        self.rows = Channels(ROW_SHAPES, capacity=round(10.0 / sim.dt_control))
        # per hand: start position, lateral goal, and the slerp to PALM_FORWARD as its first
        # rotation and rotation vector (what Slerp([0, 1], ...)(blend) composes, without its
        # per-call overhead: the same scipy operations, the same bits)
        self._hands: list[tuple[str, list[float], float, Rotation, np.ndarray]] = []
        for f in humanoid.HAND_FRAMES:
            slerp = Slerp([0.0, 1.0], Rotation.from_matrix([self.start[f][:3, :3], PALM_FORWARD]))
            y = setup.hand_y if f.startswith("left") else -setup.hand_y
            self._hands.append((f, self.start[f][:3, 3].tolist(), y, slerp.rotations[0],
                                slerp.rotvecs[0]))
        self._palm_pose = _hand_pose(0.0, 0.0, 0.0)
        self._new_cycle(LIPMState.make(0.0, com0, (0.0, 0.0), com0, (0.0, 0.0)), 0.0)
        self._pushing = False

    # --- planning -------------------------------------------------------------------------
    def _new_cycle(self, state: LIPMState, step: float) -> None:
        """Build the next cycle from ``state`` with step ``step`` and plan its COG."""
        s = self.setup
        first = not self.cycles
        left, right = self.feet_xy if first else (self.cycles[-1].left, self.cycles[-1].right)
        t0 = state.t + s.approach if first else state.t
        cycle = pushing_cycle(t0, left, right, tuple(state.zmp), step, self.lean,
                              s.impedance.desired_force, s.timing, humanoid.SOLE_LENGTH,
                              humanoid.SOLE_WIDTH)
        timeline = cycle.timeline
        if first:  # standing while the palms reach the object: the first connection has time
            size = (humanoid.SOLE_LENGTH, humanoid.SOLE_WIDTH)
            zmp = (float(state.zmp[0]), float(state.zmp[1]))
            stand = Phase("double", state.t, t0, left, right, zmp, zmp,
                          double_support_polygon(left, right, *size))
            timeline = PhaseTimeline((stand, *timeline.phases), *size)
        problem = PlanningProblem(initial=state, zmp_reference=timeline.zmp_reference(),
                                  omega=self.sim.omega, dt=s.plan_dt,
                                  supports=timeline.supports(), terminal=s.terminal)
        wall = time.perf_counter()
        piece = self.planner.trajectory(problem)
        solve = time.perf_counter() - wall
        if self.pieces:
            old = self.pieces[-1].evaluate(state.t)
            new = piece.evaluate(state.t)
            w = self.sim.omega
            jumps = [float(np.abs(getattr(old, k) - getattr(new, k)).max()) for k in ("com", "com_vel")]
            jz = float(np.abs(old.zmp(w) - new.zmp(w)).max())
            self.connections.append(Connection(state.t, solve, step, *jumps, jz))
        self.pieces.append(piece)
        self.reference = PlanReference(piece, self.sim.dt_control)
        self.cycles.append(cycle)
        self.feet_schedule = TimelineFeet(timeline, s.step_height)

    def _end_push(self, t: float) -> None:
        s = self.setup
        amount = self.impedance.travel if s.mode == "force" else s.position_step
        self.push_amounts.append(amount)
        self._new_cycle(state_at(self.pieces[-1], t), amount)

    # --- the three references of the simulation loop -----------------------------------
    def com_ref(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        cycle = self.cycles[-1]
        if t >= cycle.push_end:
            self._end_push(cycle.push_end)
        return self.reference(t)

    def feet(self, t: float) -> FeetTarget:
        return self.feet_schedule(t)

    def hands(self, t: float) -> dict[str, np.ndarray]:
        """One control step: hand force, impedance (eq 4), disturbance; the hand targets."""
        s, data = self.setup, self.sim.scene.data
        force = self.sensor.measure(data)
        cycle = self.cycles[-1]
        if s.disturbance is not None:
            data.xfrc_applied[self.object_body, 0] = s.disturbance.at(t)
        pushing = cycle.pushing(t) and t >= cycle.push_begin + s.timing.transfer
        desired = cycle.desired_force(t) if pushing else 0.0
        if pushing and not self._pushing:
            self.impedance.reset(self.hand_x)
        self._pushing = pushing
        if pushing:
            if s.mode == "force":
                self.hand_x = self.impedance.step(float(force[0]), desired)
            else:
                begin = cycle.push_begin + s.timing.transfer
                span = cycle.push_end - s.timing.force_ramp - begin
                self.hand_x = self.impedance.x_start + s.position_step * cubic_blend((t - begin) / span)
        targets = {}
        blend = min_jerk(t / s.approach) if t < s.approach else 1.0
        for frame, start, y, rot0, rotvec in self._hands:
            goal = (self.hand_x, y, s.hand_height)
            pos = [a + (b - a) * blend for a, b in zip(start, goal, strict=True)]
            if blend < 1.0:
                pose = _hand_pose(*pos, rotation=(rot0 * Rotation.from_rotvec(rotvec * blend)).as_matrix())
            else:
                pose = self._palm_pose.copy()
                pose[:3, 3] = pos
            targets[frame] = pose
        self._record(t, force, desired)
        return targets

    def _record(self, t: float, force: np.ndarray, desired: float) -> None:
        data = self.sim.scene.data
        com_plan, _ = self.reference(t)
        zmp_plan = self.reference.planned_zmp(t)
        shift = hand_force_zmp_shift(desired, self.setup.hand_height, self.mass)
        expected = (float(zmp_plan[0]) + shift, float(zmp_plan[1]) + 0.0)
        self.rows.add(t, force, desired, expected, self.hand_x, float(self._pushing),
                      data.site_xpos[self.hand_sites[0]], data.site_xpos[self.hand_sites[1]],
                      data.xpos[self.object_body], com_plan, zmp_plan, float(len(self.cycles) - 1))

    def arrays(self) -> dict[str, np.ndarray]:
        return self.rows.arrays()

