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
from typing import TYPE_CHECKING, Any, NoReturn

import numpy as np

from mpcpush.cli_flags import (
    add_robot_flag,
    add_run_flags,
    add_video_flags,
    force_flag,
    path_arg,
    push_report,
    subparsers,
    suggestion,
)
from mpcpush.files import Interrupted, OutputDir, check_file_target, signals_interrupt, write_file
from mpcpush.jobs.outcome import describe, exit_code, mm, plan_verdict
from mpcpush.models.robots import known_robots
from mpcpush.output.video import VIDEO_SIZE, parse_size, select_gl_backend
from mpcpush.planning.options import check_planner_names
from mpcpush.planning.scenario_plan import plan
from mpcpush.scenario.gait import PHASES
from mpcpush.scenario.model import load_scenario

from . import __version__, solvers
from .errors import MpcpushError, ScenarioError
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
    for name, spec in solvers.specs().items():
        if spec.broken:
            print(f"{name:12s} {'broken':12s} {spec.broken}")
            continue
        missing = spec.missing()
        state = "available" if not missing else f"missing {', '.join(missing)}"
        origin = "" if spec.source == "built-in" else f" [{spec.source}]"
        print(f"{name:12s} {state:12s} {spec.summary}{origin}")
    import qpsolvers  # start-up cost (~0.06 s, scipy.sparse): only for this list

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
    spec = solvers.specs().get(name)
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
        if args.camera != "side":
            raise ScenarioError("camera", args.camera, "given without --video FILE.mp4")
        return None
    select_gl_backend()  # before mujoco is imported (by the jobs)
    from mpcpush.output.recording import Video  # mujoco: after the backend is chosen

    return Video(args.video, VIDEO_SIZE if args.video_size is None else parse_size(args.video_size),
                 camera=args.camera)


@command("walk")
def cmd_walk(args: argparse.Namespace) -> int:
    """Walk the humanoid in MuJoCo on a planner's COG plan; write summary.json, log.npz and
    walk.png, and with --video an MP4 (exit 1 if it falls, 3 if it does not track its plan, 4 if
    the simulation diverges)."""
    video = video_of(args)
    # mujoco reads MUJOCO_GL once, when imported: the jobs come after video_of chose it
    from .cli_flags import check_rrd, walk_options
    from .jobs.walk import walk, walk_scene

    options, source = walk_options(args)
    rrd = None if args.rerun is None else check_rrd(args.rerun)
    result = walk(source, options, args.out, video=video)
    s = result.summary
    summary = s.to_dict()
    print(f"planner {s.planner}: {describe(summary)}, walked {s.distance:.3f} m (planned "
          f"{s.planned_distance:.3f} m) in {s.sim_time:.2f} s")
    print(f"COG error max {1e3 * s.com_tracking_error_max:.1f} mm, rms "
          f"{1e3 * s.com_tracking_error_rms:.1f} mm; ZMP margin min {mm(s.zmp_margin_measured_min_m)} "
          f"measured, {mm(s.zmp_margin_planned_min_m)} planned; sole slip max {mm(s.sole_slip_max_m)}, "
          f"landing error max {mm(s.landing_error_max_m)}; "
          f"max tilt {s.max_tilt_deg:.1f} deg; real-time factor {s.real_time_factor:.2f} "
          f"(the simulation; planning took {s.plan_solve_s:.2f} s)")
    files = list(result.files.values())
    if rrd is not None:
        from .output.rerun import write_rrd  # the rerun extra

        plan = {"plan_com": result.plan.com,
                "footsteps": np.array([[f.x, f.y] for f in result.timeline.footsteps])}
        files.append(write_rrd(rrd, walk_scene(options.robot).model, result.video_log["t_video"],
                               result.video_log["qpos_video"], result.log.arrays(),
                               options.body.sole, plan=plan))
    for path in files:
        print(f"wrote {path}")
    return exit_code(summary)


@command("push")
def cmd_push(args: argparse.Namespace) -> int:
    """Push an object in MuJoCo, replanning the gait from the hand force (the main job); write
    summary.json, log.npz and plots of Figs 7-10, and with --video an MP4 (exit 1 if the robot
    falls, 3 if it does not track its plan, 4 if the simulation diverges)."""
    video = video_of(args)
    # mujoco reads MUJOCO_GL once, when imported: the jobs come after video_of chose it
    from .cli_flags import check_rrd, push_options, wants_figures
    from .jobs.push import push_scene, run_push, write_outputs

    options = push_options(args)
    rrd = None if args.rerun is None else check_rrd(args.rerun)
    if args.viewer:
        from .sim.viewer import check_display  # mujoco: after video_of chose MUJOCO_GL

        check_display()  # before the output directory is made
    if video is not None:
        video.check()  # likewise
    with OutputDir(args.out) as out:
        result = run_push(options, progress=not args.quiet, viewer=args.viewer, video=video)
        written = write_outputs(result, out, figures=wants_figures(args))
    if rrd is not None:
        from .output.rerun import write_rrd  # the rerun extra

        written.append(write_rrd(rrd, push_scene(options).model, result.video_log["t_video"],
                                 result.video_log["qpos_video"], result.arrays, options.body.sole,
                                 PHASES))
    s = result.summary
    print(push_report(s))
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

    print(f"wrote {render_directory(args.run_dir, video, progress=not args.quiet)}")
    return 0


class ArgumentParser(argparse.ArgumentParser):
    """argparse whose errors are one line ``mpcpush: error: ...`` and exit 2 (no usage block)."""

    def error(self, message: str) -> NoReturn:
        """Exit 2 with one line naming the error (argparse calls it for a bad command line)."""
        msg = field_form(" ".join(message.split()))
        self.exit(2, f"mpcpush: error: {msg} (see `{self.prog} --help`)\n")

    def parse_args(self, args: Sequence[str] | None = None,  # type: ignore[override]
                   namespace: argparse.Namespace | None = None) -> argparse.Namespace:
        """As argparse's, but an unknown flag is reported against its subcommand's help, with
        the closest known flag (``--forse``: did you mean ``--force``?)."""
        parsed, extra = self.parse_known_args(args, namespace)
        if extra:
            sub = subparsers(self).get(getattr(parsed, "command", None) or "", self)
            unknown = next((a for a in extra if a.startswith("-")), extra[0])
            sub.error(f"unrecognized arguments: {' '.join(extra)}{suggestion(unknown, sub)}")
        return parsed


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
    got = re.search(r", got ('(?:[^'\\]|\\.)*')$", reason)  # a type function's "..., got 'x'"
    if got is not None:
        return f"{name}={got.group(1)}: {reason[:got.start()]}"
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
        print(f"mpcpush: sweep interrupted ({exc}); {exc.kept} of {exc.total} runs finished and "
              f"kept in {args.out}, the same command resumes", file=sys.stderr)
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
    p.add_argument("--version", action="version", version=f"mpcpush {__version__}")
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
    sp.add_argument("--planner", help="registry name (default analytic; see `mpcpush planners`)")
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
    sp.add_argument("--friction", type=float, help="object-floor friction (default 0.3)")
    sp.add_argument("--force", type=force_flag, metavar="N|adaptive",
                    help="desired pushing force f_xd of eq (3) [N] (impedance.desired_force; "
                    "default: the robot's, builtin 70); adaptive: lean into the object (--lean) with "
                    "a force rising until it moves (docs/pushing.md, Heavy pushes by leaning)")
    sp.add_argument("--lean", action="store_true",
                    help="lean into a heavy object: plan eq (1)'s full lean for --force (up to 4x what "
                    "the paper's plan carries), 1.2 s force ramps, the object 0.36 m ahead unless "
                    "--distance (docs/pushing.md, Heavy pushes by leaning)")
    sp.add_argument("--planner", help="registry name (default analytic; see `mpcpush planners`)")
    sp.add_argument("--mode", help="force (impedance, replanned steps) or position (fixed steps "
                    "planned in advance, the paper's Fig. 1 baseline) (default: force)")
    sp.add_argument("--gait",
                    help="stop-and-push (default; the paper's: push in double support, then step "
                    "without pushing) or continuous (push while walking, steps from the object's "
                    "progress)")
    sp.add_argument("--push-end", dest="push_end", metavar="{fixed,cap}",
                    help="when a pushing phase ends (stop-and-push gait, force mode): fixed (after "
                    "Tp, the paper's; default) or cap (once the hands reach the push cap, so "
                    "lighter objects cycle faster)")
    sp.add_argument("--duration", type=float, help="simulated time [s] (default 20)")
    sp.add_argument("--distance", type=float,
                    help="object's near face ahead of the soles [m] (default: the robot's, builtin "
                    "0.28; within the arms' reach)")
    sp.add_argument("--disturb", metavar="T0:T1:FORCE",
                    help="a constant FORCE >= 0 [N] on the object toward the robot (-x) between T0 "
                    "and T1 [s], whatever the object does: above the floor friction mu m g it "
                    "drives the object into the robot, also while the hands are off it (a person "
                    "holding the object is --hold)")
    sp.add_argument("--hold", metavar="T0:T1[:FMAX][:active]",
                    help="a person holds the object between T0 and T1 [s]: it resists motion with "
                    "up to FMAX [N] (default: the desired pushing force, which stops the push) and "
                    "never pushes it toward the robot; with :active the person pushes it toward "
                    "the robot with FMAX instead")
    sp.add_argument("--goal", metavar="X,Y,YAW_DEG",
                    help="steer the object's centre to (X, Y) [m] facing YAW_DEG [deg], world frame "
                    "(stop-and-push, force mode; docs/steering.md)")
    sp.add_argument("--path", metavar="FILE",
                    help="steer the object's centre along waypoints = [[x, y], ...] [m] (TOML or "
                    ".json; docs/steering.md)")
    add_run_flags(sp)
    sp = add("render", cmd_render)
    sp.add_argument("run_dir", type=path_arg("run_dir"), metavar="RUN_DIR",
                    help="output directory of mpcpush push or walk (summary.json, log.npz)")
    add_video_flags(sp, required=True)
    sp.add_argument("--quiet", action="store_true", help="no progress line on stderr")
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
