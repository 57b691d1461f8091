"""Plans checked before they are returned (mpcpush.planning.checks): every check passes on the bundled
plans and fails, naming itself, on a plan that breaks it."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

import mpcpush
from mpcpush.errors import SolverError
from mpcpush.lipm.trajectory import ConnectedTrajectory
from mpcpush.planning.checks import check_plan
from mpcpush.planning.interface import Plan, PlanningProblem
from mpcpush.planning.scenario_plan import initial_state, problem_at
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.types import Timing


def problem(double_support: float = 0.2, final_stop: float = 1.5) -> PlanningProblem:
    """three_steps with another timing, built below the scenario checks (which refuse sections
    shorter than 4 dt): what a caller of Planner.plan can pass."""
    sc = mpcpush.load_scenario("three_steps")
    timing = Timing(0.6, double_support, final_stop, start=0.8, initial_stop=1.0)
    tl = FootstepTimeline.build(sc.footsteps, timing, sc.left_foot, sc.right_foot, sc.initial_zmp,
                                sc.foot_length, sc.foot_width)
    return problem_at(sc, tl, initial_state(sc))


@pytest.mark.parametrize("example", ["three_steps", "replan_shorter", "disturbed"])
@pytest.mark.parametrize("planner", ["analytic", "preview", "lmpc"])
def test_bundled_plans_pass(example: str, planner: str) -> None:
    """The bundled scenarios plan and pass every check with every fast planner."""
    p = mpcpush.plan(example, planner)
    assert p.status == "solved" and np.all(np.isfinite(p.com))


@pytest.mark.parametrize("ds", [1e-4, 1e-7, 1e-9])
def test_ill_posed_timing_fails_conditioning(ds: float) -> None:
    """A double support of 1e-4..1e-9 s (rcond check passes; |ZMP - ref| was 91 m at 1e-7):
    the analytic plan fails the conditioning check."""
    with pytest.raises(SolverError, match=r"^analytic: check conditioning failed: eq \(7\) sums"):
        mpcpush.get_planner("analytic").plan(problem(double_support=ds))


def test_well_posed_short_section_passes() -> None:
    """A 4 ms double support (4 samples of the 1 kHz minimum dt) is still well conditioned."""
    p = mpcpush.get_planner("analytic").plan(problem(double_support=0.004))
    assert np.abs(p.com[-1] - [0.425, 0.0]).max() < 1e-9


def test_non_finite_fails() -> None:
    """A NaN in the COG fails the finite check."""
    pr = problem()
    p = mpcpush.get_planner("analytic").plan(pr)
    com = p.com.copy()
    com[10, 0] = np.nan
    with pytest.raises(SolverError, match="check finite failed: com has 1 non-finite"):
        check_plan(replace(p, com=com), [pr])


def test_blow_up_fails_magnitude() -> None:
    """A plan 1e5 m away from its inputs fails the magnitude check."""
    pr = problem()
    p = mpcpush.get_planner("preview").plan(pr)
    with pytest.raises(SolverError, match="check magnitude failed: com reaches"):
        check_plan(replace(p, com=p.com + 1e5, zmp=p.zmp + 1e5), [pr])


def test_zmp_off_the_cog_fails_lipm() -> None:
    """A returned ZMP 1 mm off eq (6) fails the LIPM identity check."""
    pr = problem()
    p = mpcpush.get_planner("analytic").plan(pr)
    with pytest.raises(SolverError, match=r"check lipm failed: \|zmp - \(com - com_acc"):
        check_plan(replace(p, zmp=p.zmp + 1e-3), [pr])


def connected(offset: float) -> tuple[Plan, list[PlanningProblem]]:
    """An analytic plan replanned at 2.0 s from its own state with the COG moved by ``offset``."""
    pl = mpcpush.get_planner("analytic")
    first = problem()
    a = pl.trajectory(first)
    sc = mpcpush.load_scenario("three_steps")
    state = mpcpush.planning.scenario_plan.state_at(a, 2.0)
    state = replace(state, com=state.com + offset)
    second = problem_at(sc, FootstepTimeline.from_scenario(sc), state)
    traj = ConnectedTrajectory((a, pl.trajectory(second)))
    return Plan.from_trajectory("analytic", traj, first.zmp_reference, sc.dt, {}), [first, second]  # type: ignore[arg-type]  # omega: a property


def test_connection_passes() -> None:
    """A replan from the executed state connects continuously (COG, velocity, ZMP, ZMP velocity)."""
    p, problems = connected(0.0)
    check_plan(p, problems)


def test_jump_at_connection_fails_continuity() -> None:
    """A replan from a state 1 cm off the executed one fails the continuity check."""
    p, problems = connected(0.01)
    with pytest.raises(SolverError, match=r"check continuity failed: COG jumps by 0\.01 at the "
                                          r"connection t = 2\.0000 s"):
        check_plan(p, problems)


def test_broken_section_fails_continuity() -> None:
    """A closed-form section's P moved by 1 mm breaks COG continuity at its knots, most (1 mm)
    at its end (the homogeneous part leaves eq (6)'s ZMP unchanged: only continuity sees it)."""
    pr = problem()
    p = mpcpush.get_planner("analytic").plan(pr)
    traj = p.trajectory
    P = traj.P.copy()
    P[4] += 1e-3
    bad = replace(traj, P=P)
    tampered = Plan.from_trajectory("analytic", bad, pr.zmp_reference, pr.dt, {})
    # P's term is 1e-3 at the section's end (tau = T), 1e-3 exp(-omega T) at its start
    with pytest.raises(SolverError, match=f"check continuity failed: COG jumps by 0.001 at the "
                       f"knot t = {traj.knots[5]:.4f} s"):
        check_plan(tampered, [pr])


def test_kick_must_match_the_disturbance() -> None:
    """The disturbed plan passes with its kicks, and fails continuity if told there were none."""
    sc = mpcpush.load_scenario("disturbed")
    pl = mpcpush.get_planner("analytic")
    p = mpcpush.plan(sc, pl)
    tl = FootstepTimeline.from_scenario(sc)
    problems = [problem_at(sc, tl, initial_state(sc))]
    for d in sc.disturbances:
        problems.append(problem_at(sc, tl, mpcpush.planning.scenario_plan.state_at(p.trajectory, d.t)))
    with pytest.raises(SolverError, match=r"COG velocity jumps by 0\.05 at the connection t = 2\.2000"):
        check_plan(p, problems)
    check_plan(p, problems, [(d.t, d.com_vel_delta) for d in sc.disturbances])


def test_short_final_stop_fails_terminal() -> None:
    """Preview control with a 50 ms final stop does not come to rest on the final ZMP: the
    terminal check names the condition and the 1 cm bound."""
    with pytest.raises(SolverError, match=r"^preview: check terminal failed: rest terminal "
                                          r"condition: \|x\(tf\) - final ZMP\| = .* > 0\.01 m"):
        mpcpush.get_planner("preview").plan(problem(final_stop=0.05))


def test_failed_check_through_plan_is_a_solver_error() -> None:
    """`mpcpush.plan` raises the check's SolverError (a one-line MpcpushError)."""
    raw = {**mpcpush.load_scenario("three_steps").to_dict()}
    raw["timing"] = {**raw["timing"], "final_stop": 0.05}
    with pytest.raises(SolverError, match="check terminal failed") as info:
        mpcpush.plan(raw, "preview")
    assert "\n" not in str(info.value)


def test_numerics_turn_overflow_and_warnings_into_errors() -> None:
    """Inside planning, an overflow or a RuntimeWarning is a SolverError (never a warning printed
    before the error line); outside, numpy's settings are as they were."""
    import warnings

    from mpcpush.planning.scenario_plan import numerics

    with pytest.raises(SolverError, match=r"^x: numerical failure while planning \(FloatingPointError"):
        with numerics("x"):
            np.exp(np.array([1000.0]))
    with pytest.raises(SolverError, match="RuntimeWarning: ill-conditioned"):
        with numerics("x"):
            warnings.warn("ill-conditioned", RuntimeWarning, stacklevel=1)
    with pytest.warns(RuntimeWarning, match="overflow"):
        np.exp(np.array([1000.0]))
