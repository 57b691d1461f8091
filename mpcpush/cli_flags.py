"""The command line's run options: ``push``/``walk`` flags and ``--config`` run files mapped onto
the jobs' options, ``--rerun`` checked, and the "did you mean" of an unknown flag.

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
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mpcpush.errors import ScenarioError
from mpcpush.examples import scenario_source
from mpcpush.models.robots import robot_profile

FLAG_PATHS = {"robot": "robot", "mass": "mass", "friction": "friction", "duration": "duration",
              "planner": "planner", "mode": "mode", "gait": "gait", "distance": "distance",
              "force": "impedance.desired_force", "steps": "steps", "step_length": "step_length",
              "dt": "dt"}
"""The flags (argparse destinations) that set one option path as they are."""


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
    return run_options("push", values, overrides)


def walk_options(args: argparse.Namespace) -> tuple[Any, Any]:
    """The :class:`~mpcpush.jobs.walk.WalkOptions` of ``mpcpush walk``'s ``args`` and the
    scenario to walk: the SCENARIO argument, else the run file's, else ``None`` (generated)."""
    from mpcpush.sweeps.run_file import run_options  # the jobs (mujoco): after video_of

    values, table = _file(args, "walk")
    overrides = {**_common(args), "progress": not args.quiet, "viewer": args.viewer}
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
