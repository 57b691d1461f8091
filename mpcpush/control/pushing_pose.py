"""The pushing pose: the COG lean, hand height and stance that carry a hand force (eq 1), as a
small NLP (casadi + IPOPT), solved per pushing cycle with a warm start.

A static sagittal model of the robot pushing with both hands a horizontal force ``f`` at the
height ``z_h``, its feet at ``x = -s/2`` and ``x = +s/2`` (``s`` the stagger, 0 side by side)
around the support's middle, soles of length ``L``:

- **eq (1)**: the real ZMP is ``p = c - f z_h / (M g)`` for the COG ``c`` (along x from the
  feet's middle); the support is ``[-s/2 - L/2, s/2 + L/2]``;
- **margin**: ``p`` stays ``margin`` inside the support with the full force and with
  ``1 - release_share`` of it (the loss the lean survives, :class:`~mpcpush.control.force_plan.
  ForcePlan`): ``p + k share f <= front - margin``, ``k = z_h / (M g)``;
- **reach**: the palms at the object's face ``x_hand`` stay within ``reach_use`` of the arm
  from the shoulder, which the lean carries forward: ``(x_hand - x_sh - c)^2 + (z_h - z_sh)^2
  <= (reach_use l)^2``;
- **torques** (static, per side; the arms' and legs' own weight left out): shoulder pitch
  ``(f / 2) |z_sh - z_h|``, chest pitch ``f |z_ch - z_h|``, ankle pitch ``M g |p - x_foot| / 2``
  within their limits (the model's ``forcerange``: 80, 200 and 300 N m on the built-in robot).

:meth:`PushingPose.solve` minimises the ZMP's distance from the middle of the margins for a given
``f`` (the pose); :meth:`PushingPose.capacity` maximises ``f`` (the pose's capacity) and names the
binding limit (the constraint with the largest multiplier: ``"zmp"``, ``"torque"`` or
``"reach"``). Both warm-start from the last solution. The loop applies the lean and the force;
the hand height and the stagger are chosen here but the stop-and-push gait keeps the profile's
hand height and side-by-side feet (their bounds are set to those values there).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import GRAVITY


@dataclass(frozen=True)
class PoseModel:
    """The robot's numbers of the pushing pose (lengths [m], mass [kg], torques [N m]).

    Attributes:
        mass: the robot's. sole: sole length. shoulder: shoulder (x, z) at home from the feet's
            middle. arm: shoulder to palm centre, stretched. reach_use: the share of ``arm`` used.
        chest_z: chest pitch joint height. limits: shoulder, chest and ankle pitch torque limits.
        hand_x: the palm centres' x (the object's face) from the feet's middle.
        hand_z: bounds of the hand height. stagger: bounds of the feet's stagger.
        margin: the ZMP's margin inside the support. release_share: see the module docstring.
    """

    mass: float
    sole: float
    shoulder: tuple[float, float]
    arm: float
    chest_z: float
    limits: tuple[float, float, float]
    hand_x: float
    hand_z: tuple[float, float]
    stagger: tuple[float, float] = (0.0, 0.0)
    reach_use: float = 0.95
    margin: float = 0.03
    release_share: float = 0.25

    def __post_init__(self) -> None:
        for name in ("mass", "sole", "arm", "chest_z", "reach_use", "release_share"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ScenarioError(f"pose.{name}", v, "must be > 0")
        if not self.hand_z[0] <= self.hand_z[1] or not self.stagger[0] <= self.stagger[1]:
            raise ScenarioError("pose.bounds", (self.hand_z, self.stagger), "need lower <= upper")


class Pose(NamedTuple):
    """A solved pose: ``force`` [N], COG ``lean`` and ``zmp`` from the feet's middle [m], hand
    height ``hand_z`` [m], ``stagger`` [m], the ZMP's smallest ``margin`` [m], the peak
    ``torque_ratio`` [-] (torque over limit), the ``binding`` limit, IPOPT's ``ok``."""

    force: float
    lean: float
    zmp: float
    hand_z: float
    stagger: float
    margin: float
    torque_ratio: float
    binding: str
    ok: bool


class PushingPose:
    """The NLP of :class:`PoseModel` for a force (:meth:`solve`) or its largest force
    (:meth:`capacity`), each built once and warm-started from its last solution."""

    def __init__(self, model: PoseModel) -> None:
        self.model = model
        self._solvers = {name: self._build(name == "capacity") for name in ("pose", "capacity")}
        self._last: dict[str, np.ndarray] = {}

    def _build(self, maximise: bool) -> tuple[Any, np.ndarray, np.ndarray, list[str]]:
        """(solver, lbg, ubg, the constraints' limit names) of the pose or the capacity NLP;
        variables ``(c, z_h, s, f)``, parameter: the force (ignored by the capacity)."""
        import casadi as ca  # the NLP's start-up (~0.3 s): only for the leaning controller

        mdl, g = self.model, GRAVITY
        x = ca.SX.sym("x", 4)
        c, zh, s, f = x[0], x[1], x[2], x[3]
        force = ca.SX.sym("force")
        k = zh / (mdl.mass * g)
        p = c - k * f
        half = 0.5 * mdl.sole
        front, rear = 0.5 * s + half - mdl.margin, -0.5 * s - half + mdl.margin
        sx, sz = mdl.shoulder
        cons = [
            p - rear,
            front - p,
            front - (p + k * mdl.release_share * f),
            (mdl.reach_use * mdl.arm) ** 2 - (mdl.hand_x - sx - c) ** 2 - (zh - sz) ** 2,
            1.0 - 0.5 * f * ca.fabs(sz - zh) / mdl.limits[0],
            1.0 - f * ca.fabs(mdl.chest_z - zh) / mdl.limits[1],
            1.0 - 0.5 * mdl.mass * g * ca.fmax(ca.fabs(p - 0.5 * s), ca.fabs(p + 0.5 * s)) / mdl.limits[2],
        ]
        names = ["zmp", "zmp", "zmp", "reach", "torque", "torque", "torque"]
        middle = 0.5 * (front + rear) - 0.5 * k * mdl.release_share * f
        objective = -f if maximise else (p - middle) ** 2 + 1e-3 * (zh - mdl.hand_z[1]) ** 2 + 1e-3 * s**2
        solver = ca.nlpsol(
            "pose",
            "ipopt",
            {"x": x, "p": force, "f": objective, "g": ca.vertcat(*cons)},
            {
                "ipopt.print_level": 0,
                "print_time": False,
                "ipopt.sb": "yes",
                "ipopt.warm_start_init_point": "yes",
            },
        )
        n = len(cons)
        return solver, np.zeros(n), np.full(n, np.inf), names

    def _bounds(self, force: float | None) -> tuple[list[float], list[float]]:
        mdl = self.model
        f_lo, f_hi = (0.0, 1e4) if force is None else (force, force)
        return ([-1.0, mdl.hand_z[0], mdl.stagger[0], f_lo], [1.0, mdl.hand_z[1], mdl.stagger[1], f_hi])

    def _run(self, name: str, force: float | None) -> Pose:
        solver, lbg, ubg, names = self._solvers[name]
        lbx, ubx = self._bounds(force)
        mdl = self.model
        start = self._last.get(name)
        if start is None:
            start = np.array([0.0, mdl.hand_z[1], mdl.stagger[0], 0.0 if force is None else force])
        sol = solver(x0=start, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg, p=0.0 if force is None else force)
        ok = bool(solver.stats()["success"])
        x = np.asarray(sol["x"]).ravel()
        self._last[name] = x
        c, zh, s, f = (float(v) for v in x)
        k = zh / (mdl.mass * GRAVITY)
        p = c - k * f
        half = 0.5 * mdl.sole
        margin = min(p + 0.5 * s + half, 0.5 * s + half - p)
        sz = mdl.shoulder[1]
        torques = (
            0.5 * f * abs(sz - zh) / mdl.limits[0],
            f * abs(mdl.chest_z - zh) / mdl.limits[1],
            mdl.mass * GRAVITY * max(abs(p - 0.5 * s), abs(p + 0.5 * s)) / (2 * mdl.limits[2]),
        )
        duals = np.abs(np.asarray(sol["lam_g"]).ravel())
        binding = names[int(np.argmax(duals))] if duals.max() > 1e-9 else "none"
        return Pose(f, c, p, zh, s, margin, max(torques), binding, ok)

    def solve(self, force: float) -> Pose:
        """The pose for the hand force ``force`` [N]: the ZMP nearest the middle of its margins."""
        return self._run("pose", force)

    def capacity(self) -> Pose:
        """The largest force any pose within the limits carries, and its binding limit."""
        return self._run("capacity", None)
