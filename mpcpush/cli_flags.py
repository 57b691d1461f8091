"""The command line's run flags: the flags of ``push`` and ``walk`` (and ``render``'s video
flags) and how they, over a ``--config`` run file, make the jobs' options; ``--rerun`` checked;
what ``push`` prints; the "did you mean" of an unknown flag.

A flag given on the command line sets one option path (``--force`` is
``impedance.desired_force``, ``--control-rate`` is ``loop.control_every``) over the run file's
value (:mod:`mpcpush.sweeps.run_file`); a flag not given leaves the file's value, or the
default. The flags of a run therefore have no argparse defaults: their help states them.

Importing this module does not import MuJoCo (the CLI parses with it before choosing
``MUJOCO_GL``); its run functions import the jobs, so call them after
:func:`mpcpush.cli.video_of`.
"""

from __future__ import annotations

import argparse
import difflib
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

from mpcpush.errors import FieldError, MpcpushError, ScenarioError
from mpcpush.examples import scenario_source
from mpcpush.jobs.outcome import describe, mm, newtons
from mpcpush.models.mjcf import SceneOptions
from mpcpush.models.robots import robot_profile
from mpcpush.scenario.limits import control_rates as rates

FLAG_PATHS = {"robot": "robot", "mass": "mass", "friction": "friction", "duration": "duration",
              "planner": "planner", "mode": "mode", "gait": "gait", "push_end": "push_end",
              "distance": "distance",
              "force": "impedance.desired_force", "steps": "steps", "step_length": "step_length",
              "dt": "dt"}
"""The flags (argparse destinations) that set one option path as they are."""


ADAPTIVE = "adaptive"
"""``--force adaptive``: the leaning controller's adaptive desired force (docs/pushing.md)."""


def force_flag(text: str) -> float | str:
    """``--force N|adaptive``: a force [N] or :data:`ADAPTIVE` (argparse refuses anything else)."""
    if text.strip().lower() == ADAPTIVE:
        return ADAPTIVE
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a force [N] or {ADAPTIVE!r}, got {text!r}") from None


def _given(args: argparse.Namespace) -> dict[str, Any]:
    return {path: getattr(args, dest) for dest, path in FLAG_PATHS.items()
            if getattr(args, dest, None) is not None}


def _file(args: argparse.Namespace, job: str) -> tuple[dict[str, Any], dict[str, Any]]:
    """(option values, table) of ``--config`` (empty without it)."""
    from mpcpush.sweeps.run_file import read_run_file, run_values  # the jobs, hence mujoco

    table = {} if args.config is None else read_run_file(args.config)
    return run_values(table, job), table


def _common(args: argparse.Namespace) -> dict[str, Any]:
    """The overrides of the flags walk and push share (pelvis push, control rate)."""
    # mujoco reads MUJOCO_GL once, when imported: the loop and jobs come after video_of chose it
    from mpcpush.jobs.provenance import options_to_dict
    from mpcpush.jobs.push_options import parse_pelvis_push
    from mpcpush.loop.closed_loop import LoopOptions

    out = _given(args)
    if args.push_robot is not None:
        out["push_robot"] = options_to_dict(parse_pelvis_push(args.push_robot))
    if args.control_rate is not None:
        out["loop.control_every"] = LoopOptions.at_rate(args.control_rate).control_every
    return out


def push_options(args: argparse.Namespace) -> Any:
    """The :class:`~mpcpush.jobs.push_options.PushOptions` of ``mpcpush push``'s ``args``."""
    # the jobs (mujoco): after video_of chose MUJOCO_GL
    from mpcpush.jobs.provenance import options_to_dict
    from mpcpush.jobs.push_options import parse_disturbance, parse_hold
    from mpcpush.sweeps.run_file import run_options

    adaptive = getattr(args, "force", None) == ADAPTIVE
    if adaptive:
        args = argparse.Namespace(**{**vars(args), "force": None})
    values, _ = _file(args, "push")
    overrides = _common(args)
    if args.disturb is not None:
        overrides["disturbance"] = options_to_dict(parse_disturbance(args.disturb))
    if args.hold is not None:
        merged = {**values, **overrides}
        force = merged.get("impedance.desired_force")
        if force is None:
            force = robot_profile(str(merged.get("robot", "builtin"))).push.desired_force
        overrides["hold"] = options_to_dict(parse_hold(args.hold, float(force)))
    steer = steer_flags(args)
    if steer is not None:
        overrides["steer"] = steer
    options = run_options("push", values, overrides)
    if adaptive or getattr(args, "lean", False):
        from mpcpush.jobs.heavy import lean_into  # the jobs (mujoco): after video_of

        options = lean_into(options, None if adaptive else options.impedance_params.desired_force)
    return options


def steer_flags(args: argparse.Namespace) -> dict[str, Any] | None:
    """The ``steer`` option of ``--goal`` / ``--path`` (docs/steering.md), ``None`` without."""
    from mpcpush.control.steer_path import parse_goal, read_path_file  # numpy, scipy: as the jobs

    goal, path = getattr(args, "goal", None), getattr(args, "path", None)
    if goal is not None and path is not None:
        raise ScenarioError("goal", goal, "give --goal or --path, not both")
    if goal is not None:
        return {"goal": list(parse_goal(goal))}
    if path is not None:
        return {"path": [list(p) for p in read_path_file(path)]}
    return None


def walk_options(args: argparse.Namespace) -> tuple[Any, Any]:
    """The :class:`~mpcpush.jobs.walk.WalkOptions` of ``mpcpush walk``'s ``args`` and the
    scenario to walk: the SCENARIO argument, else the run file's, else ``None`` (generated)."""
    from mpcpush.sweeps.run_file import run_options  # the jobs (mujoco): after video_of

    values, table = _file(args, "walk")
    overrides = {**_common(args), "progress": not args.quiet, "viewer": args.viewer}
    if args.figures is not None:
        overrides["plots"] = wants_figures(args)
    scenario: Any = table.get("scenario")
    if args.scenario is not None:
        scenario = args.scenario
    if isinstance(scenario, str):
        if args.config is not None and args.scenario is None and not scenario_source(scenario).exists():
            scenario = Path(args.config).parent / scenario  # relative to the run file
        scenario = scenario_source(str(scenario))
    if scenario is not None and {"steps", "step_length"} & set(_given(args)):
        raise ScenarioError("--steps/--step-length", str(args.scenario or args.config),
                            "generate a walk only without a SCENARIO")
    return run_options("walk", values, overrides), scenario


FIGURES = ("png", "none")
"""The values of ``--figures``: the job's PNG figures (the default), or none."""


def wants_figures(args: argparse.Namespace) -> bool:
    """Whether ``push``/``walk`` write their figures: ``--figures png`` or not given (a walk's run
    file may say ``plots = false``: :func:`walk_options`)."""
    return args.figures != "none"


def path_arg(flag: str) -> Callable[[str], Path]:
    """The type of a path argument ``flag`` (``--out``, ``--plot``, ``--video``, RUN_DIR): not
    empty (``Path("")`` is the working directory, which no output should silently become). Its
    error is an :class:`MpcpushError`, which argparse lets through: one ``FIELD=VALUE: reason``."""

    def parse(text: str) -> Path:
        if not text.strip():
            raise MpcpushError(str(FieldError(flag, text, "an empty path; name a file or directory")))
        return Path(text)

    return parse


def fixed(value: float, digits: int = 3) -> str:
    """``value`` with ``digits`` decimals, never ``-0.000`` (a value that rounds to zero)."""
    return f"{round(value, digits) + 0.0:.{digits}f}"


def push_report(s: Mapping[str, Any]) -> str:
    """The four lines ``mpcpush push`` prints of a push's summary ``s`` (every figure measured
    from the run's log: docs/metrics.md)."""
    lengths = s["step_lengths_measured_m"]
    steps = f"measured steps [{', '.join(fixed(x) for x in lengths)}] m" if lengths else "no step"
    what = f"{s['object_mass']:g} kg, mu = {s['friction']:g}" if s["object_mass"] else "no object"
    return (f"{s['mode']} mode, {what}, planner {s['planner']}: {describe(s)}; object moved "
            f"{fixed(s['object_displacement'])} m, {steps}, walking "
            f"{fixed(s['mean_walking_speed'])} m/s\n"
            f"ZMP margin min {mm(s['zmp_margin_measured_min_m'])} measured, "
            f"{mm(s['zmp_margin_planned_min_m'])} planned, "
            f"{mm(s['zmp_margin_planned_measured_force_min_m'])} planned with the measured hand "
            f"force; sole slip max {mm(s['sole_slip_max_m'])}, landing error max "
            f"{mm(s['landing_error_max_m'])}\n"
            f"in single support: hand force max {s['hand_force_single_support_max_n']:.1f} N, "
            f"object moved max {mm(s['object_motion_single_support_max_m'])}; hand force peak "
            f"{s['hand_force_peak_n']:.1f} N, tracking rms {newtons(s['hand_force_tracking_rms_n'])}\n"
            f"max tilt {s['max_tilt_deg']:.1f} deg, replans {len(s['replan_times_us'])}, "
            f"real-time factor {s['real_time_factor']:.2f}")


def add_robot_flag(sp: argparse.ArgumentParser) -> None:
    """The ``--robot`` flag of a command that simulates or models a robot (no argparse default:
    a run file may name the robot, :mod:`mpcpush.cli_flags`)."""
    sp.add_argument("--robot", metavar="NAME|PATH.toml",
                    help="the robot: builtin (default), g1, talos (`mpcpush robots`) or a robot "
                    "profile file; its profile sets the defaults of the robot-dependent options")


def control_rates() -> str:
    """The control rates below 500 Hz, as ``--control-rate``'s help lists them."""
    return ", ".join(f"{r:.6g}" for r in rates(SceneOptions().timestep)[1:])


def add_run_flags(sp: argparse.ArgumentParser) -> None:
    """The flags of a simulated run (``walk`` and ``push``): the pelvis push, the control rate,
    the viewer, the progress line, the output directory and the video."""
    sp.add_argument("--push-robot", metavar="T:DURATION:FX,FY",
                    help="push the robot's pelvis with the horizontal force (FX, FY) [N, world axes] "
                    "from T for DURATION [s]")
    sp.add_argument("--control-rate", type=float, metavar="HZ",
                    help="rate of the controller, IK, feed-forward and stabilizer [Hz] (default 500, "
                    f"every 2 ms MuJoCo step; {control_rates()} Hz: every 2, 3, 4 or 5 steps)")
    sp.add_argument("--config", type=path_arg("--config"), metavar="RUN.toml|RUN.json",
                    help="a run file: the options as in a sweep's [base] table (or a run's own "
                    "summary.json, to run it again); the flags given override it")
    sp.add_argument("--rerun", type=path_arg("--rerun"), metavar="FILE.rrd",
                    help="write the run as a rerun recording (bodies, object, forces, ZMP, support "
                    "polygons, COG and plan over the simulated time; open with `rerun FILE.rrd`; "
                    'needs pip install "mpcpush[rerun]")')
    sp.add_argument("--viewer", action="store_true", help="show the run in MuJoCo's viewer")
    sp.add_argument("--figures", choices=FIGURES,
                    help="png: write the run's figures into --out (default; matplotlib, about 1.5 s "
                    "of CPU after a 20 s push), none: only summary.json and log.npz")
    sp.add_argument("--quiet", action="store_true", help="no progress line on stderr")
    sp.add_argument("--out", type=path_arg("--out"), required=True, help="output directory")
    add_video_flags(sp)


def add_video_flags(sp: argparse.ArgumentParser, required: bool = False) -> None:
    """The ``--video`` and ``--video-size`` flags (``required``: ``render`` needs ``--video``)."""
    sp.add_argument("--video", type=path_arg("--video"), metavar="FILE.mp4", required=required,
                    help="write an H.264 MP4 of the run (30 fps, offscreen; time, phase, hand "
                    "force, ZMP, support polygon and COG drawn in; needs "
                    'pip install "mpcpush[video]")')
    sp.add_argument("--camera", default="side", choices=("side", "follow", "wide", "top", "turn"),
                    help="the video's camera: side (robot and object in view), follow (close on "
                    "the robot), wide (still, the whole run in view), top (from above) or turn "
                    "(beside the push, swinging with it through a steering run's turns)")
    sp.add_argument("--video-size", metavar="WxH", help="frame size of the video [px] (default 640x480)")


def check_rrd(path: Path) -> Path:
    """``--rerun FILE.rrd`` checked before any work (rerun-sdk installed, a writable name)."""
    from mpcpush.output.rerun import check_rrd as check  # the rerun extra (and mujoco)

    return check(path)


def suggestion(flag: str, sub: argparse.ArgumentParser) -> str:
    """`` (did you mean --force?)`` for an unknown ``flag`` close to one of ``sub``'s, else ``""``."""
    name = flag.split("=", 1)[0]
    known = [s for action in sub._actions for s in action.option_strings if s.startswith("--")]
    close = difflib.get_close_matches(name, known, n=1, cutoff=0.75)
    return f" (did you mean {close[0]}?)" if close else ""


def subparsers(parser: argparse.ArgumentParser) -> Mapping[str, argparse.ArgumentParser]:
    """The subcommands' parsers of ``parser`` by name."""
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            return dict(action.choices)
    return {}
