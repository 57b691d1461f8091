"""The ``mpcpush`` command line: subcommands over the one planner registry.

Every subcommand maps its flags onto the library's dataclasses and calls the library; a bad
input prints one line ``mpcpush: error: ...`` and exits with status 2, before any work; an
interrupt (Ctrl-C or SIGTERM) prints one line and exits 130 or 143; anything else is a bug in
mpcpush, reported as one line with exit status 70, never a traceback.

MuJoCo reads ``MUJOCO_GL`` once, when it is first imported: the commands that render
(``push``/``walk`` with ``--video``, ``render``) choose it first
(:func:`mpcpush.output.video.select_gl_backend`), before they import the jobs, which import mujoco.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import re
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np
import qpsolvers

from mpcpush.files import Interrupted, OutputDir, check_file_target, signals_interrupt, write_file
from mpcpush.jobs.outcome import describe, exit_code, plan_verdict
from mpcpush.models.robots import known_robots, robot_profile
from mpcpush.output.video import VIDEO_SIZE, parse_size, select_gl_backend
from mpcpush.planning.options import check_planner_names
from mpcpush.planning.scenario_plan import plan
from mpcpush.scenario.model import load_scenario

from . import solvers
from .errors import FieldError, MpcpushError, ScenarioError
from .examples import EXAMPLES, description, example_path, names, scenario_source

__all__ = ["COMMANDS", "EXAMPLES", "example_path", "main", "parser", "scenario_source"]

if TYPE_CHECKING:
    from mpcpush.output.recording import Video

Command = Callable[[argparse.Namespace], int]
COMMANDS: dict[str, Command] = {}
EX_SOFTWARE = 70
"""Exit status of an internal error (a bug), as in BSD's sysexits.h."""


def command(name: str) -> Callable[[Command], Command]:
    """Register the decorated function as the command ``name`` of :data:`COMMANDS`."""
    def register(fn: Command) -> Command:
        COMMANDS[name] = fn
        return fn

    return register


@command("examples")
def cmd_examples(args: argparse.Namespace) -> int:
    """List the bundled example scenarios (usable by name in place of a file)."""
    for name in names():
        print(f"{name:18s} {description(name)}")
    from mpcpush.sweeps.spec import bundled_sweeps  # imports the jobs (mujoco, placo: ~1 s)

    for name, text in bundled_sweeps().items():
        print(f"{name:18s} (sweep: mpcpush sweep {name}) {text}")
    return 0


@command("planners")
def cmd_planners(args: argparse.Namespace) -> int:
    """List the registered planners and the QP solvers available on this machine."""
    for name, spec in solvers.REGISTRY.items():
        missing = spec.missing()
        state = "available" if not missing else f"missing {', '.join(missing)}"
        print(f"{name:12s} {state:12s} {spec.summary}")
    print(f"QP solvers (qpsolvers): {', '.join(qpsolvers.available_solvers)}")
    return 0


@command("robots")
def cmd_robots(args: argparse.Namespace) -> int:
    """List the robots known by name (--robot NAME), whether their model files are installed here
    (and how to install them if not); any other robot is a .toml profile (--robot PATH.toml)."""
    for robot in known_robots():
        hint = "" if robot.available else f"; install: {robot.hint}"
        print(f"{robot.name:10s} {'available' if robot.available else 'missing':10s} {robot.summary}{hint}")
    print("a robot of your own: --robot PATH.toml (one profile file, see README \"Robots\")")
    return 0


@command("plan")
def cmd_plan(args: argparse.Namespace) -> int:
    """Plan a scenario, print a summary, optionally write the arrays and a plot (exit 1 if the
    plan's ZMP leaves the support, 3 if it misses its reference beyond 0.1 m)."""
    out = None if args.out is None else check_file_target(args.out, ".npz", "--out")
    png = None if args.plot is None else check_file_target(args.plot, ".png", "--plot")
    if out is not None and png is not None and out.resolve() == png.resolve():
        raise ScenarioError("--plot", str(png), "is the --out file")
    sc = load_scenario(scenario_source(args.scenario))
    result = plan(sc, args.planner)
    err = np.abs(result.zmp - result.zmp_ref).max()
    margin = np.nan if result.zmp_margin is None else float(np.min(result.zmp_margin))
    print(f"planner {result.planner}: {len(result.t)} samples, t = {result.t[0]:.3f} .. "
          f"{result.t[-1]:.3f} s, {len(result.knots) - 1} sections, {len(result.events)} events")
    print(f"final COG [{result.com[-1, 0]:.4f}, {result.com[-1, 1]:.4f}] m, velocity "
          f"[{result.com_vel[-1, 0]:.2e}, {result.com_vel[-1, 1]:.2e}] m/s; max |ZMP - ref| "
          f"{err:.4f} m; min ZMP margin {margin:.4f} m")
    t = result.timings
    print(f"build {1e3 * t['build_s']:.3f} ms, solve {1e3 * t['solve_s']:.3f} ms "
          f"over {int(t['calls'])} calls")
    if out is not None:
        print(f"wrote {result.save(out)}")
    if png is not None:
        from mpcpush.output.figures import save_figure  # matplotlib, ~1 s of start-up: only for a plot
        from mpcpush.output.figures.plan import plan_figure

        figure = plan_figure(result)
        print(f"wrote {write_file(png, lambda tmp: save_figure(figure, tmp))}")
    code, failure = plan_verdict(result.t, result.zmp, result.zmp_ref, result.zmp_margin)
    if failure:
        print(f"mpcpush: plan failed: planner {result.planner}: {failure}", file=sys.stderr)
    return code


def planner_list(arg: str) -> list[str]:
    """The names of ``--planners``: comma-separated, each registered and available, none twice."""
    names = [n.strip() for n in arg.split(",")]
    if not any(names):
        raise ScenarioError("--planners", arg, "no planner named (e.g. --planners analytic,lmpc)")
    if "" in names:
        raise ScenarioError("--planners", arg, "an empty name between commas")
    return check_planner_names(names, "--planners")


def takes_solver(name: str) -> bool:
    """Whether planner ``name`` takes a QP solver (a qpsolvers name, ``--solver``)."""
    spec = solvers.REGISTRY.get(name)
    return spec is not None and spec.qp


@command("compare")
def cmd_compare(args: argparse.Namespace) -> int:
    """Run several planners on one scenario, print their differences to the analytic plan and the
    cross-validation checks (exit 1 if one fails)."""
    from .jobs.compare import (  # matplotlib, ~1 s of start-up: only for this command
        checks,
        compare,
        format_checks,
        format_table,
        plot_overlay,
    )

    names = planner_list(args.planners)
    qp = [name for name in names if takes_solver(name)]
    if args.solver is not None and not qp:
        takers = [name for name in solvers.planner_names() if takes_solver(name)]
        raise ScenarioError("--solver", args.solver, f"only {', '.join(takers)} take a QP solver; "
                            "none is in --planners")
    options: dict[str, dict[str, Any]] = {} if args.solver is None else \
        {name: {"solver": args.solver} for name in qp}
    png = None if args.plot is None else check_file_target(args.plot, ".png", "--plot")
    sc = load_scenario(scenario_source(args.scenario))

    def progress(name: str, seconds: float | None) -> None:
        text = f"planning with {name} ..." if seconds is None else f"{name} planned in {seconds:.1f} s"
        print(f"compare: {text}", file=sys.stderr, flush=True)

    rows = compare(sc, names, options, progress=None if args.quiet else progress)
    print(format_table(rows))
    results = checks(rows, closed_loop=bool(sc.disturbances))
    print(format_checks(results))
    if png is not None:
        from mpcpush.output.figures import save_figure  # matplotlib: only for a plot

        figure = plot_overlay(rows)
        print(f"wrote {write_file(png, lambda tmp: save_figure(figure, tmp))}")
    return 0 if all(c.passed for c in results) else 1


def video_of(args: argparse.Namespace) -> Video | None:
    """The ``--video``/``--video-size`` of a command, the OpenGL backend chosen first."""
    if args.video is None:
        if args.video_size is not None:
            raise ScenarioError("video_size", args.video_size, "given without --video FILE.mp4")
        return None
    select_gl_backend()  # before mujoco is imported (by the jobs)
    from mpcpush.output.recording import Video  # mujoco: after the backend is chosen

    return Video(args.video, VIDEO_SIZE if args.video_size is None else parse_size(args.video_size))


def robot_arg(arg: str) -> str:
    """The ``--robot`` of a command: a known name or a ``.toml`` profile path, checked (and the
    profile read) before any work."""
    robot_profile(arg)  # RobotNotFound / ProfileError: one line, exit 2
    return arg


def loop_options(args: argparse.Namespace) -> Any:
    """The closed-loop options of ``--control-rate`` (the defaults without it)."""
    from mpcpush.loop.closed_loop import LoopOptions  # mujoco: after video_of chose MUJOCO_GL

    return LoopOptions() if args.control_rate is None else LoopOptions.at_rate(args.control_rate)


@command("walk")
def cmd_walk(args: argparse.Namespace) -> int:
    """Walk the humanoid in MuJoCo on a planner's COG plan; write summary.json, log.npz and
    walk.png, and with --video an MP4 (exit 1 if it falls, 3 if it does not track its plan, 4 if
    the simulation diverges)."""
    video = video_of(args)
    # mujoco reads MUJOCO_GL once, when imported: the jobs come after video_of chose it
    from .jobs.push import parse_pelvis_push
    from .jobs.walk import WalkOptions, walk

    given = {k: v for k, v in (("steps", args.steps), ("step_length", args.step_length),
                               ("dt", args.dt)) if v is not None}
    robot = robot_arg(args.robot)
    if args.scenario is not None and ({"steps", "step_length"} & set(given)):
        raise ScenarioError("--steps/--step-length", args.scenario,
                            "generate a walk only without a SCENARIO")
    push = None if args.push_robot is None else parse_pelvis_push(args.push_robot)
    options = WalkOptions(planner=args.planner, viewer=args.viewer, progress=not args.quiet,
                          push_robot=push, robot=robot, loop=loop_options(args), **given)
    source = None if args.scenario is None else scenario_source(args.scenario)
    result = walk(source, options, args.out, video=video)
    s = result.summary
    summary = s.to_dict()
    print(f"planner {s.planner}: {describe(summary)}, walked {s.distance:.3f} m (planned "
          f"{s.planned_distance:.3f} m) in {s.sim_time:.2f} s")
    print(f"COG error max {1e3 * s.com_tracking_error_max:.1f} mm, rms "
          f"{1e3 * s.com_tracking_error_rms:.1f} mm; min ZMP margin {1e3 * s.min_zmp_margin:.1f} mm; "
          f"max tilt {s.max_tilt_deg:.1f} deg; real-time factor {s.real_time_factor:.2f} "
          f"(the simulation; planning took {s.plan_solve_s:.2f} s)")
    for path in result.files.values():
        print(f"wrote {path}")
    return exit_code(summary)


@command("push")
def cmd_push(args: argparse.Namespace) -> int:
    """Push an object in MuJoCo, replanning the gait from the hand force (the main job); write
    summary.json, log.npz and plots of Figs 7-10, and with --video an MP4 (exit 1 if the robot
    falls, 3 if it does not track its plan, 4 if the simulation diverges)."""
    video = video_of(args)
    # mujoco reads MUJOCO_GL once, when imported: the jobs come after video_of chose it
    from .jobs.push import (
        PushOptions,
        parse_disturbance,
        parse_hold,
        parse_pelvis_push,
        run_push,
        write_outputs,
    )

    robot = robot_arg(args.robot)
    hold = None if args.hold is None else parse_hold(args.hold, robot_profile(robot).push.desired_force)
    options = PushOptions(mass=args.mass, friction=args.friction, duration=args.duration,
                          planner=args.planner, mode=args.mode, distance=args.distance, gait=args.gait,
                          disturbance=None if args.disturb is None else parse_disturbance(args.disturb),
                          hold=hold,
                          push_robot=None if args.push_robot is None else parse_pelvis_push(args.push_robot),
                          robot=robot, loop=loop_options(args))
    if args.viewer:
        from .sim.viewer import check_display  # mujoco: after video_of chose MUJOCO_GL

        check_display()  # before the output directory is made
    if video is not None:
        video.check()  # likewise
    with OutputDir(args.out) as out:
        result = run_push(options, progress=not args.quiet, viewer=args.viewer, video=video)
        written = write_outputs(result, out)
    s = result.summary
    steps = ", ".join(f"{x:.3f}" for x in s["step_lengths"]) or "none"
    what = f"{s['object_mass']:g} kg, mu = {s['friction']:g}" if s["object_mass"] else "no object"
    print(f"{s['mode']} mode, {what}, planner {s['planner']}: "
          f"{describe(s)}; object moved {s['object_displacement']:.3f} m, steps [{steps}] m, "
          f"walking {s['mean_walking_speed']:.3f} m/s")
    print(f"min ZMP margin {1e3 * s['min_zmp_margin']:.1f} mm, max tilt {s['max_tilt_deg']:.1f} deg, "
          f"replans {len(s['replan_times_us'])}, real-time factor {s['real_time_factor']:.2f}")
    for path in written:
        print(f"wrote {path}")
    if result.video is not None:
        print(f"wrote {result.video}")
    return exit_code(s)


@command("render")
def cmd_render(args: argparse.Namespace) -> int:
    """Make the video of a push or walk output directory from its log, without simulating
    (the frames of --video)."""
    video = video_of(args)
    assert video is not None  # --video is required
    from mpcpush.jobs.render import render_directory  # mujoco: after video_of chose MUJOCO_GL

    print(f"wrote {render_directory(args.run_dir, video)}")
    return 0


def path_arg(flag: str) -> Callable[[str], Path]:
    """The type of a path argument ``flag`` (``--out``, ``--plot``, ``--video``, RUN_DIR): not
    empty (``Path("")`` is the working directory, which no output should silently become). Its
    error is an :class:`MpcpushError`, which argparse lets through: one ``FIELD=VALUE: reason``."""

    def parse(text: str) -> Path:
        if not text.strip():
            raise MpcpushError(str(FieldError(flag, text, "an empty path; name a file or directory")))
        return Path(text)

    return parse


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose errors are one line ``mpcpush: error: ...`` and exit 2 (no usage block)."""

    def error(self, message: str) -> NoReturn:
        """Exit 2 with one line naming the error (argparse calls it for a bad command line)."""
        msg = field_form(" ".join(message.split()))
        self.exit(2, f"mpcpush: error: {msg} (see `{self.prog} --help`)\n")


def field_form(message: str) -> str:
    """An argparse message about one argument in the ``FIELD=VALUE: reason`` form:
    ``argument --mass: invalid float value: 'x'`` -> ``--mass='x': invalid float value``; other
    messages (a missing or unknown argument) as they are."""
    m = re.fullmatch(r"argument ([^:]+): (.*)", message)
    if m is None:
        return message
    name, reason = m.group(1).split("/")[0], m.group(2)
    value = re.search(r"(?:value|choice): ('(?:[^'\\]|\\.)*'|\S+)", reason)
    if value is not None:
        return f"{name}={value.group(1)}: {(reason[:value.start(1) - 2] + reason[value.end(1):]).strip()}"
    if reason.startswith("expected one argument") and name.startswith("-"):
        reason += f" (a value that starts with '-' is given as {name}=-1)"
    return f"{name}=None: {reason}"


class HelpFormatter(argparse.ArgumentDefaultsHelpFormatter):
    """``--help`` shows each option's default, unless it has none or its help says it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        if action.default in (None, False, argparse.SUPPRESS) or "default" in text:
            return text
        return super()._get_help_string(action) or text


def add_robot_flag(sp: argparse.ArgumentParser) -> None:
    """The ``--robot`` flag of a command that simulates or models a robot."""
    sp.add_argument("--robot", default="builtin", metavar="NAME|PATH.toml",
                    help="the robot: builtin, g1, talos (`mpcpush robots`) or a robot profile file; "
                    "its profile sets the defaults of the robot-dependent options")


def add_run_flags(sp: argparse.ArgumentParser) -> None:
    """The flags of a simulated run (``walk`` and ``push``): the pelvis push, the control rate,
    the viewer, the progress line, the output directory and the video."""
    sp.add_argument("--push-robot", metavar="T:DURATION:FX,FY",
                    help="push the robot's pelvis with the horizontal force (FX, FY) [N, world axes] "
                    "from T for DURATION [s]")
    sp.add_argument("--control-rate", type=float, metavar="HZ",
                    help="rate of the controller, IK, feed-forward and stabilizer [Hz] (default 500, "
                    "every 2 ms MuJoCo step; 250, 125 or 100: every 2, 4 or 5 steps)")
    sp.add_argument("--viewer", action="store_true", help="show the run in MuJoCo's viewer")
    sp.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    sp.add_argument("--out", type=path_arg("--out"), required=True, help="output directory")
    add_video_flags(sp)


def add_video_flags(sp: argparse.ArgumentParser, required: bool = False) -> None:
    """The ``--video`` and ``--video-size`` flags (``required``: ``render`` needs ``--video``)."""
    sp.add_argument("--video", type=path_arg("--video"), metavar="FILE.mp4", required=required,
                    help="write an H.264 MP4 of the run (30 fps, side camera, offscreen; needs "
                    'pip install "mpcpush[video]")')
    sp.add_argument("--video-size", metavar="WxH", help="frame size of the video [px] (default 640x480)")


@command("sweep")
def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a job over a grid or random samples of its options (SPEC: a TOML file or a bundled
    sweep name) on local processes or Ray; one directory per run, results.csv, figures; a
    sweep started again skips its finished runs (exit 1 if a run failed or timed out)."""
    # the sweeps import the jobs, hence mujoco and placo (~1 s): only for this command
    from mpcpush.sweeps.engines import make_engine
    from mpcpush.sweeps.run import SweepInterrupted, run_sweep
    from mpcpush.sweeps.spec import load_sweep

    engine = make_engine(args.engine, args.workers, args.address, args.run_timeout)
    spec = load_sweep(args.spec, progress=not args.quiet)
    def started() -> None:  # once --out is locked and checked
        print(f"sweep {spec.source}: {len(spec.runs)} {spec.job} runs on {engine.name}", file=sys.stderr)

    try:
        report = run_sweep(spec, args.out, engine, progress=not args.quiet,
                           retry_failed=args.retry_failed, on_start=started)
    except SweepInterrupted as exc:
        print(f"mpcpush: sweep interrupted ({exc}); the finished runs are kept in {args.out}, the "
              "same command resumes", file=sys.stderr)
        return 128 + exc.signum
    counts = ", ".join(f"{n} {k}" for k, n in sorted(report.outcomes.items()))
    print(f"{report.total} runs ({report.skipped} finished before, {report.ran} run now): {counts}")
    for path in report.files:
        print(f"wrote {path}")
    return 1 if report.outcomes["error"] or report.outcomes["timeout"] else 0


def parser() -> argparse.ArgumentParser:
    """The command line: one sub-command per entry of :data:`COMMANDS`, with its flags."""
    p = ArgumentParser(prog="mpcpush", description=__doc__.splitlines()[0],
                       formatter_class=HelpFormatter)
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def add(name: str, fn: Command) -> argparse.ArgumentParser:
        doc = " ".join((fn.__doc__ or "").split())
        return sub.add_parser(name, help=doc, description=doc, formatter_class=HelpFormatter)

    add("planners", cmd_planners)
    add("examples", cmd_examples)
    add("robots", cmd_robots)
    sp = add("plan", cmd_plan)
    sp.add_argument("scenario", help="scenario JSON file, or a bundled example name")
    sp.add_argument("--planner", default="analytic", help="registry name (see `mpcpush planners`)")
    sp.add_argument("--out", type=path_arg("--out"), help="write the plan arrays to exactly this .npz file "
                    "(its directory must exist; an existing file is replaced, atomically)")
    sp.add_argument("--plot", type=path_arg("--plot"),
                    help="write COG, ZMP and reference per axis to this .png")
    sp = add("compare", cmd_compare)
    sp.add_argument("scenario", help="scenario JSON file, or a bundled example name")
    sp.add_argument("--planners", default=",".join(solvers.available_planners()),
                    help="comma-separated registry names (default: every available planner, "
                    "%(default)s)")
    sp.add_argument("--solver", help="QP solver of lmpc, preview-qp and herdt (a qpsolvers name; "
                    "default: the fastest installed)")
    sp.add_argument("--plot", type=path_arg("--plot"),
                    help="overlay COG and ZMP of every planner in this .png")
    sp.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    sp = add("walk", cmd_walk)
    sp.add_argument("scenario", nargs="?", help="scenario JSON file or bundled example name "
                    "(default: a straight walk from the robot's soles)")
    add_robot_flag(sp)
    sp.add_argument("--planner", default="analytic", help="registry name (see `mpcpush planners`)")
    sp.add_argument("--steps", type=int, help="steps of the generated walk (default 6)")
    sp.add_argument("--step-length", type=float, help="step length of the generated walk [m] "
                    "(default: the robot's, builtin 0.17; at most the legs' reach, builtin about 0.28)")
    sp.add_argument("--dt", type=float, help="planner period [s] (default: the scenario's)")
    add_run_flags(sp)
    sp = add("push", cmd_push)
    add_robot_flag(sp)
    sp.add_argument("--mass", type=float,
                    help="object mass [kg] (default: the robot's, builtin 5; 0: no object, the hands "
                    "push air)")
    sp.add_argument("--friction", type=float, default=0.3, help="object-floor friction (default 0.3)")
    sp.add_argument("--planner", default="analytic", help="registry name (see `mpcpush planners`)")
    sp.add_argument("--mode", default="force", help="force (impedance, replanned steps) or position "
                    "(fixed steps planned in advance, the paper's Fig. 1 baseline)")
    sp.add_argument("--gait", default="stop-and-push",
                    help="stop-and-push (the paper's: push in double support, then step without "
                    "pushing) or continuous (push while walking, steps from the object's progress)")
    sp.add_argument("--duration", type=float, default=20.0, help="simulated time [s] (default 20)")
    sp.add_argument("--distance", type=float,
                    help="object's near face ahead of the soles [m] (default: the robot's, builtin "
                    "0.28; within the arms' reach)")
    sp.add_argument("--disturb", metavar="T0:T1:FORCE",
                    help="a constant FORCE >= 0 [N] on the object toward the robot (-x) between T0 "
                    "and T1 [s], whatever the object does: above the floor friction mu m g it "
                    "drives the object into the robot, also while the hands are off it (a person "
                    "holding the object is --hold)")
    sp.add_argument("--hold", metavar="T0:T1[:FMAX]",
                    help="a person holds the object between T0 and T1 [s]: it resists motion with "
                    "up to FMAX [N] (default: the desired pushing force, which stops the push) and "
                    "never pushes it toward the robot")
    add_run_flags(sp)
    sp = add("render", cmd_render)
    sp.add_argument("run_dir", type=path_arg("run_dir"), metavar="RUN_DIR",
                    help="output directory of mpcpush push or walk (summary.json, log.npz)")
    add_video_flags(sp, required=True)
    sp = add("sweep", cmd_sweep)
    sp.add_argument("spec", help="sweep TOML file, or a bundled sweep name (see `mpcpush examples`)")
    sp.add_argument("--out", type=path_arg("--out"), required=True,
                    help="output directory (runs/, results.csv)")
    sp.add_argument("--engine", choices=("local", "ray"), default="local",
                    help="local processes (default) or Ray (pip install \".[ray]\")")
    sp.add_argument("--workers", type=int, help="runs at the same time (default: the cores; "
                    "with Ray: the cluster's CPUs)")
    sp.add_argument("--address", help="join the running Ray cluster there (default: start a local Ray)")
    sp.add_argument("--run-timeout", type=float, metavar="S",
                    help="kill a run after S seconds (a 'timeout' row)")
    sp.add_argument("--retry-failed", action="store_true", help="run the error and timeout runs again")
    sp.add_argument("--quiet", action="store_true", help="no progress bar on stderr")
    return p


def _line(text: str) -> str:
    return " ".join(str(text).split())


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpcpush`` console script: the exit status of the command (0, 1),
    2 for bad input (one line on stderr), 130/143 for SIGINT/SIGTERM, 70 for a bug."""
    try:
        with signals_interrupt():
            args = parser().parse_args(argv)
            return COMMANDS[args.command](args)
    except MpcpushError as exc:
        print(f"mpcpush: error: {_line(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt as exc:
        name = exc.name if isinstance(exc, Interrupted) else "SIGINT"
        where = getattr(exc, "output_dir", None)
        tail = f"; {where} is incomplete (no summary.json, no partial file)" if where else ""
        print(f"mpcpush: interrupted by {name}{tail}", file=sys.stderr)
        return 143 if name == "SIGTERM" else 130
    except BrokenPipeError:  # `mpcpush planners | head -1`: the reader left, nothing to say
        with contextlib.suppress(OSError, ValueError):
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:  # the environment (disk full, a file vanished), not the input
        print(f"mpcpush: error: {_line(str(exc))}", file=sys.stderr)
        return 2
    except Exception as exc:  # the last resort: a bug, named as one
        print(f"mpcpush: internal error (a bug in mpcpush; please report it with the command "
              f"line): {type(exc).__name__}: {_line(str(exc))[:300]}", file=sys.stderr)
        return EX_SOFTWARE


if __name__ == "__main__":
    sys.exit(main())
