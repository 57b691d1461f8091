"""The hand force inside the plan (eq 1, section by section) and the footstep-placing MPC, on
the ideal LIPM: a continuous push (steps with a force profile) planned by every backend."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from mpcpush.control.balance import ForceBalance, expected_force
from mpcpush.control.steps import StepTiming, step_timeline, walking_steps
from mpcpush.errors import ScenarioError
from mpcpush.lipm.model import LIPMState, hand_force_zmp_shift, omega, zmp_from_cog
from mpcpush.lipm.spline import PiecewisePolynomial
from mpcpush.models import humanoid
from mpcpush.planning.interface import HandForce, PlanningProblem
from mpcpush.scenario.footholds import Footholds
from mpcpush.solvers import get_planner

W = omega(0.744)
HAND, MASS = 0.95, 58.0
LEFT, RIGHT = (0.02, 0.09), (0.02, -0.09)
TOUCHDOWN = 5  # knot index of a touchdown in the walk below (the third step's)


def walk(length: float = 0.12, force: float = 40.0) -> tuple:
    """Six steps of ``length`` from standing, the force profile leaning for ``force`` [N]."""
    tm = StepTiming()
    steps = walking_steps("right", LEFT, RIGHT, [length] * 6, tm, tm.start)
    tl = step_timeline(0.0, LEFT, RIGHT, (0.02, 0.0), steps, tm, humanoid.SOLE_LENGTH,
                       humanoid.SOLE_WIDTH)
    profile = expected_force(tl, force, ForceBalance(HAND, MASS), start=0.0)
    return tl, profile


def problem(tl, profile, hand_force: bool = True, footholds: bool = False) -> PlanningProblem:
    """The walk planned from rest."""
    s = LIPMState.make(0.0, (0.02, 0.0), (0.0, 0.0), (0.02, 0.0))
    return PlanningProblem(s, tl.zmp_reference(), W, 0.01, tl.supports(), "dcm",
                           hand_force=HandForce(profile, HAND, MASS) if hand_force else None,
                           footholds=Footholds.of_timeline(tl) if footholds else None)


def from_touchdown(tl, profile, footholds: bool = True) -> PlanningProblem:
    """The same push replanned at a touchdown from the analytic plan's state there."""
    t1 = float(tl.knots[TOUCHDOWN])
    state = get_planner("analytic").plan(problem(tl, profile)).at(t1)
    ref = tl.zmp_reference().restrict(t1)
    mids = 0.5 * (ref.knots[:-1] + ref.knots[1:])
    idx = np.searchsorted(tl.knots, mids, side="right") - 1
    fh = Footholds.of_timeline(tl).restrict(t1) if footholds else None
    return PlanningProblem(state, ref, W, 0.01, tuple(tl.supports()[i] for i in idx), "dcm",
                           hand_force=HandForce(profile.restrict(t1), HAND, MASS), footholds=fh)


@pytest.fixture(scope="module")
def push() -> tuple:
    return walk()


def test_virtual_reference_is_the_reference_minus_eq1_shift(push) -> None:
    """The virtual ZMP spline equals zmp_ref(t) - eq (1)'s shift of f(t) at 500 times (1e-12 m)."""
    tl, profile = push
    pb = problem(tl, profile)
    t = np.linspace(pb.t0, pb.tf, 500)
    shift = hand_force_zmp_shift(profile(t), HAND, MASS)
    assert np.abs(pb.virtual_zmp_reference()(t) - (pb.zmp_reference(t) - shift)).max() < 1e-12


def test_analytic_pendulum_follows_the_virtual_zmp(push) -> None:
    """After the re-solved first section the analytic COG's ZMP (eq 6) is the virtual ZMP
    (1e-9 m): the COG stays in closed form with the force in the reference."""
    tl, profile = push
    pb = problem(tl, profile)
    plan = get_planner("analytic").plan(pb)
    sel = plan.t > tl.knots[1] + 1e-9
    virtual = pb.virtual_zmp_reference()(plan.t[sel])
    assert np.abs(zmp_from_cog(plan.com[sel], plan.com_acc[sel], W) - virtual).max() < 1e-9


def test_constant_force_equals_its_constant_profile(push) -> None:
    """A constant HandForce and the same force as a profile give the same analytic and lmpc
    COG (1e-9 m)."""
    tl, _ = push
    knots = tl.knots
    flat = PiecewisePolynomial(knots, np.tile([[30.0, -5.0]], (len(knots) - 1, 1, 1)))
    a = problem(tl, flat)
    b = dataclasses.replace(a, hand_force=HandForce((30.0, -5.0), HAND, MASS))
    for name in ("analytic", "lmpc"):
        pa, pb = get_planner(name).plan(a), get_planner(name).plan(b)
        assert np.abs(pa.com - pb.com).max() < 1e-9, name


def test_profile_on_other_knots_is_refused(push) -> None:
    """A force profile whose sections are not the reference's is a ScenarioError naming it."""
    tl, profile = push
    other = PiecewisePolynomial(profile.knots[::2], profile.coeffs[::2])
    with pytest.raises(ScenarioError) as info:
        problem(tl, other)
    assert info.value.field == "hand_force.force"


def test_planners_agree_on_the_continuous_push(push) -> None:
    """analytic, lmpc and nmpc replanned at a touchdown of the same continuous push: COG within
    5 mm of each other; each is >= 3 cm from its plan without the force (it is carried)."""
    tl, profile = push
    pb = from_touchdown(tl, profile, footholds=False)
    free = dataclasses.replace(pb, hand_force=None)
    plans = {n: get_planner(n).plan(pb) for n in ("analytic", "lmpc", "nmpc")}
    for a in plans:
        for b in plans:
            assert np.abs(plans[a].com - plans[b].com).max() < 5e-3, (a, b)
    for n, p in plans.items():
        lean = np.abs(p.com[:, 0] - get_planner(n).plan(free).com[:, 0]).max()
        assert lean > 0.03, n


def test_planned_real_zmp_stays_in_the_support(push) -> None:
    """The analytic plan's real ZMP (virtual minus the shift) is inside every phase's support."""
    tl, profile = push
    plan = get_planner("analytic").plan(problem(tl, profile))
    real = plan.zmp + hand_force_zmp_shift(profile(np.clip(plan.t, 0.0, tl.tf)), HAND, MASS)
    assert tl.zmp_margin(plan.t, real).min() > 0.0


def test_footholds_reproduce_the_reference(push) -> None:
    """offset(t) + weights(t) @ F_nominal is the timeline's ZMP reference (1e-12 m)."""
    tl, _ = push
    fh = Footholds.of_timeline(tl)
    t = np.linspace(tl.t0, tl.tf, 400)
    assert np.abs(fh.reference()(t) - tl.zmp_reference()(t)).max() < 1e-12
    assert len(fh.free(0.0)) == 6


def test_herdt_with_pinned_footsteps_is_the_analytic_plan(push) -> None:
    """herdt with a large footstep weight: footholds at the nominal ones (1e-6 m), COG within
    5 mm of the analytic plan and 1e-6 m of lmpc on the same push."""
    tl, profile = push
    pb = from_touchdown(tl, profile)
    herdt = get_planner("herdt", footstep_weight=1e6).plan(pb)
    fh = pb.footholds
    assert fh is not None
    assert np.abs(herdt.trajectory.landings - fh.positions[fh.free(pb.t0)]).max() < 1e-6
    assert np.abs(herdt.com - get_planner("analytic").plan(pb).com).max() < 5e-3
    assert np.abs(herdt.com - get_planner("lmpc").plan(pb).com).max() < 1e-6


def test_herdt_steps_forward_after_a_push(push) -> None:
    """Kicked forward by 0.25 m/s at a touchdown, herdt lands the next foot >= 5 cm further
    ahead, every footstep within its kinematic limits."""
    tl, profile = push
    pb = from_touchdown(tl, profile)
    kicked = dataclasses.replace(pb, initial=pb.initial.kicked((0.25, 0.0)))
    planner = get_planner("herdt")
    plan = planner.plan(kicked)
    fh = kicked.footholds
    assert fh is not None
    free = fh.free(kicked.t0)
    moved = plan.trajectory.landings - fh.positions[free]
    assert moved[0, 0] > 0.05
    F = fh.positions.copy()
    F[free] = plan.trajectory.landings
    lim = planner.limits
    for j in free:
        dx, dy = F[j] - F[fh.previous[j]]
        assert -lim.back - 1e-6 <= dx <= lim.forward + 1e-6
        assert lim.min_width - 1e-6 <= abs(dy) <= lim.max_width + 1e-6
