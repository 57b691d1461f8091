"""Is the whole-body simulation real time, where does each control tick go, and what does the
rest of ``mpcpush push`` cost?

Four measurements:

- **Jobs** (:func:`job_rounds`): ``mpcpush push`` and ``mpcpush walk`` with their defaults, each
  in a fresh process run as the command line runs (``mpcpush.cli.main``), for the working tree
  and, with ``--before REV``, for git revision REV (its tree from ``git archive``), interleaved
  round by round. Per process: the loop's wall and CPU time per control step (tick), the
  distribution of the ticks' wall and CPU times (a hook after every step reads both clocks),
  and the time outside the loop split into imports, the rest of the setup (scene, robot, plan,
  initial IK, summary), the import of matplotlib, ``log.npz`` and the figures. CPU time
  (``time.process_time``, and the children's ``getrusage`` for the whole process) is what the
  machine's other jobs do not inflate; the wall time is reported beside it with the load
  average.
- **Parts** (:func:`instrumented`): the cost of each part of a tick, timed by patching the
  classes during a run (nothing edited in the loop): the controller's step, the DCM
  stabilizer, the IK step (placo), the gravity feed-forward, the floor reaction, the wrist
  sensors, the fall check and ``mj_step`` (``mj_step1`` + ``mj_step2``, plus the other MuJoCo
  steps of a longer control period); *glue* is everything but ``mj_step`` and the IK step.
  Three runs: ``mpcpush walk``, a walk evaluating the closed-form COG at every tick, the push.
- **Control rates** (:func:`rate_rows`): the 5, 15 and 30 kg pushes and ``mpcpush walk`` at
  500, 250 and 125 Hz (``--control-rate``), with their tracking, ZMP margin, sole slip, hand
  force in single support, outcome and real-time factor.

Run ``python bench/closed_loop.py [--quick] [--before REV] [--rounds N] [--out DIR]``.
"""

from __future__ import annotations

import json
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from common import BENCH_DIR, Column, Stats, header, parser, pyplot, save_figure, table, walk_scenario
from common import machine as machine_report
from common import write_json as write_results

import mpcpush
import mpcpush.sim.plant as plant_module
from mpcpush.control.feet import TimelineFeet
from mpcpush.control.pushing import PushingController
from mpcpush.control.scripted import ScriptedController
from mpcpush.control.walking import WalkingController
from mpcpush.loop.closed_loop import ClosedLoop, LoopOptions
from mpcpush.loop.contacts import ContactRecorder
from mpcpush.loop.log import Channels
from mpcpush.scenario.gait import FootstepTimeline
from mpcpush.scenario.model import load_scenario
from mpcpush.sim.fall import FallDetector
from mpcpush.sim.sensors import FloorContactSensor, FloorWrenchSensor, HandForceSensor
from mpcpush.wholebody.feedforward import GravityFeedForward
from mpcpush.wholebody.ik import WholeBodyIK
from mpcpush.wholebody.stabilizer import DCMStabilizer

NAME = "closed_loop"
PARTS: dict[str, tuple[type, str]] = {
    "stabilizer": (DCMStabilizer, "command_xy"),
    "ik": (WholeBodyIK, "solve"),
    "feedforward": (GravityFeedForward, "torques"),
    "floor_sensors": (FloorWrenchSensor, "measure"),
    "floor_contact_loop": (FloorContactSensor, "measure"),
    "hand_sensors": (HandForceSensor, "measure"),
    "fall_check": (FallDetector, "check"),
    "contact_recorder": (ContactRecorder, "__call__"),
    "log_row": (Channels, "add"),
}
"""Timed methods of the loop, by part name (patched on the class during a run)."""
NATIVE = ("mj_step", "ik")
"""The parts that are MuJoCo's and placo's own work; the rest of a tick is glue."""
WALK_TIMING = {"single_support": 0.7, "double_support": 0.3, "start": 0.3, "final_stop": 0.5}
"""The evaluated walk's timing, that of the whole-body tests (0.3 s double, 0.7 s single) [s]."""


# --- parts of a tick, instrumented ------------------------------------------------------------
@dataclass
class Timers:
    """Per-call wall times [ns] by part, and the end time of every MuJoCo step (tick)."""

    samples: dict[str, list[int]] = field(default_factory=dict)
    tick_ends: list[int] = field(default_factory=list)
    started: bool = False  # set by the first MuJoCo step: the reset's IK iterations are not ticks
    timestep: float = float("nan")  # control period [s]
    cpu: list[float] = field(default_factory=list)  # process time at the first and last tick [s]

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
    """Stand-in for the ``mujoco`` module in the plant: times ``mj_step1`` + ``mj_step2`` (and
    the other steps of the control period) per tick."""

    def __init__(self, timers: Timers) -> None:
        self._timers = timers
        self._steps = timers.record("mj_step")
        self._t1 = 0

    def __getattr__(self, name: str) -> Any:
        return getattr(mujoco, name)

    def mj_step1(self, model: Any, data: Any) -> None:
        if not self._timers.started:
            self._timers.started = True
            self._timers.cpu.append(time.process_time())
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
            timers.timestep = plant.dt_control
            timed.tick_end()

    plant_module.mujoco = timed  # type: ignore[assignment]
    plant_module.Plant.advance = advance_and_mark  # type: ignore[method-assign]
    try:
        yield timers
    finally:
        timers.cpu.append(time.process_time())
        plant_module.mujoco = mujoco
        plant_module.Plant.advance = advance  # type: ignore[method-assign]
        for cls, attr, orig in saved:
            setattr(cls, attr, orig)


@dataclass(frozen=True)
class RunCost:
    """The measured cost of one closed-loop run."""

    name: str
    sim_time: float  # [s] ticks x control period
    wall_time: float  # [s] of the loop: ticks x mean tick
    setup_time: float  # [s] the rest of the runner's wall time (models, plan, initial IK, outputs)
    cpu_time: float  # [s] process time from the first tick to the end of the run
    ticks: int
    fell: bool
    tick: Stats  # wall time between the ends of consecutive control steps
    parts: dict[str, Stats]
    per_tick_mean_us: dict[str, float]  # mean cost of each part per tick
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def real_time_factor(self) -> float:
        return self.sim_time / self.wall_time if self.wall_time > 0 else float("nan")

    @property
    def floor_us(self) -> float:
        """The tick's floor: ``mj_step`` and the IK step per tick, as they run in the loop [µs]."""
        return sum(self.per_tick_mean_us.get(k, 0.0) for k in NATIVE)

    @property
    def glue_share(self) -> float:
        """Share of the mean tick outside ``mj_step`` and the IK step [%]."""
        native = sum(self.per_tick_mean_us.get(k, 0.0) for k in NATIVE)
        return 100.0 * (1.0 - native / self.tick.mean_us) if self.tick.n else float("nan")

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "sim_time_s": self.sim_time, "wall_time_s": self.wall_time,
                "setup_time_s": self.setup_time, "cpu_time_s": self.cpu_time,
                "real_time_factor": self.real_time_factor,
                "cpu_real_time_factor": self.sim_time / self.cpu_time if self.cpu_time > 0 else None,
                "glue_share_pct": self.glue_share, "floor_us": self.floor_us,
                "tick_over_floor": self.tick.mean_us / self.floor_us if self.floor_us > 0 else None,
                "ticks": self.ticks, "fell": self.fell,
                "tick": self.tick, "parts": self.parts, "per_tick_mean_us": self.per_tick_mean_us,
                **self.extra}


def cost(name: str, timers: Timers, total_wall: float, fell: bool, **extra: Any) -> RunCost:
    """Summarise the timers of a run: per-call stats of each part, tick-to-tick wall times."""
    ticks = len(timers.tick_ends)
    tick = Stats.of(np.diff(timers.tick_ends)) if ticks > 1 else Stats.of([])
    loop_wall = ticks * tick.mean_us / 1e6 if ticks > 1 else float("nan")
    parts = {k: Stats.of(v) for k, v in timers.samples.items() if v}
    means = {k: float(np.sum(v)) / 1e3 / max(ticks, 1) for k, v in timers.samples.items() if v}
    means["other"] = tick.mean_us - sum(means.values()) if ticks > 1 else float("nan")
    cpu = timers.cpu[-1] - timers.cpu[0] if len(timers.cpu) > 1 else float("nan")
    return RunCost(name, ticks * timers.timestep, loop_wall, total_wall - loop_wall, cpu, ticks, fell,
                   tick, parts, means, extra)


def plural(steps: int) -> str:
    return f"{steps} step{'' if steps == 1 else 's'}"


class PlanSampler:
    """``com_ref(t)`` of the loop: the planned COG trajectory evaluated at ``t`` (every tick)."""

    def __init__(self, trajectory: Any) -> None:
        self.trajectory = trajectory

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        s = self.trajectory.evaluate(min(t, self.trajectory.tf))
        return s.com[0], s.com_vel[0]


def walk_run(steps: int) -> RunCost:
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


def push_run(duration: float) -> RunCost:
    """The pushing job (:func:`mpcpush.jobs.push.run_push`) timed per part, with the
    controller's own timing of its replans (``replan_times_us``)."""
    from mpcpush.jobs.push import PushOptions, run_push

    with instrumented({"controller": (PushingController, "step")}) as timers:
        wall = time.perf_counter()
        result = run_push(PushOptions(duration=duration))
        wall = time.perf_counter() - wall
    summary = result.summary
    replans = [float(x) for x in summary.get("replan_times_us", [])]
    return cost("push, 5 kg (analytic, force mode)", timers, wall, bool(summary.get("fell", False)),
                replans=len(replans), replan_us=replans)


PART_ORDER = ("controller", "stabilizer", "ik", "feedforward", "floor_sensors", "floor_contact_loop",
              "hand_sensors", "fall_check", "contact_recorder", "log_row", "mj_step", "other")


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
    native = sum(run.per_tick_mean_us.get(k, 0.0) for k in NATIVE)
    rows.append({"part": "glue (all but mj_step and ik)", "mean_per_tick": run.tick.mean_us - native,
                 "share": run.glue_share})
    rows.append({"part": "tick (total)", "calls": run.ticks, "p50": run.tick.median_us,
                 "p99": run.tick.p99_us, "mean_per_tick": run.tick.mean_us, "share": 100.0})
    return rows


# --- the jobs as the command line runs them, in fresh processes --------------------------------
CHILD = r'''
import json, sys, time
t_start, c_start = time.perf_counter(), time.process_time()
kind, out, argv = sys.argv[1], sys.argv[2], sys.argv[3:]
import mpcpush.cli
t_cli, c_cli = time.perf_counter(), time.process_time()
__import__(f"mpcpush.jobs.{kind}")
t_imp, c_imp = time.perf_counter(), time.process_time()
import importlib
pictures = "none" not in argv  # --figures none: matplotlib is never imported
if pictures:
    figures = importlib.import_module(f"mpcpush.output.figures.{kind}")  # matplotlib: the outputs import it
t_fig, c_fig = time.perf_counter(), time.process_time()
import mpcpush.loop.closed_loop as harness
from mpcpush.files import OutputDir
from mpcpush.wholebody.controller import WholeBody
spent = {"npz": [0.0, 0.0], "figures": [0.0, 0.0], "summary_json": [0.0, 0.0], "build": [0.0, 0.0]}
def timed(cls, name, key):
    fn = getattr(cls, name)
    def wrapper(*a, **k):
        w, c = time.perf_counter(), time.process_time()
        r = fn(*a, **k)
        spent[key][0] += time.perf_counter() - w; spent[key][1] += time.process_time() - c
        return r
    setattr(cls, name, wrapper)
timed(OutputDir, "write_npz", "npz"); timed(OutputDir, "write_figure", "figures")
timed(OutputDir, "write_summary", "summary_json")
if pictures:
    timed(figures, "push_figures" if kind == "push" else "walk_figure", "build")
loop = {}
start = WholeBody.start
def start_and_mark(self, refs):
    r = start(self, refs)
    loop["c0"], loop["w0"] = time.process_time(), time.perf_counter()
    return r
WholeBody.start = start_and_mark
run_loop = harness.run_loop
walls, cpus = [], []
def tick(t, data, clock=time.perf_counter_ns, cpu=time.process_time_ns):
    walls.append(clock()); cpus.append(cpu())
def timed_loop(plant, controller, body, duration, hooks=()):
    log = run_loop(plant, controller, body, duration, (*hooks, tick))
    loop["cpu"], loop["wall"] = time.process_time() - loop["c0"], time.perf_counter() - loop["w0"]
    loop["ticks"], loop["sim"], loop["dt"] = len(log), log.sim_time, log.dt
    return log
harness.run_loop = timed_loop
code = mpcpush.cli.main([kind, *argv, "--quiet", "--out", out])
t_end, c_end = time.perf_counter(), time.process_time()
import numpy as np
w, c = np.diff(walls) / 1e3, np.diff(cpus) / 1e3
print(json.dumps({"exit": code, "wall": t_end - t_start, "cpu": c_end - c_start,
                  "matplotlib": "matplotlib" in sys.modules,
                  "import_cli": [t_cli - t_start, c_cli - c_start],
                  "import_jobs": [t_imp - t_cli, c_imp - c_cli],
                  "import_figures": [t_fig - t_imp, c_fig - c_imp],
                  "loop": loop, "spent": spent,
                  "tick_wall": [float(np.median(w)), float(np.percentile(w, 99))],
                  "tick_cpu": [float(np.median(c)), float(np.percentile(c, 99))]}))
'''
"""One job in a fresh process: ``python -c CHILD KIND OUT_DIR ARGS...``; prints its timings as
JSON on the last line of stdout."""


def revision_tree(rev: str) -> Path:
    """A temporary directory holding git revision ``rev`` of the repository (``git archive``)."""
    root = Path(tempfile.mkdtemp(prefix=f"mpcpush_{rev.replace('/', '_')}_"))
    archive = subprocess.run(["git", "archive", rev], cwd=BENCH_DIR.parent, capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", str(root)], input=archive, check=True)
    return root


def job_child(kind: str, tree: Path, args: Sequence[str]) -> dict[str, Any]:
    """Run one job in a fresh process on the package in ``tree``: the child's timings plus the
    whole process's wall time and CPU time (``getrusage`` of the children)."""
    out = Path(tempfile.mkdtemp(prefix="mpcpush_job_"))
    env = dict(os.environ, PYTHONPATH=str(tree), OPENBLAS_NUM_THREADS="1")
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    wall = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", CHILD, kind, str(out / "run"), *args], env=env,
                          cwd=tempfile.gettempdir(), capture_output=True, text=True)
    wall = time.perf_counter() - wall
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    shutil.rmtree(out, ignore_errors=True)
    if done.returncode not in (0, 1, 3, 4):
        raise RuntimeError(f"{kind} in {tree} failed:\n{done.stderr[-2000:]}")
    child = json.loads(done.stdout.strip().splitlines()[-1])
    child["process_wall"] = wall
    child["process_cpu"] = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return child


def job_rounds(jobs: dict[str, list[str]], trees: dict[str, Path], rounds: int) -> dict[str, Any]:
    """``rounds`` rounds; in each, every job on every tree in turn (so the load hits them alike).

    A job is named by its command and flags (``push --figures none``: the command ``push``);
    a job with flags runs on the working tree only (a revision before may not have them)."""
    def on(job: str) -> dict[str, Path]:
        return {k: v for k, v in trees.items() if k == "after" or " " not in job}
    runs: dict[str, dict[str, list[dict[str, Any]]]] = {j: {r: [] for r in on(j)} for j in jobs}
    for _ in range(rounds):
        for job, args in jobs.items():
            for label, tree in on(job).items():
                runs[job][label].append(job_child(job.split()[0], tree, args))
    return runs


def job_row(job: str, label: str, runs: list[dict[str, Any]]) -> dict[str, Any]:
    """Medians over the rounds of one job on one tree."""
    def med(values: list[float]) -> float:
        return float(np.median(values))
    ticks = [r["loop"]["ticks"] for r in runs]
    loop_cpu = [1e6 * r["loop"]["cpu"] / n for r, n in zip(runs, ticks, strict=True)]
    loop_wall = [1e6 * r["loop"]["wall"] / n for r, n in zip(runs, ticks, strict=True)]
    dt = runs[0]["loop"]["dt"]
    out_cpu = [r["process_cpu"] - r["loop"]["cpu"] for r in runs]
    out_wall = [r["process_wall"] - r["loop"]["wall"] for r in runs]
    p50, p99 = med([r["tick_cpu"][0] for r in runs]), med([r["tick_cpu"][1] for r in runs])
    return {
        "job": job, "tree": label, "rounds": len(runs), "ticks": ticks[0],
        "loop_cpu_us": med(loop_cpu), "loop_cpu_range": [min(loop_cpu), max(loop_cpu)],
        "loop_wall_us": med(loop_wall), "rtf_cpu": 1e6 * dt / med(loop_cpu),
        "rtf_wall": 1e6 * dt / med(loop_wall),
        "tick_cpu_p50": p50, "tick_cpu_p99": p99, "tick_cpu_p99_over_p50": p99 / p50,
        "tick_wall_p50": med([r["tick_wall"][0] for r in runs]),
        "tick_wall_p99": med([r["tick_wall"][1] for r in runs]),
        "outside_cpu_s": med(out_cpu), "outside_wall_s": med(out_wall),
        "outside_wall_pct": med([100 * o / r["process_wall"] for o, r in zip(out_wall, runs, strict=True)]),
        "outside_cpu_pct": med([100 * o / r["process_cpu"] for o, r in zip(out_cpu, runs, strict=True)]),
        "matplotlib_imported": any(r.get("matplotlib", True) for r in runs),
        "imports_cpu_s": med([r["import_cli"][1] + r["import_jobs"][1] for r in runs]),
        "figure_imports_cpu_s": med([r["import_figures"][1] for r in runs]),
        "npz_cpu_s": med([r["spent"]["npz"][1] for r in runs]),
        "figures_cpu_s": med([r["spent"]["figures"][1] + r["spent"]["build"][1] for r in runs]),
        "rest_cpu_s": med([r["process_cpu"] - r["loop"]["cpu"] - r["import_cli"][1] - r["import_jobs"][1]
                           - r["import_figures"][1] - sum(v[1] for v in r["spent"].values())
                           for r in runs]),
    }


JOB_COLUMNS = [
    Column("job", "job"), Column("tree", "tree"), Column("loop_cpu_us", "loop CPU µs/tick", "{:.1f}"),
    Column("loop_wall_us", "loop wall µs/tick", "{:.1f}"), Column("rtf_cpu", "RTF (CPU)", "{:.2f}"),
    Column("rtf_wall", "RTF (wall)", "{:.2f}"), Column("tick_cpu_p50", "tick CPU p50 µs", "{:.1f}"),
    Column("tick_cpu_p99", "tick CPU p99 µs", "{:.1f}"), Column("tick_cpu_p99_over_p50", "p99/p50", "{:.2f}"),
    Column("tick_wall_p99", "tick wall p99 µs", "{:.0f}")]
OUTSIDE_COLUMNS = [
    Column("job", "job"), Column("tree", "tree"), Column("outside_cpu_s", "outside the loop CPU s", "{:.2f}"),
    Column("outside_wall_s", "wall s", "{:.2f}"), Column("outside_wall_pct", "% of the wall time", "{:.1f}"),
    Column("outside_cpu_pct", "% of the CPU time", "{:.1f}"), Column("imports_cpu_s", "imports s", "{:.2f}"),
    Column("figure_imports_cpu_s", "matplotlib import s", "{:.2f}"),
    Column("rest_cpu_s", "startup, setup, IK, summary s", "{:.2f}"),
    Column("npz_cpu_s", "log.npz s", "{:.3f}"),
    Column("figures_cpu_s", "figures s", "{:.2f}")]


# --- control rates --------------------------------------------------------------------------
RATES = (500.0, 250.0, 125.0)
"""Control rates of :func:`rate_rows` [Hz] (``--control-rate``)."""
MASSES = (5.0, 15.0, 30.0)
"""Object masses of the pushes of :func:`rate_rows` [kg]."""


def rate_rows(masses: Sequence[float], push_s: float, walk_steps: int | None,
              rates: Sequence[float] = RATES) -> list[dict[str, Any]]:
    """The pushes of ``masses`` and ``mpcpush walk`` of ``walk_steps`` steps (none if ``None``)
    at each of ``rates``, uninstrumented: outcome, COM tracking error, minimum ZMP margin, sole
    slip, hand force in single support, object displacement, real-time factor (wall, and CPU
    of the whole run)."""
    from mpcpush.jobs.push import PushOptions, run_push
    from mpcpush.jobs.walk import WalkOptions, walk

    rows = []
    for rate in rates:
        loop = LoopOptions.at_rate(rate)
        for mass in masses:
            cpu = time.process_time()
            p = run_push(PushOptions(mass=mass, duration=push_s, loop=loop))
            cpu = time.process_time() - cpu
            s = p.summary
            rows.append({"run": f"push {mass:g} kg", "rate": rate, "outcome": s["outcome"],
                         "tracking_ok": s["tracking_ok"], "err_max": 1e3 * s["com_tracking_error_max"],
                         "zmp_margin": 1e3 * s["zmp_margin_measured_min_m"],
                         "slip": 1e3 * s["sole_slip_max_m"],
                         "hand_single": s["hand_force_single_support_max_n"],
                         "object": s["object_displacement"], "steps": len(s["step_lengths_measured_m"]),
                         "rtf": s["real_time_factor"], "rtf_cpu": s["sim_time"] / cpu})
        if walk_steps is None:
            continue
        cpu = time.process_time()
        w = walk(None, WalkOptions(steps=walk_steps, progress=False, plots=False, loop=loop))
        cpu = time.process_time() - cpu
        ws = w.summary
        rows.append({"run": f"walk, {plural(walk_steps)}", "rate": rate, "outcome": w.log.outcome,
                     "tracking_ok": ws.tracking_ok, "err_max": 1e3 * ws.com_tracking_error_max,
                     "zmp_margin": 1e3 * ws.zmp_margin_measured_min_m, "slip": 1e3 * ws.sole_slip_max_m,
                     "hand_single": None,
                     "object": None, "steps": None, "rtf": ws.real_time_factor,
                     "rtf_cpu": ws.sim_time / cpu})
    return rows


RATE_COLUMNS = [Column("run", "run"), Column("rate", "rate Hz", "{:g}"), Column("outcome", "outcome"),
                Column("tracking_ok", "tracking ok", "{}"), Column("err_max", "COM error max mm", "{:.1f}"),
                Column("zmp_margin", "min ZMP margin mm", "{:.1f}"), Column("slip", "sole slip mm", "{:.2f}"),
                Column("hand_single", "hand force in single support N", "{:.1f}"),
                Column("object", "object moved m", "{:.3f}"), Column("steps", "steps"),
                Column("rtf", "RTF (wall)", "{:.1f}"), Column("rtf_cpu", "RTF (CPU, whole run)", "{:.1f}")]
PART_COLUMNS = [Column("part", "part"), Column("calls", "calls"), Column("p50", "p50 µs", "{:.1f}"),
                Column("p99", "p99 µs", "{:.1f}"), Column("mean_per_tick", "mean µs/tick", "{:.1f}"),
                Column("share", "% of tick", "{:.1f}")]
RUN_COLUMNS = [Column("name", "run"), Column("sim_time_s", "sim s", "{:.2f}"),
               Column("wall_time_s", "loop wall s", "{:.2f}"), Column("setup_time_s", "setup s", "{:.2f}"),
               Column("real_time_factor", "RTF (wall, instrumented)", "{:.2f}"),
               Column("cpu_real_time_factor", "RTF (CPU)", "{:.2f}"),
               Column("glue_share_pct", "glue %", "{:.0f}"),
               Column("floor_us", "floor (mj_step + IK) µs/tick", "{:.1f}"),
               Column("tick_over_floor", "tick / floor", "{:.2f}"), Column("ticks", "ticks"),
               Column("fell", "fell", "{}")]


def plot(runs: Sequence[RunCost], out: Any) -> Any:
    """p50 and p99 of every part per run (log scale)."""
    plt = pyplot()
    fig, axes = plt.subplots(1, len(runs), figsize=(6 * len(runs), 4), squeeze=False)
    for ax, run in zip(axes[0], runs, strict=True):
        rows = [r for r in part_rows(run) if r.get("p50") is not None]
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
                   help="simulated seconds of the instrumented push (default 8, quick 0.5)")
    p.add_argument("--rate-duration", type=float, default=None,
                   help="simulated seconds of each push of the control-rate table (default 20, quick 0.5)")
    p.add_argument("--rounds", type=int, default=None, help="rounds of the job runs (default 3, quick 1)")
    p.add_argument("--before", default=None, help="git revision whose jobs run interleaved with these")
    args = p.parse_args(argv)
    info = machine_report()
    header("Closed loop: real-time factor, per-tick cost, the rest of the process, control rates", info)
    steps = 1 if args.quick else args.steps
    push_s = args.push_duration if args.push_duration is not None else (0.5 if args.quick else 8.0)
    rate_s = args.rate_duration if args.rate_duration is not None else (0.5 if args.quick else 20.0)
    rounds = args.rounds if args.rounds is not None else (1 if args.quick else 3)

    trees = {"after": BENCH_DIR.parent}
    if args.before:
        trees = {"before": revision_tree(args.before), **trees}
    jobs = ({"push": ["--duration", "0.5"], "push --figures none": ["--duration", "0.5", "--figures", "none"]}
            if args.quick else {"push": [], "push --figures none": ["--figures", "none"], "walk": [],
                                "walk --figures none": ["--figures", "none"]})
    runs = job_rounds(jobs, trees, rounds)
    job_rows = [job_row(job, label, r) for job, by_tree in runs.items() for label, r in by_tree.items()]
    print(f"jobs (fresh processes, {rounds} round(s), medians):\n{table(job_rows, JOB_COLUMNS)}\n")
    print(f"outside the loop (CPU):\n{table(job_rows, OUTSIDE_COLUMNS)}\n")

    costs = [walk_run(steps), evaluated_walk_run(steps, 1.0 if args.quick else None), push_run(push_s)]
    print(table([r.as_dict() for r in costs], RUN_COLUMNS), "\n")
    for run in costs:
        print(f"{run.name}:\n{table(part_rows(run), PART_COLUMNS)}\n")
        if run.extra.get("replans"):
            us = np.asarray(run.extra["replan_us"])
            print(f"  {len(us)} replans in the run (the controller's own timing): median "
                  f"{np.median(us):.0f} µs, max {us.max():.0f} µs\n")
    rates = (rate_rows(MASSES[:1], rate_s, None, RATES[:2]) if args.quick
             else rate_rows(MASSES, rate_s, args.steps))
    print(f"control rates:\n{table(rates, RATE_COLUMNS)}\n")
    res = {"jobs": job_rows, "job_runs": runs, "before": args.before,
           "runs": [r.as_dict() for r in costs], "parts": {r.name: part_rows(r) for r in costs},
           "rates": rates, "push_status": costs[-1].name}
    payload = write_results(args.out, NAME, args, res, info)
    plot(costs, args.out)
    for tree in trees.values():
        if tree != BENCH_DIR.parent:
            shutil.rmtree(tree, ignore_errors=True)
    return payload


if __name__ == "__main__":
    main(sys.argv[1:])
