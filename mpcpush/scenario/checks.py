"""The physical and size checks of a scenario (:mod:`mpcpush.scenario.limits`), before any work.

:func:`check_scenario` records, in a :class:`~mpcpush.scenario.validation.Checker`, every error of a
scenario's fields: ranges with a physical meaning (COG height, gravity, sole size, positions,
speeds, ``dt``), every section at least ``samples_per_section`` periods long, the feet within
reach of each other after every landing, event times inside the plan in force, and the plan's
size (duration, samples, samples planned over all replans), all computed from the timing.
:func:`plan_size` gives those sizes.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from typing import Any

from mpcpush.scenario.limits import LIMITS, Limits
from mpcpush.scenario.types import SIDES, TERMINALS, Footstep, Timing
from mpcpush.scenario.validation import Checker, fmt

Step = tuple[str, "Footstep"]  # (path for messages, footstep)


@dataclass(frozen=True)
class PlanSize:
    """What a scenario's plan costs, known before it starts.

    Attributes:
        duration: the final plan's length [s]. longest: the longest timeline in force [s].
        samples: samples of the returned plan. planned: samples planned in total (the first
            plan, plus from each replan or disturbance to the end of the plan in force).
    """

    duration: float
    longest: float
    samples: int
    planned: int


def check_scenario(c: Checker, sc: Any, limits: Limits = LIMITS) -> None:
    """Record every error of a scenario's fields: a :class:`~mpcpush.scenario.model.Scenario`, or
    the values being parsed, where ``None`` marks a field already reported."""
    L = limits
    dt = None if sc.dt is None else c.number("dt", sc.dt, *L.dt, "s", why="limits.dt")
    for name, rng, unit in (("com_height", L.com_height, "m"), ("gravity", L.gravity, "m/s^2")):
        if getattr(sc, name) is not None:
            c.number(name, getattr(sc, name), *rng, unit, why=f"limits.{name}")
    for path, value in (("foot.length", sc.foot_length), ("foot.width", sc.foot_width)):
        if value is not None:
            c.number(path, value, *L.foot_size, "m", why="limits.foot_size")
    points = {}
    for path, value, bound, unit in (
            ("initial.com", sc.initial_com, L.position, "m"),
            ("initial.zmp", sc.initial_zmp, L.position, "m"),
            ("feet.left", sc.left_foot, L.position, "m"),
            ("feet.right", sc.right_foot, L.position, "m"),
            ("initial.com_vel", sc.initial_com_vel, L.speed, "m/s"),
            ("initial.zmp_vel", sc.initial_zmp_vel, L.speed, "m/s")):
        if value is not None:
            why = "limits.position" if unit == "m" else "limits.speed"
            points[path] = c.vec2(path, value, bound, unit, why)
    if sc.terminal is not None:
        c.choice("terminal", sc.terminal, TERMINALS)
    if sc.zmp_velocity_conditions is not None:
        c.boolean("zmp_velocity_conditions", sc.zmp_velocity_conditions)
    steps_ok = sc.footsteps is not None and _check_steps(c, "footsteps", sc.footsteps, L)
    replans_ok = sc.replans is not None and all(
        [_check_steps(c, f"replans[{k}].footsteps", r.footsteps, L) for k, r in enumerate(sc.replans)])
    for k, d in enumerate(sc.disturbances or ()):
        c.vec2(f"disturbances[{k}].com_vel_delta", d.com_vel_delta, L.speed, "m/s", "limits.speed")
    timing = sc.timing
    timing_ok = isinstance(timing, Timing)
    if timing is not None and not timing_ok:
        c.fail("timing", timing, "expected a Timing")
    if timing_ok and dt is not None:
        need = L.samples_per_section * dt
        for path, d in timing.sections().items():
            if d < need * (1 - 1e-9):
                c.fail(path, d, f"shorter than {L.samples_per_section} dt = {fmt(need)} s (every "
                       f"section needs {L.samples_per_section} samples; limits.samples_per_section)")
            elif not d <= L.max_duration:  # alone: no sum of sections may overflow (1e308)
                c.fail(path, d, f"the plan would last {fmt(d)} s or more; at most "
                       f"{fmt(L.max_duration)} s (limits.max_duration)")
    left, right = points.get("feet.left"), points.get("feet.right")
    if left is None or right is None:
        return
    mid = (0.5 * (left[0] + right[0]), 0.5 * (left[1] + right[1]))
    if _dist(left, right) > L.reach:
        c.fail("feet.right", right, f"{fmt(_dist(left, right))} m from the left foot; at most "
               f"{fmt(L.reach)} m (limits.reach)")
    for path in ("initial.com", "initial.zmp"):
        p = points.get(path)
        if p is not None and _dist(p, mid) > L.reach:
            c.fail(path, p, f"{fmt(_dist(p, mid))} m from the feet; at most {fmt(L.reach)} m "
                   "(limits.reach)")
    if c.ok and steps_ok and replans_ok and timing_ok and sc.disturbances is not None:
        _check_events(c, sc, left, right, L)
        if c.ok:
            _check_size(c, sc, L)


def _check_steps(c: Checker, name: str, steps: Any, L: Limits) -> bool:
    if not isinstance(steps, tuple) or not all(isinstance(s, Footstep) for s in steps):
        c.fail(name, steps, "expected a tuple of Footstep")
        return False
    if not steps:
        c.fail(name, [], "the footstep list is empty")
        return False
    if len(steps) > L.max_footsteps:
        c.fail(name, f"<{len(steps)} footsteps>", f"at most {L.max_footsteps} (limits.max_footsteps)")
        return False
    n = len(c.errors)
    for k, s in enumerate(steps):
        c.choice(f"{name}[{k}].side", s.side, SIDES)
        c.number(f"{name}[{k}].x", s.x, -L.position, L.position, "m", why="limits.position")
        c.number(f"{name}[{k}].y", s.y, -L.position, L.position, "m", why="limits.position")
    return len(c.errors) == n


def _dist(a: Sequence[float], b: Sequence[float]) -> float:
    return math.hypot(a[0] - b[0], a[1] - b[1])


def timelines(sc: Any) -> Iterator[tuple[float, int, int, Any, tuple[Step, ...], int, float]]:
    """Every event in time order (replans before disturbances at one time) as
    ``(t, kind, index, event, steps in force after it, how many had landed, tf after it)``;
    ``kind`` 0 is a replan, 1 a disturbance. Times only, from the timing (no polygons)."""
    timing = sc.timing
    steps: tuple[Step, ...] = tuple((f"footsteps[{k}]", s) for k, s in enumerate(sc.footsteps))
    events = sorted([(r.t, 0, k, r) for k, r in enumerate(sc.replans)]
                    + [(d.t, 1, k, d) for k, d in enumerate(sc.disturbances)], key=lambda e: e[:2])
    for t, kind, k, ev in events:
        landed = len(steps)
        if kind == 0:
            landed = sum(1 for j in range(len(steps)) if timing.landing_time(j) <= t)
            steps = steps[:landed] + tuple((f"replans[{k}].footsteps[{j}]", s)
                                           for j, s in enumerate(ev.footsteps))
        yield t, kind, k, ev, steps, landed, timing.duration(len(steps))


def _check_events(c: Checker, sc: Any, left: tuple[float, float], right: tuple[float, float],
                  L: Limits) -> None:
    """Event times in increasing order and inside the plan in force; each landing within reach."""
    first = tuple((f"footsteps[{k}]", s) for k, s in enumerate(sc.footsteps))
    _check_reach(c, first, left, right, L)
    for key, events, lo in (("replans", sc.replans, 0.0), ("disturbances", sc.disturbances, -1.0)):
        last = lo
        for k, e in enumerate(events):
            t = c.number(f"{key}[{k}].t", e.t, lo=0.0, unit="s")
            if t is not None and not t > last:
                c.fail(f"{key}[{k}].t", t, f"{key} times must increase"
                       + (" and be > 0" if key == "replans" else ""))
            last = t if t is not None else math.inf
    if not c.ok:
        return
    tf = sc.timing.duration(len(first))
    for t, kind, k, _, steps, landed, tf_after in timelines(sc):
        if kind == 0 and not t < tf:
            c.fail(f"replans[{k}].t", t, f"outside the plan (0, {fmt(tf)}) s")
        elif kind == 1 and not t < tf:
            c.fail(f"disturbances[{k}].t", t, f"outside the plan [0, {fmt(tf)}) s")
        if kind == 0:
            _check_reach(c, steps[landed:], *_feet_after(steps[:landed], left, right), L)
        tf = tf_after


def plan_size(sc: Any) -> PlanSize:
    """The sizes of ``sc``'s plan (:class:`PlanSize`), from its timing and events."""
    dt = sc.dt
    tf = sc.timing.duration(len(sc.footsteps))
    longest, planned = tf, tf / dt
    for t, _, _, _, _, _, tf in timelines(sc):
        longest = max(longest, tf)
        planned += max(tf - t, 0.0) / dt
    return PlanSize(tf, longest, math.floor(tf / dt) + 2, math.ceil(planned) + 1)


def _check_size(c: Checker, sc: Any, L: Limits) -> None:
    size = plan_size(sc)
    if size.longest > L.max_duration:
        path, value = _longest_part(sc.timing, len(sc.footsteps))
        c.fail(path, value, f"the plan would last {fmt(size.longest)} s; at most "
               f"{fmt(L.max_duration)} s (limits.max_duration)")
    elif size.samples > L.max_samples:
        c.fail("dt", sc.dt, f"{size.samples} samples over the {fmt(size.duration)} s plan; at most "
               f"{L.max_samples} (limits.max_samples): raise dt or shorten the plan")
    elif size.planned > L.max_planned_samples:
        n = len(sc.replans) + len(sc.disturbances)
        c.fail("replans" if sc.replans else "disturbances", f"<{n} events>",
               f"{size.planned} samples planned over the plan and its replans; at most "
               f"{L.max_planned_samples} (limits.max_planned_samples)")


def _feet_after(steps: Sequence[Step], left: tuple[float, float], right: tuple[float, float]
                ) -> tuple[tuple[float, float], tuple[float, float]]:
    feet = {"left": left, "right": right}
    for _, s in steps:
        feet[s.side] = (s.x, s.y)
    return feet["left"], feet["right"]


def _check_reach(c: Checker, steps: Sequence[Step], left: tuple[float, float],
                 right: tuple[float, float], L: Limits) -> None:
    """Each landing within ``limits.reach`` of the other foot."""
    feet = {"left": left, "right": right}
    for path, s in steps:
        other = feet["right" if s.side == "left" else "left"]
        d = _dist((s.x, s.y), other)
        if d > L.reach:
            c.fail(path, {"side": s.side, "x": s.x, "y": s.y},
                   f"lands {fmt(d)} m from the other foot; at most {fmt(L.reach)} m (limits.reach)")
        feet[s.side] = (s.x, s.y)


def _longest_part(timing: Timing, steps: int) -> tuple[str, Any]:
    """The timing field (or the footstep count) that makes most of a plan's duration."""
    parts = {"timing.final_stop": timing.final_stop, "timing.initial_stop": timing.initial_stop,
             "timing.start": timing.first_double_support,
             "footsteps": steps * (timing.single_support + timing.double_support)}
    path = max(parts, key=lambda k: parts[k])
    if path == "footsteps":
        return path, f"<{steps} footsteps>"
    return path, parts[path]
