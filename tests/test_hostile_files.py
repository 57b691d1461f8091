"""Hostile files found after the first round of issue 28: TOML the parser cannot hold, model
files that name FIFOs, URDF limits that are not finite, models placo or MuJoCo refuse, hard
links and symbolic links where an output goes, and Ray workers started in a directory that
holds modules. Each is one line ``mpcpush: error: FIELD=VALUE: reason`` and exit 2, before any
simulated step, with the files outside the output untouched.
"""

from __future__ import annotations

import os
import re
import subprocess
from pathlib import Path

import pytest
from hang_guard import hang_guard
from test_robot_profiles import USER_TOML
from test_security import MARKER_MODULE, ONE_RUN, assert_one_line, mpcpush_script, run_cli

from mpcpush.errors import ScenarioError
from mpcpush.files import LOCK, DirLock
from mpcpush.models.humanoid import humanoid_urdf
from mpcpush.models.profile import ProfileError, load_profile_file

DEEP_TOML = "a = " + "[" * 100_000 + "]" * 100_000 + "\n"
"""Nested deeper than tomllib's recursion: a RecursionError inside the parser."""
LONG_INT_TOML = 'job = "push"\n[base]\nduration = ' + "9" * 5000 + "\n"
"""An integer of more digits than Python converts (4300): a ValueError inside the parser."""


def profile(tmp_path: Path, urdf: str, mjcf: str | None = None) -> Path:
    """The test robot profile (test_robot_profiles) with the URDF text ``urdf`` and, if given,
    the MJCF text ``mjcf`` as its ``model.mjcf``."""
    (tmp_path / "robot.urdf").write_text(urdf)
    toml = USER_TOML
    if mjcf is not None:
        (tmp_path / "robot.xml").write_text(mjcf)
        toml = toml.replace('urdf = "robot.urdf"', 'urdf = "robot.urdf"\nmjcf = "robot.xml"')
    path = tmp_path / "robot.toml"
    path.write_text(toml)
    return path


def push(tmp_path: Path, *argv: str) -> tuple[int, str]:
    """``mpcpush push`` of 0.5 s into ``tmp_path/out`` with ``argv``, in this process."""
    return run_cli("push", "--duration", "0.5", "--quiet", *argv, "--out", str(tmp_path / "out"))


@pytest.mark.parametrize("text, reason", [(DEEP_TOML, "nested too deeply"),
                                          (LONG_INT_TOML, "4300 digits")])
@pytest.mark.parametrize("where", ["sweep spec", "robot profile"])
def test_toml_the_parser_cannot_hold_is_one_line(tmp_path, text, reason, where) -> None:
    """A sweep spec or a robot profile nested 100 000 deep or holding a 5000-digit integer:
    ``not valid TOML``, exit 2 (not a RecursionError or ValueError from tomllib)."""
    path = tmp_path / "input.toml"
    path.write_text(text)
    if where == "sweep spec":
        rc, err = run_cli("sweep", str(path), "--quiet", "--out", str(tmp_path / "out"))
    else:
        rc, err = push(tmp_path, "--robot", str(path))
    assert rc == 2
    assert_one_line(err, "not valid TOML", reason)


@pytest.mark.parametrize("limit", ['upper="1e999"', 'lower="nan"', 'effort="inf"'])
def test_urdf_limit_that_is_not_finite_is_a_profile_error(tmp_path, limit) -> None:
    """A joint limit of inf or nan in the URDF names the joint and the limit (placo would
    refuse the model with a bare ValueError)."""
    key = limit.split("=")[0]
    urdf = re.sub(rf'{key}="[^"]+"', limit, humanoid_urdf(), count=1)
    rc, err = push(tmp_path, "--robot", str(profile(tmp_path, urdf)))
    assert rc == 2
    assert_one_line(err, "model.urdf=", f"limit {limit.replace(chr(34), chr(39))} is not a finite number")


def test_placo_refusing_the_urdf_is_a_profile_error(tmp_path, monkeypatch) -> None:
    """A URDF that passes the checks but that placo (pinocchio) cannot load is a ProfileError
    naming model.urdf."""
    import placo

    from mpcpush.wholebody.robot import load_profile_robot

    def refuse(*args: object) -> None:
        raise ValueError("The XML stream does not contain a valid URDF model.")

    monkeypatch.setattr(placo, "HumanoidRobot", refuse)
    with pytest.raises(ProfileError, match="placo cannot load it: The XML stream"):
        load_profile_robot(load_profile_file(profile(tmp_path, humanoid_urdf())))


@pytest.mark.parametrize("case", ["urdf mesh", "mjcf include", "mjcf meshdir", "mjcf texture"])
def test_model_files_that_are_fifos_are_refused_at_once(tmp_path, case) -> None:
    """A mesh, an included MJCF or a texture that is a FIFO: exit 2 within 5 s naming the file
    (MuJoCo would block reading it)."""
    fifo = tmp_path / "part.stl"
    os.mkfifo(fifo)
    urdf, mjcf = humanoid_urdf(), None
    if case == "urdf mesh":
        urdf = urdf.replace("</link>", '<visual><geometry><mesh filename="part.stl"/></geometry>'
                            "</visual></link>", 1)
    elif case == "mjcf include":
        mjcf = f'<mujoco><include file="{fifo}"/></mujoco>'
    elif case == "mjcf meshdir":
        mjcf = f'<mujoco><compiler meshdir="{tmp_path}"/><asset><mesh file="part.stl"/></asset></mujoco>'
    else:
        mjcf = f'<mujoco><asset><texture type="cube" fileleft="{fifo}"/></asset></mujoco>'
    with hang_guard():  # MuJoCo or placo opening the FIFO would block forever
        rc, err = push(tmp_path, "--robot", str(profile(tmp_path, urdf, mjcf)))
    assert rc == 2
    assert_one_line(err, "model.", f"names {str(fifo)!r}, which is a FIFO")


@pytest.mark.parametrize("mjcf", ["<robot/>", "<mujoco><worldbody/></mujoco>"])
def test_mjcf_without_a_body_is_a_profile_error(tmp_path, mjcf) -> None:
    """An MJCF in which MuJoCo finds no body is refused by name (not an AttributeError)."""
    rc, err = push(tmp_path, "--robot", str(profile(tmp_path, humanoid_urdf(), mjcf)))
    assert rc == 2
    assert_one_line(err, "model.mjcf=", "finds no body")


def test_lock_that_is_a_hard_link_is_refused_and_the_other_file_untouched(tmp_path) -> None:
    """A ``.mpcpush.lock`` that is a hard link to a file elsewhere is refused: writing the
    lock's JSON into it would change that file."""
    target = tmp_path / "precious.txt"
    target.write_text("keep me")
    out = tmp_path / "out"
    out.mkdir()
    os.link(target, out / LOCK)
    with pytest.raises(ScenarioError, match="hard link"):
        DirLock(out).acquire()
    assert target.read_text() == "keep me"


@pytest.mark.parametrize("command", ["push", "sweep"])
def test_out_that_is_a_symlink_is_refused(tmp_path, command) -> None:
    """``--out LINK`` to a directory elsewhere: refused in one line, nothing written there."""
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    (tmp_path / "out").symlink_to(elsewhere)
    if command == "push":
        rc, err = push(tmp_path)
    else:
        (tmp_path / "spec.toml").write_text(ONE_RUN)
        rc, err = run_cli("sweep", str(tmp_path / "spec.toml"), "--quiet", "--out", str(tmp_path / "out"))
    assert rc == 2
    assert_one_line(err, "--out=", "is a symbolic link")
    assert list(elsewhere.iterdir()) == []


def test_scenario_file_holding_a_json_string_is_not_a_name(tmp_path) -> None:
    """A scenario file whose JSON is the string ``"three_steps"`` is an error for walk as for
    plan, not the bundled example of that name."""
    path = tmp_path / "s.json"
    path.write_text('"three_steps"')
    for argv in (["plan", str(path)], ["walk", str(path), "--quiet", "--out", str(tmp_path / "out")]):
        rc, err = run_cli(*argv)
        assert rc == 2
        assert_one_line(err, "expected a JSON object")


def test_scenario_path_too_long_is_one_line(tmp_path) -> None:
    """A scenario path longer than the system's name limit: one line naming it."""
    rc, err = run_cli("plan", str(tmp_path / ("x" * 5000 + ".json")))
    assert rc == 2
    assert_one_line(err, "scenario=", "not a usable path")


@pytest.mark.slow
def test_ray_workers_import_nothing_from_the_working_directory(tmp_path) -> None:
    """A Ray sweep started where a ``scipy`` package lies: no Ray worker imports it (Ray puts
    the driver's working directory on its workers' sys.path unless the job has a working_dir)."""
    pytest.importorskip("ray")
    (tmp_path / "scipy").mkdir()
    (tmp_path / "scipy" / "__init__.py").write_text(MARKER_MODULE)
    (tmp_path / "spec.toml").write_text(ONE_RUN)
    done = subprocess.run([mpcpush_script(), "sweep", "spec.toml", "--engine", "ray", "--workers", "1",
                           "--quiet", "--out", "out"], cwd=tmp_path, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert sorted(p.name for p in tmp_path.rglob("MARKER-*")) == []
