"""The planner interface: a :class:`PlanningProblem` in, a :class:`Plan` out (the same types
for every planner of :mod:`mpcpush.solvers`; their base class is
:class:`~mpcpush.planning.planner.Planner`), and the :class:`HandForce` of eq (1).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from mpcpush.errors import ScenarioError
from mpcpush.files import write_npz_file
from mpcpush.lipm.model import GRAVITY, LIPMState, hand_force_zmp_shift
from mpcpush.lipm.spline import FloatArray, PiecewisePolynomial
from mpcpush.lipm.support import SupportPolygon
from mpcpush.lipm.trajectory import Trajectory, state_at
from mpcpush.scenario.footholds import Footholds
from mpcpush.scenario.types import TERMINALS


@dataclass(frozen=True)
class HandForce:
    """A horizontal hand force at height ``height`` [m] above the ZMP plane (eq 1).

    ``force`` [N] is the paper's ``f``: the sum over both hands of the force the hands apply
    to the object (x > 0 while pushing forward), either constant, ``(fx, fy)``, or a profile
    over time, a 2-D :class:`~mpcpush.lipm.spline.PiecewisePolynomial` on the sections of the ZMP
    reference (the force expected in each section; held at its end values outside its span).
    Eq (1) shifts the ZMP by ``-(height / (M g)) * force``, i.e. backward while pushing;
    ``mass`` [kg] is the robot's.
    """

    force: tuple[float, float] | PiecewisePolynomial
    height: float
    mass: float

    def __post_init__(self) -> None:
        f = self.force
        if isinstance(f, PiecewisePolynomial):
            if f.dim != 2:
                raise ScenarioError("hand_force.force", f"{f.dim}-D spline", "expected a 2-D (x, y) profile")
            if not np.all(np.isfinite(f.coeffs)):
                raise ScenarioError("hand_force.force", "profile", "coefficients must be finite")
        else:
            for k, v in enumerate(f):
                if not math.isfinite(v):
                    raise ScenarioError(f"hand_force.force[{k}]", v, "must be finite")
        if not (math.isfinite(self.height) and self.height > 0):
            raise ScenarioError("hand_force.height", self.height, "must be > 0 m")
        if not (math.isfinite(self.mass) and self.mass > 0):
            raise ScenarioError("hand_force.mass", self.mass, "must be > 0 kg")

    @property
    def profile(self) -> PiecewisePolynomial | None:
        """The force over time, ``None`` for a constant force."""
        return self.force if isinstance(self.force, PiecewisePolynomial) else None

    def at(self, t: ArrayLike) -> FloatArray:
        """The force [N] at times ``t`` [s], shape ``(..., 2)`` (a profile is held at its ends)."""
        t = np.asarray(t, dtype=float)
        f = self.force
        if isinstance(f, PiecewisePolynomial):
            return f(np.clip(t, f.t0, f.tf))
        return np.broadcast_to(np.asarray(f, dtype=float), (*t.shape, 2))

    def zmp_shift(self, gravity: float = GRAVITY, t: ArrayLike | None = None) -> FloatArray:
        """ZMP displacement caused by the force, eq (1) [m]
        (:func:`~mpcpush.lipm.model.hand_force_zmp_shift`): shape (2,) for a constant force, or
        ``(..., 2)`` at times ``t`` [s] (needed for a profile)."""
        if t is None:
            if self.profile is not None:
                raise ValueError("HandForce.zmp_shift: a force profile needs the times t")
            force = np.asarray(self.force, dtype=float)
        else:
            force = self.at(t)
        return hand_force_zmp_shift(force, self.height, self.mass, gravity)

    def shift_coefficients(self, knots: FloatArray, gravity: float = GRAVITY) -> FloatArray:
        """Eq (1)'s shift as spline coefficients on the sections ``knots`` (the profile's own),
        shape ``(m, degree + 1, 2)``: the shift is linear in the force."""
        f = self.profile
        if f is None:
            c = np.zeros((len(knots) - 1, 1, 2))
            c[:, 0] = self.zmp_shift(gravity)
            return c
        return hand_force_zmp_shift(f.coeffs, self.height, self.mass, gravity)


@dataclass(frozen=True)
class PlanningProblem:
    """One planning call: from ``initial`` at ``t0``, realise ``zmp_reference`` to its end.

    Attributes:
        initial: LIPM state at ``t0 = zmp_reference.t0`` (COG, ZMP and velocities).
        zmp_reference: reference ZMP spline (eq 5), 2-D, on ``[t0, tf]``.
        omega: LIPM rate [1/s].
        dt: sampling period of the output and control period of receding-horizon planners [s].
        supports: support polygon of each reference section (constraints, margins), optional.
        terminal: terminal condition, ``"position"`` (eq 13), ``"dcm"`` or ``"rest"``.
        zmp_velocity_conditions: also match ZMP velocity at both ends of the re-solved section.
        gravity: [m/s^2], for the hand-force term.
        hand_force: the hand force expected over the plan (eq 1), constant or a profile on
            the reference's sections, else ``None``. ``zmp_reference`` and ``supports`` are
            then those of the *real* ZMP (eq 1), and the pendulum of eq (6) follows the
            :meth:`virtual_zmp_reference`; ``initial.zmp`` is always the pendulum's (eq 6).
        footholds: the footstep positions behind ``zmp_reference`` as variables of it, for
            planners that move footsteps (``herdt``); the others ignore it.
    """

    initial: LIPMState
    zmp_reference: PiecewisePolynomial
    omega: float
    dt: float
    supports: tuple[SupportPolygon, ...] | None = None
    terminal: str = "rest"
    zmp_velocity_conditions: bool = True
    gravity: float = GRAVITY
    hand_force: HandForce | None = None
    footholds: Footholds | None = None

    def __post_init__(self) -> None:
        ref = self.zmp_reference
        if ref.dim != 2:
            raise ScenarioError("zmp_reference.dim", ref.dim, "expected a 2-D (x, y) spline")
        if not (math.isfinite(self.omega) and self.omega > 0):
            raise ScenarioError("omega", self.omega, "must be > 0 1/s")
        if not (math.isfinite(self.dt) and self.dt > 0):
            raise ScenarioError("dt", self.dt, "must be > 0 s")
        if abs(self.initial.t - ref.t0) > 1e-9:
            raise ScenarioError("initial.t", self.initial.t, f"must equal the reference start {ref.t0}")
        if self.terminal not in TERMINALS:
            raise ScenarioError("terminal", self.terminal, f"expected one of {list(TERMINALS)}")
        if self.supports is not None and len(self.supports) != ref.sections:
            raise ScenarioError("supports", len(self.supports), f"need one per section ({ref.sections})")
        profile = None if self.hand_force is None else self.hand_force.profile
        if profile is not None and (profile.sections != ref.sections
                                    or np.abs(profile.knots - ref.knots).max() > 1e-9):
            raise ScenarioError("hand_force.force", f"{profile.sections} sections",
                                f"a force profile must have the ZMP reference's knots "
                                f"({ref.sections} sections from {ref.t0:g} s)")
        fh = self.footholds
        if fh is not None and (fh.weights.sections != ref.sections
                               or np.abs(fh.weights.knots - ref.knots).max() > 1e-9):
            raise ScenarioError("footholds", f"{fh.weights.sections} sections",
                                f"must be on the ZMP reference's knots ({ref.sections} sections)")

    @property
    def t0(self) -> float:
        """Start of the ZMP reference [s]."""
        return self.zmp_reference.t0

    @property
    def tf(self) -> float:
        """End of the ZMP reference [s]."""
        return self.zmp_reference.tf

    @property
    def final_zmp(self) -> FloatArray:
        """The reference ZMP at the end [m]."""
        return self.zmp_reference(self.tf)

    def virtual_zmp_reference(self) -> PiecewisePolynomial:
        """The ZMP the pendulum (eq 6) must follow so that the real ZMP, shifted by the hand
        force (eq 1), follows :attr:`zmp_reference`: the reference minus eq (1)'s shift, section
        by section (a spline again, so the COG stays in closed form); the reference itself
        without a hand force."""
        ref = self.zmp_reference
        if self.hand_force is None:
            return ref
        shift = self.hand_force.shift_coefficients(ref.knots, self.gravity)
        degree = max(ref.degree, shift.shape[1] - 1)
        coeffs = np.zeros((ref.sections, degree + 1, 2))
        coeffs[:, : ref.degree + 1] = ref.coeffs
        coeffs[:, : shift.shape[1]] -= shift
        return PiecewisePolynomial(ref.knots.copy(), coeffs)

    @property
    def virtual_final_zmp(self) -> FloatArray:
        """Where the pendulum's ZMP ends: :attr:`final_zmp` minus eq (1)'s shift at tf [m]."""
        if self.hand_force is None:
            return self.final_zmp
        return self.final_zmp - self.hand_force.zmp_shift(self.gravity, self.tf)


@dataclass(frozen=True)
class Plan:
    """A planner's result, sampled every ``dt``; the same type from every planner.

    Attributes:
        planner: registry name of the planner that made it.
        status: ``"solved"`` (failures raise instead of returning).
        t: (N,) [s]. com, com_vel, com_acc: (N, 2) [m, m/s, m/s^2].
        zmp: (N, 2) the ZMP of the COG by eq (6) [m]. zmp_ref: (N, 2) the reference [m].
        knots: section boundaries and connection times [s].
        events: replan and disturbance times [s].
        timings: ``build_s``, ``solve_s`` (totals), ``calls``.
        zmp_margin: (N,) signed distance of ``zmp`` to the support polygon [m], if known.
        trajectory: the evaluable COG trajectory (``plan.at(t)``).
    """

    planner: str
    status: str
    t: FloatArray
    com: FloatArray
    com_vel: FloatArray
    com_acc: FloatArray
    zmp: FloatArray
    zmp_ref: FloatArray
    knots: FloatArray
    omega: float
    trajectory: Trajectory = field(repr=False)
    events: tuple[float, ...] = ()
    timings: Mapping[str, float] = field(default_factory=dict)
    zmp_margin: FloatArray | None = None

    @classmethod
    def from_trajectory(cls, planner: str, traj: Trajectory, zmp_ref: PiecewisePolynomial,
                        dt: float, timings: Mapping[str, float],
                        events: tuple[float, ...] = ()) -> Plan:
        """The plan of ``traj`` sampled every ``dt`` from its start to its end (the end included)."""
        n = math.floor((traj.tf - traj.t0) / dt + 1e-9)
        t = traj.t0 + dt * np.arange(n + 1, dtype=float)
        if t[-1] < traj.tf - 1e-9:
            t = np.append(t, traj.tf)
        s = traj.evaluate(t)
        return cls(planner, "solved", t, s.com, s.com_vel, s.com_acc, s.zmp(traj.omega),
                   zmp_ref(t), traj.knots, traj.omega, traj, events, dict(timings))

    def at(self, t: float) -> LIPMState:
        """The planned LIPM state at time ``t``."""
        return state_at(self.trajectory, t)

    def arrays(self) -> dict[str, FloatArray]:
        """The sampled arrays by name (those of :meth:`save`)."""
        out = {"t": self.t, "com": self.com, "com_vel": self.com_vel, "com_acc": self.com_acc,
               "zmp": self.zmp, "zmp_ref": self.zmp_ref, "knots": self.knots,
               "events": np.asarray(self.events, dtype=float)}
        if self.zmp_margin is not None:
            out["zmp_margin"] = self.zmp_margin
        return out

    def save(self, path: str | Path) -> Path:
        """Write the arrays (plus planner name and omega) to an ``.npz`` at exactly ``path``,
        atomically (:func:`mpcpush.files.write_npz_file`)."""
        return write_npz_file(path, {"planner": self.planner, "omega": self.omega, **self.arrays()})
