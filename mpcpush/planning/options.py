"""Checks of a planner's options before any solve: the names of ``compare`` and the sizes a
planner instance will work with (its horizons and constraint points held within
:mod:`mpcpush.scenario.limits`). The types of a planner's constructor options are checked by
:func:`mpcpush.scenario.validation.check_option_types`, below the planners (``get_planner``
calls it).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import fields, is_dataclass
from typing import Any

from mpcpush.errors import ScenarioError
from mpcpush.scenario.limits import LIMITS, Limits
from mpcpush.scenario.validation import Checker, fmt, is_list, show_list
from mpcpush.solvers import planner_class


def check_planner_names(names: Any, field: str = "planners") -> list[str]:
    """A non-empty list of registered, available planner names, none twice (the names of
    ``compare``); a ScenarioError names ``field`` otherwise."""
    if isinstance(names, str) or not is_list(names) or not names:
        raise ScenarioError(field, names, "expected a non-empty list of planner names")
    bad = [n for n in names if not isinstance(n, str) or not n.strip()]
    if bad:
        raise ScenarioError(field, list(names), f"{show_list(bad)}: not a planner name")
    twice = sorted({n for n in names if list(names).count(n) > 1})
    if twice:
        raise ScenarioError(field, list(names), f"{', '.join(twice)} listed twice")
    for name in names:
        planner_class(name)  # PlannerNotFound for an unknown or unavailable name
    return list(names)


def check_planner(pl: Any, dt: float, samples: int, planned_samples: int,
                  limits: Limits = LIMITS) -> None:
    """The sizes a planner instance will work with on a plan of ``samples`` samples of ``dt``
    (``planned_samples`` over all replans): horizons, constraint points, integer options of its
    ``options`` dataclass. One ScenarioError names every bad ``planner.option``."""
    c = Checker(f"{pl.name}.")
    opts: Any = getattr(pl, "options", None)
    if is_dataclass(opts) and not isinstance(opts, type):
        for f in fields(opts):
            value = getattr(opts, f.name)
            if isinstance(f.default, int) and not isinstance(f.default, bool):
                c.integer(f.name, value, lo=1)
            elif f.name.endswith("_weight") and isinstance(value, numbers.Real) and value != 0:
                c.number(f.name, value, *limits.weight)
        horizon = getattr(opts, "horizon", None)
        if isinstance(horizon, numbers.Real) and float(horizon) > limits.max_horizon:
            c.fail("horizon", horizon, f"must be <= {fmt(limits.max_horizon)} s (limits.max_horizon)")
        o: Any = opts
        if c.ok and hasattr(o, "period"):  # receding-horizon MPC: N periods of `period`
            if o.period < dt * (1 - 1e-9):  # first: horizon / period is then at most 1e4
                c.fail("period", o.period, f"must be >= the scenario dt ({fmt(dt)} s)")
                c.done()
            n = o.periods
            if n > limits.max_mpc_periods:
                c.fail("horizon", horizon, f"{n} periods of {fmt(o.period)} s; at most "
                       f"{limits.max_mpc_periods} (limits.max_mpc_periods)")
            ppp = getattr(o, "points_per_period", 1)
            if ppp > limits.max_points_per_period:
                c.fail("points_per_period", ppp, f"at most {limits.max_points_per_period}")
            if c.ok:
                steps = math.ceil(planned_samples * dt / o.period)
                points = steps * (round(o.period / dt) + (n - 1) * ppp)
                if points > limits.max_mpc_points:
                    c.fail("period", o.period, f"{points} ZMP constraint points over the plan "
                           f"(steps x points per step); at most {limits.max_mpc_points} "
                           "(limits.max_mpc_points): raise the period or shorten the horizon")
        elif c.ok and hasattr(o, "periods"):  # preview: N_L periods of dt
            n = o.periods(dt)
            if n > limits.max_preview_periods:
                c.fail("horizon", horizon, f"{n} preview periods of dt = {fmt(dt)} s; at most "
                       f"{limits.max_preview_periods} (limits.max_preview_periods)")
    mfs: Any = getattr(pl, "min_first_section", None)
    if isinstance(mfs, numbers.Real) and float(mfs) > limits.max_first_section:
        c.fail("min_first_section", mfs, f"must be <= {fmt(limits.max_first_section)} s")
    c.done()
