"""Is the whole-body simulation real time, and where does each control tick go?

The closed loop (:func:`mpcpush.jobs.harness.run_loop`, 500 Hz: plant, controller, whole body)
is timed part by part, per control step (tick): the controller's step (planner sampling,
replans, and for the push the arm impedance), the DCM stabilizer, the IK step (placo), the
gravity feed-forward, the contact measurement, the fall check and ``mj_step`` (``mj_step1`` +
``mj_step2``, plus the other MuJoCo steps of a longer control period). The timers are installed
by patching the classes for the duration of a run (:func:`instrumented`, nothing is edited in
the loop), so any runner built on these classes is measured as it is. Three runs:

- :func:`walk_run`: ``mpcpush walk`` (:func:`mpcpush.jobs.walk.walk`) of a generated straight
  walk on the analytic plan, sampled on the control grid (``PlanReference``);
- :func:`evaluated_walk_run`: the same kind of walk with the closed-form COG evaluated at every
  tick (a :class:`~mpcpush.control.scripted.ScriptedController` on the trajectory);
- :func:`push_run`: the pushing job (:func:`mpcpush.jobs.push.run_push`), with its replans.

The real-time factor is the simulated time over the loop's wall time (setup, planning and the
initial IK excluded, reported apart). :func:`rate_rows` then runs ``mpcpush walk`` and the push
uninstrumented at lower control rates (``LoopOptions.control_every`` 2 and 4), with their COM
tracking error over the whole run and whether they fall.

Run ``python bench/closed_loop.py [--quick] [--out DIR]``.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np
from common import Column, Stats, header, parser, pyplot, save_figure, table, walk_scenario
from common import machine as machine_report
from common import write_json as write_results

import mpcpush
import mpcpush.sim.plant as plant_module
from mpcpush.control.feet import TimelineFeet
from mpcpush.control.pushing import PushingController
from mpcpush.control.scripted import ScriptedController
from mpcpush.control.walking import WalkingController
from mpcpush.gait import FootstepTimeline
from mpcpush.jobs.harness import ClosedLoop, LoopOptions
from mpcpush.scenario import load_scenario
from mpcpush.sim.fall import FallDetector
from mpcpush.sim.sensors import FloorContactSensor
from mpcpush.wholebody.feedforward import GravityFeedForward
from mpcpush.wholebody.ik import WholeBodyIK
from mpcpush.wholebody.stabilizer import DCMStabilizer

NAME = "closed_loop"
PARTS: dict[str, tuple[type, str]] = {
    "stabilizer": (DCMStabilizer, "command"),
    "ik": (WholeBodyIK, "solve"),
    "feedforward": (GravityFeedForward, "solve"),
    "contacts": (FloorContactSensor, "measure"),
    "fall_check": (FallDetector, "check"),
}
"""Timed methods of the loop, by part name (patched on the class during a run)."""
WALK_TIMING = {"single_support": 0.7, "double_support": 0.3, "start": 0.3, "final_stop": 0.5}
"""The evaluated walk's timing, that of the whole-body tests (0.3 s double, 0.7 s single) [s]."""


@dataclass
class Timers:
    """Per-call wall times [ns] by part, and the end time of every MuJoCo step (tick)."""

    samples: dict[str, list[int]] = field(default_factory=dict)
    tick_ends: list[int] = field(default_factory=list)
    started: bool = False  # set by the first MuJoCo step: the reset's IK iterations are not ticks
    timestep: float = float("nan")  # MuJoCo step [s]

    def record(self, name: str) -> list[int]:
        return self.samples.setdefault(name, [])

    def timed(self, name: str, fn: Callable[..., Any]) -> Callable[..., Any]:
        """``fn`` wrapped so that each call appends its duration to ``samples[name]``."""
        out, clock = self.record(name), time.perf_counter_ns

        def wrapper(*args: Any, **kwargs: Any) -> Any:
            t = clock()
            r = fn(*args, **kwargs)
            if self.started:
                out.append(clock() - t)
            return r

        return wrapper


class TimedMujoco:
    """Stand-in for the ``mujoco`` module in the loop: times ``mj_step1`` + ``mj_step2`` per tick."""

    def __init__(self, timers: Timers) -> None:
        self._timers = timers
        self._steps = timers.record("mj_step")
        self._t1 = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(mujoco, name)

    def mj_step1(self, model: Any, data: Any) -> None:
        if not self._timers.started:
            self._timers.started = True
            self._timers.timestep = float(model.opt.timestep)
        t = time.perf_counter_ns()
        mujoco.mj_step1(model, data)
        self._t1 = time.perf_counter_ns() - t

    def mj_step2(self, model: Any, data: Any) -> None:
        t = time.perf_counter_ns()
        mujoco.mj_step2(model, data)
        self._t1 += time.perf_counter_ns() - t

    def mj_step(self, model: Any, data: Any, nstep: int = 1) -> None:
        t = time.perf_counter_ns()
        mujoco.mj_step(model, data, nstep)
        self._t1 += time.perf_counter_ns() - t

    def tick_end(self) -> None:
        """The control step's MuJoCo work is done (called after the plant's ``advance``)."""
        self._steps.append(self._t1)
        self._timers.tick_ends.append(time.perf_counter_ns())


@contextmanager
def instrumented(extra: dict[str, tuple[type, str]] | None = None) -> Iterator[Timers]:
    """Time the loop's parts (:data:`PARTS` and ``extra``) and ``mj_step`` during the block."""
    timers = Timers()
    saved = []
    for name, (cls, attr) in {**PARTS, **(extra or {})}.items():
        orig = cls.__dict__[attr]
        saved.append((cls, attr, orig))
        setattr(cls, attr, timers.timed(name, orig))
    timed = TimedMujoco(timers)
    advance = plant_module.Plant.advance

    def advance_and_mark(plant: Any) -> None:
        advance(plant)
        if timers.started:
            timed.tick_end()

    plant_module.mujoco = timed
    plant_module.Plant.advance = advance_and_mark  # type: ignore[method-assign]
    try:
        yield timers
    finally:
        plant_module.mujoco = mujoco
        plant_module.Plant.advance = advance  # type: ignore[method-assign]
        for cls, attr, orig in saved:
            setattr(cls, attr, orig)


@dataclass(frozen=True)
class RunCost:
    """The measured cost of one closed-loop run."""

    name: str
    sim_time: float  # [s] ticks x MuJoCo step
    wall_time: float  # [s] of the loop: ticks x mean tick
    setup_time: float  # [s] the rest of the runner's wall time (models, plan, initial IK, outputs)
    ticks: int
    fell: bool
    tick: Stats  # wall time between the ends of consecutive MuJoCo steps
    parts: dict[str, Stats]
    per_tick_mean_us: dict[str, float]  # mean cost of each part per tick
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("nan")

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "sim_time_s": self.sim_time, "wall_time_s": self.wall_time,
                "setup_time_s": self.setup_time, "real_time_factor": self.real_time_factor,
                "ticks": self.ticks, "fell": self.fell, "tick": self.tick, "parts": self.parts,
                "per_tick_mean_us": self.per_tick_mean_us, **self.extra}


def cost(name: str, timers: Timers, total_wall: float, fell: bool, **extra: Any) -> RunCost:
    """Summarise the timers of a run: per-call stats of each part, tick-to-tick wall times."""
    ticks = len(timers.tick_ends)
    tick = Stats.of(np.diff(timers.tick_ends)) if ticks > 1 else Stats.of([])
    loop_wall = ticks * tick.mean_us / 1e6 if ticks > 1 else float("nan")
    parts = {k: Stats.of(v) for k, v in timers.samples.items()}
    means = {k: float(np.sum(v)) / 1e3 / max(ticks, 1) for k, v in timers.samples.items()}
    means["other"] = tick.mean_us - sum(means.values()) if ticks > 1 else float("nan")
    return RunCost(name, ticks * timers.timestep, loop_wall, total_wall - loop_wall, ticks, fell, tick,
                   parts, means, extra)


def plural(steps: int) -> str:
    return f"{steps} step{'' if steps == 1 else 's'}"


class PlanSampler:
    """``com_ref(t)`` of the loop: the planned COG trajectory evaluated at ``t`` (every tick)."""

    def __init__(self, trajectory: Any) -> None:
        self.trajectory = trajectory

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        s = self.trajectory.evaluate(min(t, self.trajectory.tf))
        return s.com[0], s.com_vel[0]


def walk_run(steps: int) -> RunCost | str:
    """``mpcpush walk`` of ``steps`` generated steps on the analytic plan, timed per part."""
    from mpcpush.jobs.walk import WalkOptions, walk

    with instrumented({"controller": (WalkingController, "step")}) as timers:
        wall = time.perf_counter()
        result = walk(None, WalkOptions(steps=steps, progress=False, plots=False))
        wall = time.perf_counter() - wall
    return cost(f"mpcpush walk, {plural(steps)} (grid-sampled plan)", timers, wall, result.log.fell)


def evaluated_walk_run(steps: int, duration: float | None, planner: str = "analytic") -> RunCost:
    """A straight walk of ``steps`` 0.15 m steps, the COG plan evaluated at every tick.

    ``duration`` [s] cuts the run short (quick runs); ``None`` walks to the end plus 0.5 s.
    """
    sim = ClosedLoop.humanoid()
    left, right = sim.robot.get_T_world_left(), sim.robot.get_T_world_right()
    sc = load_scenario(walk_scenario(steps, stride=0.15, width=float(left[1, 3] - right[1, 3]),
                                     initial_stop=1.0, com_height=sim.body.com_height,
                                     timing=WALK_TIMING, x0=float(left[0, 3])))
    plan = mpcpush.plan(sc, planner)
    timeline = FootstepTimeline.from_scenario(sc)
    feet = TimelineFeet(timeline, 0.05, z=float(left[2, 3]))
    with instrumented({"controller": (ScriptedController, "step")}) as timers:
        wall = time.perf_counter()
        log = sim.run(ScriptedController(PlanSampler(plan.trajectory), feet),
                      duration or timeline.tf + 0.5)
        wall = time.perf_counter() - wall
    return cost(f"walk, {plural(steps)} (plan evaluated every tick)", timers, wall, log.fell)


def push_run(duration: float) -> RunCost | str:
    """The pushing job (:func:`mpcpush.jobs.push.run_push`) timed per part.

    Also reports the controller's own timing of its replans (``replan_times_us``).
    """
    from mpcpush.jobs.push import PushOptions, run_push

    with instrumented({"controller": (PushingController, "step")}) as timers:
        wall = time.perf_counter()
        result = run_push(PushOptions(duration=duration))
        wall = time.perf_counter() - wall
    summary = result.summary
    replans = [float(x) for x in summary.get("replan_times_us", [])]
    return cost("push, 5 kg (analytic, force mode)", timers, wall, bool(summary.get("fell", False)),
                replans=len(replans), replan_us=replans)


RATES = (1, 2, 4)
"""``LoopOptions.control_every`` of the control-rate runs: controller, IK, feed-forward and
stabilizer every k MuJoCo steps (500, 250, 125 Hz)."""


def rate_rows(steps: int, push_s: float) -> list[dict[str, Any]]:
    """``mpcpush walk`` and the push run at each control rate of :data:`RATES`, uninstrumented.

    Real-time factor from the loop's own clock (``RunLog.wall_time``), horizontal COM tracking
    error against the plan over the whole run (one log row per control step), fall, and the
    object's displacement when pushing.
    """
    from mpcpush.jobs.push import PushOptions, run_push
    from mpcpush.jobs.walk import WalkOptions, walk

    rows = []
    for k in RATES:
        loop = LoopOptions(control_every=k)
        w = walk(None, WalkOptions(steps=steps, progress=False, plots=False, loop=loop))
        error = w.log.com_error()
        rows.append({"run": f"mpcpush walk, {plural(steps)}", "control_every": k,
                     "rtf": w.log.real_time_factor, "covered": float(w.log["t"][-1]),
                     "err_max": 1e3 * error.max(), "err_rms": 1e3 * np.sqrt(np.mean(error**2)),
                     "fell": w.log.fell, "object": None})
        if push_s > 0:
            p = run_push(PushOptions(duration=push_s, loop=loop))
            a = p.arrays
            error = np.linalg.norm(a["com"][:, :2] - a["com_ref"], axis=1)
            rows.append({"run": "push, 5 kg", "control_every": k, "rtf": p.summary["real_time_factor"],
                         "covered": float(a["t"][-1]),
                         "err_max": 1e3 * error.max(), "err_rms": 1e3 * np.sqrt(np.mean(error**2)),
                         "fell": p.summary["fell"], "object": p.summary["object_displacement"]})
    return rows


RATE_COLUMNS = [Column("run", "run"), Column("control_every", "control_every"),
                Column("covered", "log covers s", "{:.2f}"),
                Column("rtf", "real-time factor", "{:.2f}"), Column("err_max", "COM error max mm", "{:.1f}"),
                Column("err_rms", "COM error rms mm", "{:.1f}"), Column("fell", "fell", "{}"),
                Column("object", "object moved m", "{:.3f}")]


PART_ORDER = ("controller", "stabilizer", "ik", "feedforward", "contacts", "fall_check", "mj_step",
              "other")


def part_rows(run: RunCost) -> list[dict[str, Any]]:
    rows = []
    for name in PART_ORDER:
        if name not in run.per_tick_mean_us:
            continue
        s = run.parts.get(name)
        mean = run.per_tick_mean_us[name]
        rows.append({"part": name, "calls": s.n if s else None, "p50": s.median_us if s else None,
                     "p99": s.p99_us if s else None, "mean_per_tick": mean,
                     "share": 100 * mean / run.tick.mean_us})
    rows.append({"part": "tick (total)", "calls": run.ticks, "p50": run.tick.median_us,
                 "p99": run.tick.p99_us, "mean_per_tick": run.tick.mean_us, "share": 100.0})
    return rows


PART_COLUMNS = [Column("part", "part"), Column("calls", "calls"), Column("p50", "p50 µs", "{:.1f}"),
                Column("p99", "p99 µs", "{:.1f}"), Column("mean_per_tick", "mean µs/tick", "{:.1f}"),
                Column("share", "% of tick", "{:.1f}")]
RUN_COLUMNS = [Column("name", "run"), Column("sim_time_s", "sim s", "{:.2f}"),
               Column("wall_time_s", "loop wall s", "{:.2f}"), Column("setup_time_s", "setup s", "{:.2f}"),
               Column("real_time_factor", "real-time factor", "{:.2f}"),
               Column("ticks", "ticks"), Column("fell", "fell", "{}")]


def plot(runs: Sequence[RunCost], out: Any) -> Any:
    """p50 and p99 of every part per run (log scale)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4), squeeze=False)
    for ax, run in zip(axes[0], runs, strict=True):
        rows = [r for r in part_rows(run) if r["p50"] is not None]
        y = np.arange(len(rows))
        ax.barh(y - 0.2, [r["p50"] for r in rows], height=0.4, label="p50")
        ax.barh(y + 0.2, [r["p99"] for r in rows], height=0.4, label="p99")
        ax.set_yticks(y, [r["part"] for r in rows], fontsize=8)
        ax.set(xscale="log", xlabel="µs per call", title=f"{run.name}: RTF {run.real_time_factor:.2f}")
        ax.legend(fontsize=7)
    return save_figure(fig, out, NAME)


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=6, help="steps of the walks (default 6, quick 1)")
    p.add_argument("--push-duration", type=float, default=None,
                   help="simulated seconds of the push run (default 8, quick 0.5; 0 skips it)")
    args = p.parse_args(argv)
    info = machine_report()
    header("Closed loop: real-time factor and per-tick cost", info)
    steps = 1 if args.quick else args.steps
    push_s = args.push_duration if args.push_duration is not None else (0.5 if args.quick else 8.0)
    results: list[RunCost | str] = [
        walk_run(steps),
        evaluated_walk_run(steps, 1.0 if args.quick else None),
        push_run(push_s) if push_s > 0 else "push skipped (--push-duration 0)",
    ]
    runs = [r for r in results if isinstance(r, RunCost)]
    skipped = [r for r in results if isinstance(r, str)]
    for note in skipped:
        print(f"{note}\n")
    print(table([r.as_dict() for r in runs], RUN_COLUMNS), "\n")
    for run in runs:
        print(f"{run.name}:\n{table(part_rows(run), PART_COLUMNS)}\n")
        if run.extra.get("replans"):
            us = np.asarray(run.extra["replan_us"])
            print(f"  {len(us)} replans in the run (the controller's own timing): median "
                  f"{np.median(us):.0f} µs, max {us.max():.0f} µs\n")
    rates = rate_rows(steps, push_s)
    print(f"control rate (control_every):\n{table(rates, RATE_COLUMNS)}\n")
    res = {"runs": [r.as_dict() for r in runs], "parts": {r.name: part_rows(r) for r in runs},
           "rates": rates,
           "skipped": skipped, "push_status": next((r.name for r in runs if r.name.startswith("push")),
                                                   next((n for n in skipped if "push" in n), ""))}
    payload = write_results(args.out, NAME, args, res, info)
    plot(runs, args.out)
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
