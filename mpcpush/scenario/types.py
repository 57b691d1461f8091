"""The scenario's plain types: footsteps, gait timing, sides, terminal conditions, sole size.

They import nothing of the scenario's loader or checks, so every layer (the scenario, its
checks, the gait, the planners, the controllers) names them from here.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

from mpcpush.scenario.validation import Checker

Side = Literal["left", "right"]
Terminal = Literal["position", "dcm", "rest"]

TERMINALS: tuple[str, ...] = ("position", "dcm", "rest")
SIDES: tuple[str, ...] = ("left", "right")


@dataclass(frozen=True)
class SoleSize:
    """A foot's sole, a rectangle on the floor centred under the ankle: ``length`` along x and
    ``width`` along y [m]; one foot's support polygon."""

    length: float
    width: float


BUILTIN_SOLE = SoleSize(length=0.22, width=0.12)
"""The sole of the built-in humanoid [m], the default of a scenario's ``foot`` and of the gait
(:mod:`mpcpush.models.humanoid` builds its feet with it)."""


@dataclass(frozen=True)
class Footstep:
    """A landing foot position on the floor [m]; the ``side`` foot swings and lands there."""

    side: Side
    x: float
    y: float


@dataclass(frozen=True)
class Timing:
    """Gait timing [s]: each footstep is one double support then one single support."""

    single_support: float
    double_support: float
    final_stop: float
    start: float | None = None  # first double support; defaults to ``double_support``
    initial_stop: float = 0.0  # standing (ZMP held at the initial ZMP) before the first transfer

    def __post_init__(self) -> None:
        c = Checker()
        check_timing(c, self)
        c.done()

    @property
    def first_double_support(self) -> float:
        """Length of the first double support [s] (``start``, else ``double_support``)."""
        return self.double_support if self.start is None else self.start

    def sections(self) -> dict[str, float]:
        """Every section duration by its field name [s] (``initial_stop`` if > 0)."""
        out = {"timing.single_support": self.single_support,
               "timing.double_support": self.double_support,
               "timing.final_stop": self.final_stop}
        if self.start is not None:
            out["timing.start"] = self.start
        if self.initial_stop > 0.0:
            out["timing.initial_stop"] = self.initial_stop
        return out

    def landing_time(self, k: int) -> float:
        """When footstep ``k`` (from 0) lands [s]: the initial stop, the first double support,
        then ``k`` steps of double + single support and one single support."""
        return (self.initial_stop + self.first_double_support + self.single_support
                + k * (self.double_support + self.single_support))

    def duration(self, steps: int) -> float:
        """Length [s] of a walk of ``steps`` footsteps: the initial stop, every step's double
        and single support, the final double support and ``final_stop``."""
        return (self.initial_stop + self.first_double_support + steps * self.single_support
                + steps * self.double_support + self.final_stop)


def check_timing(c: Checker, t: Any) -> bool:
    """Timing values finite and > 0 (``initial_stop`` >= 0, ``start`` None or > 0)."""
    ok = [c.positive("timing.single_support", t.single_support, "s"),
          c.positive("timing.double_support", t.double_support, "s"),
          c.positive("timing.final_stop", t.final_stop, "s"),
          c.number("timing.initial_stop", t.initial_stop, lo=0.0, unit="s")]
    if t.start is not None:
        ok.append(c.positive("timing.start", t.start, "s"))
    return all(v is not None for v in ok)
