"""The planner base class: build (cached per :meth:`Planner.build_key`) apart from solve, and
:meth:`Planner.plan`, the sampled and checked :class:`~mpcpush.planning.interface.Plan`.

Every backend in :mod:`mpcpush.solvers` subclasses :class:`Planner`. Building (matrices,
factorisations, gains: what depends only on the timing and the pendulum) is kept apart from
solving (what depends on the state and the reference), and builds are cached per
:meth:`Planner.build_key`, so a replan with the same timing only solves.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from collections import OrderedDict
from collections.abc import Hashable
from typing import Any, ClassVar

import numpy as np

from mpcpush.lipm.spline import FloatArray
from mpcpush.lipm.trajectory import Trajectory
from mpcpush.planning.checks import check_plan
from mpcpush.planning.interface import Plan, PlanningProblem

KEY_SCALE = 1e9
"""Section durations are rounded to 1 ns (``1 / KEY_SCALE`` s) in build keys: knots placed at
other absolute times give durations that differ in the last bits (3.7 + 0.2 - 3.7 != 0.2),
which must not force a new build at every replan; a build changes by ~omega * 1e-9 relative,
far below every tolerance."""


def durations_key(knots: FloatArray) -> bytes:
    """The section durations of ``knots``, rounded to 1 ns, as a hashable build-key part."""
    d = knots[1:] - knots[:-1]
    d *= KEY_SCALE
    np.rint(d, out=d)
    return d.tobytes()


class Planner(ABC):
    """A COG planner. Subclasses set ``name`` and implement :meth:`build` and :meth:`solve`."""

    name: ClassVar[str]
    description: ClassVar[str] = ""
    cache_size: ClassVar[int] = 16

    def __init__(self) -> None:
        self._cache: OrderedDict[Hashable, Any] = OrderedDict()
        self.build_time = 0.0  # [s] total spent in build() by this planner
        self.solve_time = 0.0  # [s] total spent in solve()
        self.calls = 0

    def build_key(self, problem: PlanningProblem) -> Hashable:
        """What :meth:`build` depends on; the default is the timing and the pendulum."""
        return (durations_key(problem.zmp_reference.knots), problem.omega, problem.dt,
                problem.terminal, problem.zmp_velocity_conditions)

    @abstractmethod
    def build(self, problem: PlanningProblem) -> Any:
        """Prepare what depends only on :meth:`build_key` (matrices, factorisations)."""

    @abstractmethod
    def solve(self, problem: PlanningProblem, built: Any) -> Trajectory:
        """Solve ``problem`` with a prepared ``built``; raise SolverError on failure."""

    def built_for(self, problem: PlanningProblem) -> Any:
        """The cached build for ``problem``, built now if missing."""
        key = self.build_key(problem)
        built = self._cache.get(key)
        if built is None:
            t = time.perf_counter()
            built = self.build(problem)
            self.build_time += time.perf_counter() - t
            self._cache[key] = built
            if len(self._cache) > self.cache_size:
                self._cache.popitem(last=False)
        else:
            self._cache.move_to_end(key)
        return built

    def trajectory(self, problem: PlanningProblem) -> Trajectory:
        """Build (cached) and solve ``problem``."""
        built = self.built_for(problem)
        t = time.perf_counter()
        traj = self.solve(problem, built)
        self.solve_time += time.perf_counter() - t
        self.calls += 1
        return traj

    def plan(self, problem: PlanningProblem) -> Plan:
        """Solve ``problem`` and sample the result into a :class:`Plan`, checked
        (:func:`~mpcpush.planning.checks.check_plan`: a SolverError names a failed check)."""
        result = Plan.from_trajectory(self.name, self.trajectory(problem), problem.zmp_reference,
                                      problem.dt, self.timings())
        check_plan(result, (problem,))
        return result

    def timings(self) -> dict[str, float]:
        """Total build and solve times [s] and the number of solves."""
        return {"build_s": self.build_time, "solve_s": self.solve_time, "calls": float(self.calls)}
