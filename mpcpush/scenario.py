"""The scenario contract: load, validate, defaults and units (SI throughout).

A scenario is JSON (or a dict) with the keys documented in README.md. Every field is
validated when the :class:`Scenario` is constructed, so a bad value fails before any solve
with a :class:`~mpcpush.errors.ScenarioError` naming the field and the value.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from .errors import ScenarioError
from .lipm import GRAVITY, omega
from .models.humanoid import SOLE_LENGTH, SOLE_WIDTH

Side = Literal["left", "right"]
Terminal = Literal["position", "dcm", "rest"]
TERMINALS: tuple[str, ...] = ("position", "dcm", "rest")


def finite(name: str, value: Any) -> float:
    """``value`` as a finite float, or a ScenarioError naming ``name``."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ScenarioError(name, value, "expected a number")
    v = float(value)
    if not math.isfinite(v):
        raise ScenarioError(name, value, "must be finite")
    return v


def positive(name: str, value: Any, unit: str = "") -> float:
    """``value`` as a finite float > 0."""
    v = finite(name, value)
    if v <= 0.0:
        raise ScenarioError(name, value, f"must be > 0{' ' + unit if unit else ''}")
    return v


def positive_fields(obj: Any, units: Mapping[str, str], prefix: str = "") -> None:
    """Check that every attribute of ``obj`` named in ``units`` (name -> unit) is a finite
    number > 0; the ScenarioError names ``prefix + name``. For parameter dataclasses."""
    for name, unit in units.items():
        positive(prefix + name, getattr(obj, name), unit)


def vec2(name: str, value: Any) -> tuple[float, float]:
    """``value`` as a pair of finite floats."""
    if not isinstance(value, Sequence) or isinstance(value, str) or len(value) != 2:
        raise ScenarioError(name, value, "expected [x, y]")
    return (finite(f"{name}[0]", value[0]), finite(f"{name}[1]", value[1]))


@dataclass(frozen=True)
class Footstep:
    """A landing foot position on the floor [m]; the ``side`` foot swings and lands there."""

    side: Side
    x: float
    y: float

    @classmethod
    def parse(cls, name: str, raw: Any) -> Footstep:
        if not isinstance(raw, Mapping):
            raise ScenarioError(name, raw, 'expected {"side": "left"|"right", "x": .., "y": ..}')
        side = raw.get("side")
        if side not in ("left", "right"):
            raise ScenarioError(f"{name}.side", side, 'expected "left" or "right"')
        for key in ("x", "y"):
            if key not in raw:
                raise ScenarioError(f"{name}.{key}", None, "missing")
        return cls(side, finite(f"{name}.x", raw["x"]), finite(f"{name}.y", raw["y"]))


def parse_footsteps(name: str, raw: Any) -> tuple[Footstep, ...]:
    """A non-empty list of footsteps."""
    if not isinstance(raw, Sequence) or isinstance(raw, (str, bytes)):
        raise ScenarioError(name, raw, "expected a list of footsteps")
    if len(raw) == 0:
        raise ScenarioError(name, [], "the footstep list is empty")
    return tuple(Footstep.parse(f"{name}[{k}]", s) for k, s in enumerate(raw))


@dataclass(frozen=True)
class Timing:
    """Gait timing [s]: each footstep is one double support then one single support."""

    single_support: float
    double_support: float
    final_stop: float
    start: float | None = None  # first double support; defaults to ``double_support``
    initial_stop: float = 0.0  # standing (ZMP held at the initial ZMP) before the first transfer

    def __post_init__(self) -> None:
        positive("timing.single_support", self.single_support, "s")
        positive("timing.double_support", self.double_support, "s")
        positive("timing.final_stop", self.final_stop, "s")
        if self.start is not None:
            positive("timing.start", self.start, "s")
        if finite("timing.initial_stop", self.initial_stop) < 0.0:
            raise ScenarioError("timing.initial_stop", self.initial_stop, "must be >= 0 s")

    @property
    def first_double_support(self) -> float:
        return self.double_support if self.start is None else self.start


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
    foot_length: float = SOLE_LENGTH
    foot_width: float = SOLE_WIDTH
    replans: tuple[Replan, ...] = ()
    disturbances: tuple[Disturbance, ...] = ()
    extra: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        positive("com_height", self.com_height, "m")
        positive("gravity", self.gravity, "m/s^2")
        positive("dt", self.dt, "s")
        positive("foot.length", self.foot_length, "m")
        positive("foot.width", self.foot_width, "m")
        if self.terminal not in TERMINALS:
            raise ScenarioError("terminal", self.terminal, f"expected one of {list(TERMINALS)}")
        if not self.footsteps:
            raise ScenarioError("footsteps", [], "the footstep list is empty")
        last = 0.0
        for k, r in enumerate(self.replans):
            if not r.t > last:
                raise ScenarioError(f"replans[{k}].t", r.t, "replan times must increase and be > 0")
            last = r.t
        last = -math.inf
        for k, d in enumerate(self.disturbances):
            if d.t < 0.0 or not d.t > last:
                raise ScenarioError(f"disturbances[{k}].t", d.t, "times must increase and be >= 0")
            last = d.t

    @property
    def omega(self) -> float:
        """LIPM rate ``sqrt(g / z)`` [1/s] (the paper's ``T_c``)."""
        return omega(self.com_height, self.gravity)

    @classmethod
    def from_dict(cls, raw: Mapping[str, Any]) -> Scenario:
        """Parse and validate the JSON contract."""
        if not isinstance(raw, Mapping):
            raise ScenarioError("scenario", type(raw).__name__, "expected a JSON object")
        for key in ("com_height", "initial", "feet", "footsteps", "timing"):
            if key not in raw:
                raise ScenarioError(key, None, "missing required key")
        ini, feet, tim = raw["initial"], raw["feet"], raw["timing"]
        for name, obj in (("initial", ini), ("feet", feet), ("timing", tim)):
            if not isinstance(obj, Mapping):
                raise ScenarioError(name, obj, "expected an object")
        for key in ("com", "com_vel", "zmp"):
            if key not in ini:
                raise ScenarioError(f"initial.{key}", None, "missing")
        for key in ("left", "right"):
            if key not in feet:
                raise ScenarioError(f"feet.{key}", None, "missing")
        for key in ("single_support", "double_support", "final_stop"):
            if key not in tim:
                raise ScenarioError(f"timing.{key}", None, "missing")
        timing = Timing(
            finite("timing.single_support", tim["single_support"]),
            finite("timing.double_support", tim["double_support"]),
            finite("timing.final_stop", tim["final_stop"]),
            None if tim.get("start") is None else finite("timing.start", tim["start"]),
            finite("timing.initial_stop", tim.get("initial_stop", 0.0)),
        )
        foot = raw.get("foot", {})
        replans = tuple(
            Replan(
                finite(f"replans[{k}].t", _get(r, "t", f"replans[{k}]")),
                parse_footsteps(f"replans[{k}].footsteps", _get(r, "footsteps", f"replans[{k}]")),
            )
            for k, r in enumerate(_list(raw.get("replans", []), "replans"))
        )
        disturbances = tuple(
            Disturbance(
                finite(f"disturbances[{k}].t", _get(d, "t", f"disturbances[{k}]")),
                vec2(f"disturbances[{k}].com_vel_delta", _get(d, "com_vel_delta", f"disturbances[{k}]")),
            )
            for k, d in enumerate(_list(raw.get("disturbances", []), "disturbances"))
        )
        known = {"com_height", "gravity", "dt", "initial", "feet", "footsteps", "timing", "foot",
                 "zmp_velocity_conditions", "terminal", "replans", "disturbances"}
        zvc = raw.get("zmp_velocity_conditions", True)
        if not isinstance(zvc, bool):
            raise ScenarioError("zmp_velocity_conditions", zvc, "expected true or false")
        return cls(
            com_height=finite("com_height", raw["com_height"]),
            gravity=finite("gravity", raw.get("gravity", GRAVITY)),
            dt=finite("dt", raw.get("dt", 0.005)),
            initial_com=vec2("initial.com", ini["com"]),
            initial_com_vel=vec2("initial.com_vel", ini["com_vel"]),
            initial_zmp=vec2("initial.zmp", ini["zmp"]),
            initial_zmp_vel=vec2("initial.zmp_vel", ini.get("zmp_vel", [0.0, 0.0])),
            left_foot=vec2("feet.left", feet["left"]),
            right_foot=vec2("feet.right", feet["right"]),
            footsteps=parse_footsteps("footsteps", raw["footsteps"]),
            timing=timing,
            zmp_velocity_conditions=zvc,
            terminal=raw.get("terminal", "rest"),
            foot_length=finite("foot.length", foot.get("length", SOLE_LENGTH)),
            foot_width=finite("foot.width", foot.get("width", SOLE_WIDTH)),
            replans=replans,
            disturbances=disturbances,
            extra={k: v for k, v in raw.items() if k not in known},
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


def _get(obj: Any, key: str, name: str) -> Any:
    if not isinstance(obj, Mapping):
        raise ScenarioError(name, obj, "expected an object")
    if key not in obj:
        raise ScenarioError(f"{name}.{key}", None, "missing")
    return obj[key]


def _list(obj: Any, name: str) -> Sequence[Any]:
    if not isinstance(obj, Sequence) or isinstance(obj, (str, bytes)):
        raise ScenarioError(name, obj, "expected a list")
    return obj


def load_scenario(source: str | Path | Mapping[str, Any] | Scenario) -> Scenario:
    """A :class:`Scenario` from a JSON file path, a dict, or a Scenario (returned as is)."""
    if isinstance(source, Scenario):
        return source
    if isinstance(source, Mapping):
        return Scenario.from_dict(source)
    path = Path(source)
    if not path.is_file():
        raise ScenarioError("scenario", str(path), "no such file")
    try:
        raw = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise ScenarioError("scenario", str(path), f"invalid JSON: {exc}") from None
    return Scenario.from_dict(raw)
