"""``mpcpush render RUN_DIR``: the video of a finished push or walk without simulating again.

:func:`render_directory` rebuilds the run's scene from its ``summary.json`` (the job's options,
:func:`run_scene`), checks that its MJCF text is the simulated one (the SHA-256 that
:mod:`mpcpush.output.recording` logged), and renders the logged qpos
(:func:`~mpcpush.output.video.render_run`): the frames equal the live video's, bit for bit.
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from mpcpush.errors import ScenarioError
from mpcpush.jobs.push import PushOptions, push_scene
from mpcpush.jobs.robot import job_robot
from mpcpush.jobs.walk import WalkOptions, walk_scene
from mpcpush.output.recording import VIDEO_LOG, Video, film, scene_digest
from mpcpush.scenario.validation import read_json
from mpcpush.sim.scene import Scene


def run_scene(summary: Mapping[str, Any]) -> Scene:
    """The scene a push or walk was simulated in, rebuilt from its ``summary.json``.

    Raises:
        ScenarioError: the summary's ``options`` are not those of a push or a walk.
    """
    options = summary.get("options")
    if not isinstance(options, Mapping):
        raise ScenarioError("options", None, "summary.json has no options of a push or walk run")
    if "scenario" in options:  # a walk records the scenario it walked with its options
        return walk_scene(WalkOptions.from_dict(options).robot)
    return push_scene(PushOptions.from_dict(options))


def render_directory(run_dir: str | Path, video: Video, progress: bool = False) -> Path:
    """Write the video of the push or walk in ``run_dir`` (its ``summary.json`` and
    ``log.npz``) without simulating; return the MP4's path (``progress``: a progress line on
    stderr).

    Raises:
        ScenarioError: ``run_dir`` is not a run's output directory, its log has no
            ``qpos_video``, the scene rebuilt from its summary differs from the simulated one,
            or the video cannot be written (:meth:`Video.check`).
    """
    run_dir = Path(run_dir)
    files = {name: run_dir / name for name in ("summary.json", "log.npz")}
    for name, path in files.items():
        if not path.is_file():
            raise ScenarioError("run_dir", str(run_dir), f"no {name}: not an output directory "
                                "of mpcpush push or walk")
    summary = read_json(files["summary.json"], "run_dir")  # as every input file: capped, UTF-8
    with np.load(files["log.npz"]) as npz:
        missing = [k for k in VIDEO_LOG if k not in npz]
        if missing:
            raise ScenarioError("run_dir", str(run_dir), f"log.npz has no {', '.join(missing)} "
                                "(simulated by an mpcpush that did not record them)")
        log = {k: npz[k] for k in npz.files}
    t_video, qpos, digest = log["t_video"], log["qpos_video"], str(log["scene_sha256"])
    summary = summary if isinstance(summary, Mapping) else {}
    scene = run_scene(summary)
    if scene_digest(scene.xml) != digest:
        raise ScenarioError("run_dir", str(run_dir), "the scene rebuilt from summary.json is not "
                            "the simulated one (its MJCF text differs: another mpcpush version?)")
    video.check()
    return film(scene.xml, t_video, qpos, log, run_sole(summary), video, progress=progress)


def run_sole(summary: Mapping[str, Any]) -> tuple[float, float]:
    """The sole (length, width) [m] of a run's robot, from its ``summary.json`` (its robot's
    profile when the summary does not list it)."""
    robot = summary.get("robot")
    if isinstance(robot, Mapping) and "sole" in robot:
        length, width = robot["sole"]
        return float(length), float(width)
    options = summary.get("options", {})
    sole = job_robot(str(options.get("robot", "builtin")) if isinstance(options, Mapping) else "builtin").sole
    return float(sole[0]), float(sole[1])
