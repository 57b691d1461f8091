"""The scenario contract: load, validate, defaults and units (SI throughout).

A scenario is JSON (or a dict) with the keys documented in README.md. Every field is
validated when the :class:`Scenario` is constructed, so a bad value fails before any solve
with a :class:`~mpcpush.errors.ScenarioError` naming the field and the value; every error of
one scenario is reported together, each with its path. Besides types and finiteness, the
checks hold the scenario within the ranges and sizes of :mod:`mpcpush.scenario.limits`: what a
humanoid's pendulum can mean, and a plan whose memory and time are bounded before it starts.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

from mpcpush.errors import ScenarioError
from mpcpush.examples import resolve
from mpcpush.lipm.model import GRAVITY, omega
from mpcpush.scenario.checks import PlanSize, check_scenario, plan_size
from mpcpush.scenario.limits import LIMITS, Limits
from mpcpush.scenario.types import (
    BUILTIN_SOLE,
    SIDES,
    TERMINALS,
    Footstep,
    Terminal,
    Timing,
    check_timing,
)
from mpcpush.scenario.validation import Checker, json_depth_exceeds, positive_fields, read_json

__all__ = ["Disturbance", "Replan", "Scenario", "load_scenario", "positive_fields"]

def _footstep(c: Checker, name: str, raw: Any) -> Footstep | None:
    obj = c.mapping(name, raw, 'an object {"side": "left"|"right", "x": .., "y": ..}')
    if obj is None:
        return None
    if not c.required(name, obj, ("side", "x", "y")):
        return None
    side = c.choice(f"{name}.side", obj["side"], SIDES)
    x, y = c.number(f"{name}.x", obj["x"]), c.number(f"{name}.y", obj["y"])
    if side is None or x is None or y is None:
        return None
    return Footstep(side, x, y)  # type: ignore[arg-type]


def _footsteps(c: Checker, name: str, raw: Any, limits: Limits) -> tuple[Footstep, ...] | None:
    items = c.sequence(name, raw, limits.max_footsteps, "a list of footsteps", non_empty=True,
                       why="limits.max_footsteps")
    if items is None:
        return None
    steps = [_footstep(c, f"{name}[{k}]", s) for k, s in enumerate(items)]
    return None if any(s is None for s in steps) else tuple(steps)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Replan:
    """At time ``t`` [s], the footsteps that land after ``t`` are replaced by ``footsteps``."""

    t: float
    footsteps: tuple[Footstep, ...]


@dataclass(frozen=True)
class Disturbance:
    """At time ``t`` [s] the COG velocity jumps by ``com_vel_delta`` [m/s]."""

    t: float
    com_vel_delta: tuple[float, float]


@dataclass(frozen=True)
class Scenario:
    """A walking problem for the planners (see README "Scenario format").

    Attributes:
        com_height: COG height above the ZMP plane [m].
        initial_com, initial_com_vel, initial_zmp, initial_zmp_vel: state at t = 0 [m, m/s].
        left_foot, right_foot: initial foot positions [m] (both on the ground at t = 0).
        footsteps: landing positions, in landing order.
        timing: gait timing [s].
        dt: output sampling period [s].
        gravity: [m/s^2].
        zmp_velocity_conditions: impose ZMP velocity at both ends of the re-solved first
            section (the paper's simulation; degree 4) instead of the basic degree-2 method.
        terminal: ``"position"`` (eq 13), ``"dcm"`` or ``"rest"`` (default).
        foot_length, foot_width: sole size for support polygons [m].
        replans, disturbances: events, in time order.

    Construction checks every field against :data:`~mpcpush.scenario.limits.LIMITS` and raises one
    ScenarioError with every error found.
    """

    com_height: float
    initial_com: tuple[float, float]
    initial_com_vel: tuple[float, float]
    initial_zmp: tuple[float, float]
    left_foot: tuple[float, float]
    right_foot: tuple[float, float]
    footsteps: tuple[Footstep, ...]
    timing: Timing
    dt: float = 0.005
    gravity: float = GRAVITY
    initial_zmp_vel: tuple[float, float] = (0.0, 0.0)
    zmp_velocity_conditions: bool = True
    terminal: Terminal = "rest"
    foot_length: float = BUILTIN_SOLE.length
    foot_width: float = BUILTIN_SOLE.width
    replans: tuple[Replan, ...] = ()
    disturbances: tuple[Disturbance, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        c = Checker()
        check_scenario(c, self)
        c.done()
        for name in ("initial_com", "initial_com_vel", "initial_zmp", "initial_zmp_vel",
                     "left_foot", "right_foot"):  # arrays or lists given: stored as float pairs
            v = getattr(self, name)
            object.__setattr__(self, name, (float(v[0]), float(v[1])))

    @property
    def omega(self) -> float:
        """LIPM rate ``sqrt(g / z)`` [1/s] (the paper's ``T_c``)."""
        return omega(self.com_height, self.gravity)

    def size(self) -> PlanSize:
        """Duration and samples of this scenario's plan, known before planning."""
        return plan_size(self)

    @classmethod
    def from_dict(cls, raw: Any) -> Scenario:
        """Parse and validate the JSON contract; one ScenarioError lists every error."""
        limits = LIMITS
        if not isinstance(raw, Mapping):
            raise ScenarioError("scenario", raw, "expected a JSON object (a dict)")
        if json_depth_exceeds(raw, limits.max_json_depth):
            raise ScenarioError("scenario", "<nested object>",
                                f"nested deeper than {limits.max_json_depth} levels")
        c = Checker()
        c.required("", raw, ("com_height", "initial", "feet", "footsteps", "timing"))
        v = _Values()
        v.com_height = _get(raw, "com_height", c.number)
        v.gravity = c.number("gravity", raw.get("gravity", GRAVITY))
        v.dt = c.number("dt", raw.get("dt", 0.005))
        ini = _get(raw, "initial", c.mapping) or {}
        if "initial" in raw and isinstance(raw["initial"], Mapping):
            c.required("initial", ini, ("com", "com_vel", "zmp"))
        v.initial_com = _get(ini, "com", c.vec2, "initial.")
        v.initial_com_vel = _get(ini, "com_vel", c.vec2, "initial.")
        v.initial_zmp = _get(ini, "zmp", c.vec2, "initial.")
        v.initial_zmp_vel = c.vec2("initial.zmp_vel", ini.get("zmp_vel", [0.0, 0.0]))
        feet = _get(raw, "feet", c.mapping) or {}
        if "feet" in raw and isinstance(raw["feet"], Mapping):
            c.required("feet", feet, ("left", "right"))
        v.left_foot = _get(feet, "left", c.vec2, "feet.")
        v.right_foot = _get(feet, "right", c.vec2, "feet.")
        foot = c.mapping("foot", raw.get("foot", {}), "an object {length, width} (or no key)") or {}
        v.foot_length = c.number("foot.length", foot.get("length", BUILTIN_SOLE.length))
        v.foot_width = c.number("foot.width", foot.get("width", BUILTIN_SOLE.width))
        v.footsteps = _footsteps(c, "footsteps", raw["footsteps"], limits) \
            if "footsteps" in raw else None
        v.timing = _timing(c, raw.get("timing")) if "timing" in raw else None
        v.zmp_velocity_conditions = c.boolean("zmp_velocity_conditions",
                                              raw.get("zmp_velocity_conditions", True))
        v.terminal = c.choice("terminal", raw.get("terminal", "rest"), TERMINALS)
        v.replans = _events(c, raw, "replans", limits.max_replans, Replan, lambda p, e: (
            _num(c, p, e, "t"), _footsteps(c, f"{p}.footsteps", e["footsteps"], limits)))
        v.disturbances = _events(c, raw, "disturbances", limits.max_disturbances, Disturbance,
                                 lambda p, e: (_num(c, p, e, "t"),
                                               c.vec2(f"{p}.com_vel_delta", e["com_vel_delta"])))
        if not c.ok:  # the checks of the fields that did parse, reported with the parse errors
            check_scenario(c, v, limits)
            c.done()
        known = {"com_height", "gravity", "dt", "initial", "feet", "footsteps", "timing", "foot",
                 "zmp_velocity_conditions", "terminal", "replans", "disturbances"}
        return cls(  # __post_init__ checks the scenario (check_scenario)
            com_height=v.com_height, gravity=v.gravity, dt=v.dt, initial_com=v.initial_com,
            initial_com_vel=v.initial_com_vel, initial_zmp=v.initial_zmp,
            initial_zmp_vel=v.initial_zmp_vel, left_foot=v.left_foot, right_foot=v.right_foot,
            footsteps=v.footsteps, timing=v.timing,
            zmp_velocity_conditions=v.zmp_velocity_conditions, terminal=v.terminal,
            foot_length=v.foot_length, foot_width=v.foot_width, replans=v.replans,
            disturbances=v.disturbances, extra={k: x for k, x in raw.items() if k not in known},
        )

    def to_dict(self) -> dict[str, Any]:
        """The JSON contract of this scenario (round-trips through :meth:`from_dict`)."""
        steps = lambda fs: [{"side": f.side, "x": f.x, "y": f.y} for f in fs]  # noqa: E731
        timing: dict[str, Any] = {
            "single_support": self.timing.single_support,
            "double_support": self.timing.double_support,
            "final_stop": self.timing.final_stop,
        }
        if self.timing.start is not None:
            timing["start"] = self.timing.start
        if self.timing.initial_stop > 0.0:
            timing["initial_stop"] = self.timing.initial_stop
        return {
            **dict(self.extra),
            "com_height": self.com_height,
            "gravity": self.gravity,
            "dt": self.dt,
            "initial": {
                "com": list(self.initial_com),
                "com_vel": list(self.initial_com_vel),
                "zmp": list(self.initial_zmp),
                "zmp_vel": list(self.initial_zmp_vel),
            },
            "feet": {"left": list(self.left_foot), "right": list(self.right_foot)},
            "foot": {"length": self.foot_length, "width": self.foot_width},
            "footsteps": steps(self.footsteps),
            "timing": timing,
            "zmp_velocity_conditions": self.zmp_velocity_conditions,
            "terminal": self.terminal,
            "replans": [{"t": r.t, "footsteps": steps(r.footsteps)} for r in self.replans],
            "disturbances": [
                {"t": d.t, "com_vel_delta": list(d.com_vel_delta)} for d in self.disturbances
            ],
        }


class _Values:
    """The fields of a scenario being parsed (``None``: already reported as an error)."""

    def __getattr__(self, name: str) -> Any:  # a field never set reads as None
        return None

    def __setattr__(self, name: str, value: Any) -> None:  # declared for mypy: any field is set
        super().__setattr__(name, value)


def _get(obj: Mapping[str, Any], key: str, read: Any, prefix: str = "") -> Any:
    """``read(prefix + key, obj[key])`` if the key is there (its absence is reported apart)."""
    return read(prefix + key, obj[key]) if key in obj else None


def _num(c: Checker, path: str, obj: Mapping[str, Any], key: str) -> float | None:
    return c.number(f"{path}.{key}", obj[key])


def _timing(c: Checker, raw: Any) -> Timing | None:
    tim = c.mapping("timing", raw)
    if tim is None or not c.required("timing", tim, ("single_support", "double_support",
                                                     "final_stop")):
        return None
    start = tim.get("start")
    values = _Values()
    values.single_support = tim["single_support"]
    values.double_support = tim["double_support"]
    values.final_stop = tim["final_stop"]
    values.start = start
    values.initial_stop = tim.get("initial_stop", 0.0)
    if not check_timing(c, values):
        return None
    return Timing(float(values.single_support), float(values.double_support),
                  float(values.final_stop), None if start is None else float(start),
                  float(values.initial_stop))


def _events(c: Checker, raw: Mapping[str, Any], key: str, max_len: int, cls: Any,
            parts: Callable[[str, Mapping[str, Any]], tuple[Any, ...]]) -> tuple[Any, ...] | None:
    """The ``replans`` or ``disturbances`` list (optional): each event ``cls(*parts(path, e))``
    once every part parsed (``None`` if one did not)."""
    items = c.sequence(key, raw.get(key, []), max_len, why=f"limits.max_{key}")
    if items is None:
        return None
    out: list[Any] = []
    for k, e in enumerate(items):
        path = f"{key}[{k}]"
        if c.mapping(path, e) is None or not c.required(path, e, cls.__dataclass_fields__):
            out.append(None)
            continue
        values = parts(path, e)
        out.append(None if any(x is None for x in values) else cls(*values))
    return None if any(e is None for e in out) else tuple(out)


def load_scenario(source: Any) -> Scenario:
    """A :class:`Scenario` from a JSON file path, the name of a bundled example
    (``mpcpush examples``), a dict, or a Scenario (returned as is)."""
    if isinstance(source, Scenario):
        return source
    if isinstance(source, Mapping):
        return Scenario.from_dict(source)
    return Scenario.from_dict(read_json(resolve(source)))
