"""The ``mpcpush`` command line: subcommands over the one planner registry.

Every subcommand maps its flags onto the library's dataclasses and calls the library; a bad
input prints one line ``mpcpush: error: ...`` and exits with status 2.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from . import solvers
from .errors import MpcpushError

Command = Callable[[argparse.Namespace], int]
COMMANDS: dict[str, Command] = {}


def command(name: str) -> Callable[[Command], Command]:
    def register(fn: Command) -> Command:
        COMMANDS[name] = fn
        return fn

    return register


EXAMPLES = Path(__file__).parent / "examples"


def example_path(name: str) -> Path:
    """Path of a bundled example scenario (``mpcpush/examples/NAME.json``)."""
    return EXAMPLES / f"{name}.json"


def scenario_source(arg: str) -> Path:
    """A scenario file path, or the name of a bundled example (``mpcpush examples``)."""
    path = Path(arg)
    if not path.exists() and example_path(arg).is_file():
        return example_path(arg)
    return path


@command("examples")
def cmd_examples(args: argparse.Namespace) -> int:
    """List the bundled example scenarios (usable by name in place of a file)."""
    import json

    for path in sorted(EXAMPLES.glob("*.json")):
        print(f"{path.stem:18s} {json.loads(path.read_text()).get('description', '')}")
    from .jobs.sweep_spec import bundled_sweeps

    for name, description in bundled_sweeps().items():
        print(f"{name:18s} (sweep: mpcpush sweep {name}) {description}")
    return 0


@command("planners")
def cmd_planners(args: argparse.Namespace) -> int:
    """List the registered planners and the QP solvers available on this machine."""
    import qpsolvers

    for name, spec in solvers.REGISTRY.items():
        missing = spec.missing()
        state = "available" if not missing else f"missing {', '.join(missing)}"
        print(f"{name:12s} {state:12s} {spec.summary}")
    print(f"QP solvers (qpsolvers): {', '.join(qpsolvers.available_solvers)}")
    return 0


@command("plan")
def cmd_plan(args: argparse.Namespace) -> int:
    """Plan a scenario, print a summary, optionally write the arrays and a plot."""
    from .planning import plan
    from .scenario import load_scenario

    sc = load_scenario(scenario_source(args.scenario))
    result = plan(sc, args.planner)
    err = np.abs(result.zmp - result.zmp_ref).max()
    print(f"planner {result.planner}: {len(result.t)} samples, t = {result.t[0]:.3f} .. "
          f"{result.t[-1]:.3f} s, {len(result.knots) - 1} sections, {len(result.events)} events")
    print(f"final COG [{result.com[-1, 0]:.4f}, {result.com[-1, 1]:.4f}] m, velocity "
          f"[{result.com_vel[-1, 0]:.2e}, {result.com_vel[-1, 1]:.2e}] m/s; max |ZMP - ref| "
          f"{err:.4f} m; min ZMP margin {np.min(result.zmp_margin):.4f} m")
    t = result.timings
    print(f"build {1e3 * t['build_s']:.3f} ms, solve {1e3 * t['solve_s']:.3f} ms "
          f"over {int(t['calls'])} calls")
    if args.out:
        print(f"wrote {result.save(args.out)}")
    if args.plot:
        from .figures import save_figure
        from .figures.plan import plan_figure

        print(f"wrote {save_figure(plan_figure(result), args.plot)}")
    return 0


@command("compare")
def cmd_compare(args: argparse.Namespace) -> int:
    """Run several planners on one scenario, print their differences to the analytic plan and the
    cross-validation checks (exit 1 if one fails)."""
    from .jobs.compare import checks, compare, format_checks, format_table, plot_overlay
    from .scenario import load_scenario

    sc = load_scenario(scenario_source(args.scenario))
    names = [n.strip() for n in args.planners.split(",") if n.strip()]
    for name in names:
        solvers.planner_class(name)  # unknown or unavailable names fail before any planning
    options = {name: {"solver": args.solver} for name in names if args.solver and
               name in ("lmpc", "preview-qp")}
    rows = compare(sc, names, options)
    print(format_table(rows))
    results = checks(rows, closed_loop=bool(sc.disturbances))
    print(format_checks(results))
    if args.plot:
        from .figures import save_figure

        print(f"wrote {save_figure(plot_overlay(sc, names, options), args.plot)}")
    return 0 if all(c.passed for c in results) else 1


@command("walk")
def cmd_walk(args: argparse.Namespace) -> int:
    """Walk the humanoid in MuJoCo on a planner's COG plan; write summary.json, log.npz and
    walk.png (exit 1 if it falls)."""
    from .errors import ScenarioError
    from .jobs.walk import WalkOptions, walk

    given = {k: v for k, v in (("steps", args.steps), ("step_length", args.step_length),
                               ("dt", args.dt)) if v is not None}
    if args.scenario is not None and ({"steps", "step_length"} & set(given)):
        raise ScenarioError("--steps/--step-length", args.scenario,
                            "generate a walk only without a SCENARIO")
    solvers.planner_class(args.planner)  # an unknown planner fails before anything runs
    options = WalkOptions(planner=args.planner, viewer=args.viewer, progress=not args.quiet,
                          **given)
    source = None if args.scenario is None else scenario_source(args.scenario)
    result = walk(source, options, args.out)
    s = result.summary
    outcome = f"FELL at {s.fell_at:.2f} s ({s.fall_reason})" if s.fell else "no fall"
    print(f"planner {s.planner}: {outcome}, walked {s.distance:.3f} m (planned "
          f"{s.planned_distance:.3f} m) in {s.sim_time:.2f} s")
    print(f"COG error max {1e3 * s.com_tracking_error_max:.1f} mm, rms "
          f"{1e3 * s.com_tracking_error_rms:.1f} mm; min ZMP margin {1e3 * s.min_zmp_margin:.1f} mm; "
          f"max tilt {s.max_tilt_deg:.1f} deg; real-time factor {s.real_time_factor:.2f}")
    for path in result.files.values():
        print(f"wrote {path}")
    return 1 if s.fell else 0


@command("push")
def cmd_push(args: argparse.Namespace) -> int:
    """Push an object in MuJoCo, replanning the gait from the hand force (the main job); write
    summary.json, log.npz and plots of Figs 7-10 (exit 1 if the robot falls)."""
    from .jobs.push import PushOptions, parse_disturbance, run_push, write_outputs

    options = PushOptions(mass=args.mass, friction=args.friction, duration=args.duration,
                          planner=args.planner, mode=args.mode, distance=args.distance,
                          disturbance=None if args.disturb is None else parse_disturbance(args.disturb))
    result = run_push(options, progress=not args.quiet, viewer=args.viewer)
    s = result.summary
    outcome = f"FELL at {s['fell_at']:.2f} s ({s['fall_reason']})" if s["fell"] else "no fall"
    steps = ", ".join(f"{x:.3f}" for x in s["step_lengths"]) or "none"
    print(f"{s['mode']} mode, {s['object_mass']:g} kg, mu = {s['friction']:g}, planner {s['planner']}: "
          f"{outcome}; object moved {s['object_displacement']:.3f} m, steps [{steps}] m, "
          f"walking {s['mean_walking_speed']:.3f} m/s")
    print(f"min ZMP margin {1e3 * s['min_zmp_margin']:.1f} mm, max tilt {s['max_tilt_deg']:.1f} deg, "
          f"replans {len(s['replan_times_us'])}, real-time factor {s['real_time_factor']:.2f}")
    for path in write_outputs(result, args.out):
        print(f"wrote {path}")
    return 1 if s["fell"] else 0


@command("sweep")
def cmd_sweep(args: argparse.Namespace) -> int:
    """Run a job over a grid or random samples of its options (SPEC: a TOML file or a bundled
    sweep name) on local processes or Ray; one directory per run, results.csv, figures; a
    sweep started again skips its finished runs (exit 1 if a run failed or timed out)."""
    from .jobs.sweep import SweepInterrupted, run_sweep
    from .jobs.sweep_engines import make_engine
    from .jobs.sweep_spec import load_sweep

    engine = make_engine(args.engine, args.workers, args.address, args.run_timeout)
    spec = load_sweep(args.spec)
    print(f"sweep {spec.source}: {len(spec.runs)} {spec.job} runs on {engine.name}", file=sys.stderr)
    try:
        report = run_sweep(spec, args.out, engine, progress=not args.quiet,
                           retry_failed=args.retry_failed)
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
    p = argparse.ArgumentParser(prog="mpcpush", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    sub.add_parser("planners", help=cmd_planners.__doc__)
    sub.add_parser("examples", help=cmd_examples.__doc__)
    sp = sub.add_parser("plan", help=cmd_plan.__doc__)
    sp.add_argument("scenario", help="scenario JSON file, or a bundled example name")
    sp.add_argument("--planner", default="analytic", help="registry name (see `mpcpush planners`)")
    sp.add_argument("--out", type=Path, help="write the plan arrays to this .npz file")
    sp.add_argument("--plot", type=Path, help="write COG, ZMP and reference per axis to this PNG")
    sp = sub.add_parser("compare", help=cmd_compare.__doc__)
    sp.add_argument("scenario", help="scenario JSON file, or a bundled example name")
    sp.add_argument("--planners", default=",".join(solvers.available_planners()),
                    help="comma-separated registry names (default: every available planner)")
    sp.add_argument("--solver", help="QP solver of the QP-based planners (qpsolvers name)")
    sp.add_argument("--plot", type=Path, help="overlay COG and ZMP of every planner in this PNG")
    sp = sub.add_parser("walk", help=cmd_walk.__doc__)
    sp.add_argument("scenario", nargs="?", help="scenario JSON file or bundled example name "
                    "(default: a straight walk from the robot's soles)")
    sp.add_argument("--planner", default="analytic", help="registry name (see `mpcpush planners`)")
    sp.add_argument("--steps", type=int, help="steps of the generated walk (default 6)")
    sp.add_argument("--step-length", type=float, help="step length of the generated walk [m] "
                    "(default 0.17, at most the legs' reach, about 0.28)")
    sp.add_argument("--dt", type=float, help="planner period [s] (default: the scenario's)")
    sp.add_argument("--viewer", action="store_true", help="show the run in MuJoCo's viewer")
    sp.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    sp.add_argument("--out", type=Path, required=True, help="output directory")
    sp = sub.add_parser("push", help=cmd_push.__doc__)
    sp.add_argument("--mass", type=float, default=5.0, help="object mass [kg] (default 5)")
    sp.add_argument("--friction", type=float, default=0.3, help="object-floor friction (default 0.3)")
    sp.add_argument("--planner", default="analytic", help="registry name (see `mpcpush planners`)")
    sp.add_argument("--mode", default="force", help="force (impedance, replanned steps) or position "
                    "(fixed steps planned in advance, the paper's Fig. 1 baseline)")
    sp.add_argument("--duration", type=float, default=20.0, help="simulated time [s] (default 20)")
    sp.add_argument("--distance", type=float, default=0.28,
                    help="object's near face ahead of the soles [m] (default 0.28, within the arms' reach)")
    sp.add_argument("--disturb", metavar="T0:T1:FORCE",
                    help="hold the object back with FORCE [N] between T0 and T1 [s]")
    sp.add_argument("--viewer", action="store_true", help="show the run in MuJoCo's viewer")
    sp.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    sp.add_argument("--out", type=Path, required=True, help="output directory")
    sp = sub.add_parser("sweep", help=cmd_sweep.__doc__)
    sp.add_argument("spec", help="sweep TOML file, or a bundled sweep name (see `mpcpush examples`)")
    sp.add_argument("--out", type=Path, required=True, help="output directory (runs/, results.csv)")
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


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``mpcpush`` console script."""
    args = parser().parse_args(argv)
    try:
        return COMMANDS[args.command](args)
    except MpcpushError as exc:
        print(f"mpcpush: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("mpcpush: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
