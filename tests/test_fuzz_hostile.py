"""Hostile input of the classes of issue 28, generated: special files (FIFO, a link to
/dev/zero, directories, sockets, huge, empty or non-UTF-8 files) wherever a file is read, XML
with DTDs and entities, truncated or not XML, huge numbers in flags, scenarios and robot
profiles, sweep sizes and job types, symbolic links where outputs go, and modules in the
working directory.

The invariant of every case: exit 2 with exactly one ``mpcpush: error: FIELD=VALUE: reason``
line, or (input that is valid) the run reaches its first simulated step; never another exit
code for input at fault (70, a bug), never a traceback, never more than :data:`DEADLINE`
seconds before the first simulated step, never a file written or truncated outside the
output directory. Commands run in this process with the simulation replaced by a sentinel
raised at its first step (:class:`Started`), so a case costs its validation only.

The default suite runs a sample of each class (``test_hostile_sample``); ``-m slow`` runs
:data:`SLOW_CASES` per class and the working-directory modules (subprocesses, ~10 s each). With
``MPCPUSH_FUZZ_COUNTS=FILE`` the outcome counts are written to FILE (JSON) at the end.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import random
import signal
import socket
import subprocess
import time
from collections import Counter
from collections.abc import Callable, Iterator
from contextlib import redirect_stderr, redirect_stdout
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from conftest import example, save_fuzz_counts
from test_security import MARKER_MODULE, ONE_RUN, mpcpush_script, user_profile

from mpcpush.cli import main

DEADLINE = float(os.environ.get("MPCPUSH_FUZZ_DEADLINE", "5"))
"""Seconds a case may take before its first simulated step (or its error) [s]."""
SLOW_CASES = 80
"""Cases per class in the slow test."""
FAST_CASES = 4
"""Cases per class in the default suite."""
COUNTS: Counter[str] = Counter()
HUGE = ["1e308", "-1e308", "1e300", "1" + "0" * 400, "inf", "-inf", "nan", "1e-320", "-1", "0",
        "1e30", "-0"]


class Started(BaseException):
    """Raised in place of the first simulated step: the input passed every check."""


class Late(BaseException):
    """Raised by the alarm: the case took longer than DEADLINE."""


@dataclass
class Case:
    """A command line, with the files outside any output that it must leave as they were."""

    argv: list[str]
    kind: str
    guarded: list[Path] = field(default_factory=list)


def _digest(path: Path) -> str:
    if path.is_dir():
        return "dir:" + ",".join(sorted(p.name for p in path.iterdir()))
    return hashlib.sha256(path.read_bytes()).hexdigest() if path.exists() else "missing"


@pytest.fixture(scope="module", autouse=True)
def _write_counts() -> Iterator[None]:
    yield
    save_fuzz_counts(COUNTS)


@pytest.fixture
def no_simulation(monkeypatch) -> None:
    """The closed loop and the sweep engines raise :class:`Started` instead of running."""
    from mpcpush.loop import closed_loop
    from mpcpush.sweeps import engines

    def started(*args: object, **kwargs: object) -> None:
        raise Started

    monkeypatch.setattr(closed_loop, "run_loop", started)
    monkeypatch.setattr(engines.LocalEngine, "run", started)


def run_case(case: Case) -> None:
    """Run ``case`` and check the invariant (module docstring)."""
    before = {p: _digest(p) for p in case.guarded}
    err = io.StringIO()
    previous = signal.signal(signal.SIGALRM, lambda *_: (_ for _ in ()).throw(Late()))
    signal.setitimer(signal.ITIMER_REAL, DEADLINE)
    t0 = time.monotonic()
    try:
        with redirect_stdout(io.StringIO()), redirect_stderr(err):
            try:
                rc: int | str = main(case.argv)
            except SystemExit as exc:
                rc = exc.code if isinstance(exc.code, int) else 2
            except Started:
                rc = "started"
    except Late:
        pytest.fail(f"{case.kind}: no error and no first step after {DEADLINE:g} s: {case.argv}")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    lines = err.getvalue().splitlines()
    assert "Traceback" not in err.getvalue(), (case.argv, err.getvalue())
    assert rc in (2, "started", 0, 1, 3), (case.kind, case.argv, rc, err.getvalue())
    if rc == 2:
        assert len(lines) == 1 and lines[0].startswith("mpcpush: error: ") and "=" in lines[0], \
            (case.kind, case.argv, lines)
    elif rc in (1, 3):  # only a plan: it left the support or missed its reference
        assert case.argv[0] == "plan" and len(lines) == 1, (case.argv, lines)
    assert {p: _digest(p) for p in case.guarded} == before, (case.kind, case.argv)
    COUNTS[f"{case.kind}: {rc if rc != 0 else 'ok'}"] += 1
    COUNTS[f"{case.kind}: slowest ms"] = max(COUNTS[f"{case.kind}: slowest ms"],
                                            int(1e3 * (time.monotonic() - t0)))


# --- the classes ------------------------------------------------------------------------------


def _special(rng: random.Random, tmp: Path, name: str) -> Path:
    """A file that is not a small regular UTF-8 file, named ``name``."""
    path = tmp / name
    kind = rng.choice(["fifo", "zero", "dir", "socket", "huge", "empty", "latin1", "dangling",
                       "loop", "urandom"])
    if kind == "fifo":
        os.mkfifo(path)
    elif kind == "zero":
        path.symlink_to("/dev/zero")
    elif kind == "urandom":
        path.symlink_to("/dev/urandom")
    elif kind == "dir":
        path.mkdir()
    elif kind == "socket":
        sock = socket.socket(socket.AF_UNIX)
        os.chdir(tmp)  # the socket's path length limit: bind a short relative name
        try:
            sock.bind(name)
        finally:
            sock.close()
    elif kind == "huge":
        with open(path, "wb") as f:
            f.truncate(rng.choice([2_000_000, 50_000_000, 2**40]))
    elif kind == "empty":
        path.write_bytes(b"")
    elif kind == "latin1":
        path.write_bytes(b'{"x": "caf\xe9"}\nname = "\xff"\n')
    elif kind == "dangling":
        path.symlink_to(tmp / "nowhere")
    else:
        path.symlink_to(path)  # a loop
    return path


def special_files(rng: random.Random, tmp: Path) -> Case:
    where = rng.choice(["profile", "walk-profile", "plan", "walk", "sweep", "urdf", "mjcf",
                        "sweep-scenario"])
    out = str(tmp / "out")
    if where in ("profile", "walk-profile"):
        path = _special(rng, tmp, "robot.toml")
        cmd = "push" if where == "profile" else "walk"
        return Case([cmd, "--robot", str(path), "--quiet", "--out", out], "special files")
    if where in ("plan", "walk"):
        path = _special(rng, tmp, "scenario.json")
        return Case([where, str(path)] + ([] if where == "plan" else ["--quiet", "--out", out]),
                    "special files")
    if where == "sweep":
        return Case(["sweep", str(_special(rng, tmp, "spec.toml")), "--out", out], "special files")
    if where == "sweep-scenario":
        _special(rng, tmp, "sc.json")
        (tmp / "spec.toml").write_text('job = "walk"\nscenario = "sc.json"\n')
        return Case(["sweep", str(tmp / "spec.toml"), "--out", out], "special files")
    from mpcpush.models.humanoid import humanoid_urdf

    profile = user_profile(tmp, humanoid_urdf())
    _special(rng, tmp, "model.xml")
    key = "urdf" if where == "urdf" else "mjcf"
    text = profile.read_text().replace('urdf = "robot.urdf"', 'urdf = "robot.urdf"\nmjcf = "model.xml"'
                                       if key == "mjcf" else 'urdf = "model.xml"')
    profile.write_text(text)
    return Case(["push", "--robot", str(profile), "--quiet", "--out", out], "special files")


def xml(rng: random.Random, tmp: Path) -> Case:
    from mpcpush.models.humanoid import humanoid_urdf

    urdf = humanoid_urdf()
    head = '<?xml version="1.0"?>\n'
    name = '<robot name="'
    kind = rng.choice(["laughs", "external", "parameter", "doctype", "truncated", "garbage",
                       "root", "limit", "utf16"])
    if kind == "laughs":
        levels = rng.randint(2, 9)
        ents = '<!ENTITY e0 "lol">' + "".join(f'<!ENTITY e{k} "{f"&e{k - 1};" * 10}">'
                                               for k in range(1, levels))
        text = f"{head}<!DOCTYPE robot [{ents}]>\n" + urdf.replace(name, f'{name}&e{levels - 1};', 1)
    elif kind == "external":
        target = rng.choice(["file:///etc/passwd", "file:///dev/zero", "http://127.0.0.1:9/x"])
        text = (f'{head}<!DOCTYPE robot [<!ENTITY x SYSTEM "{target}">]>\n'
                + urdf.replace(name, f"{name}&x;", 1))
    elif kind == "parameter":
        text = f'{head}<!DOCTYPE robot [<!ENTITY % p SYSTEM "file:///etc/passwd"> %p;]>\n' + urdf
    elif kind == "doctype":
        text = f"{head}<!DOCTYPE robot>\n{urdf}"
    elif kind == "truncated":
        text = urdf[: rng.randint(len(urdf) // 10, 9 * len(urdf) // 10)]
    elif kind == "garbage":
        text = "".join(rng.choice("<>&;/=\"' abcxyz\n") for _ in range(rng.randint(1, 400)))
    elif kind == "root":
        text = rng.choice(["<mujoco/>", "<robot2 name='x'/>", "<html><body/></html>"])
    elif kind == "limit":
        text = urdf.replace('lower="', f'lower="{rng.choice(["abc", "", "1e999x", "--1"])}', 1)
    else:
        text = ""
    profile = user_profile(tmp, text)
    if kind == "utf16":
        (tmp / "robot.urdf").write_bytes(urdf.encode("utf-16"))
    if rng.random() < 0.3:  # the same text as the profile's MJCF
        (tmp / "model.xml").write_text(text)
        (tmp / "robot.urdf").write_text(urdf)
        profile.write_text(profile.read_text().replace('urdf = "robot.urdf"',
                                                       'urdf = "robot.urdf"\nmjcf = "model.xml"'))
    return Case(["push", "--robot", str(profile), "--quiet", "--out", str(tmp / "out")], "xml")


PUSH_FLAGS = ["--mass", "--friction", "--duration", "--distance", "--control-rate"]
PROFILE_NUMBERS = [("[fall]", "min_base_height"), ("[soles]", "length"), ("[soles]", "width"),
                   ("[gains.legs]", "kp"), ("[palms]", None)]
SCENARIO_FIELDS = [("timing", "single_support"), ("timing", "double_support"),
                   ("timing", "final_stop"), ("timing", "start"), ("timing", "initial_stop"),
                   (None, "com_height"), (None, "gravity"), (None, "dt")]


def huge_numbers(rng: random.Random, tmp: Path) -> Case:
    value = rng.choice(HUGE)
    out = str(tmp / "out")
    where = rng.choice(["push", "perturbation", "walk", "scenario", "profile", "kick"])
    if where == "push":
        return Case(["push", rng.choice(PUSH_FLAGS), value, "--quiet", "--out", out], "huge numbers")
    if where == "perturbation":
        flag, parts = rng.choice([("--disturb", ["0.1", "0.3", "20"]), ("--hold", ["0.1", "0.3", "20"]),
                                  ("--push-robot", ["0.1", "0.2", "10,0"])])
        parts[rng.randrange(len(parts))] = value if rng.random() < 0.7 else f"{value},{value}"
        return Case(["push", flag, ":".join(parts), "--quiet", "--out", out], "huge numbers")
    if where == "walk":
        flag = rng.choice(["--steps", "--step-length", "--dt"])
        return Case(["walk", flag, value, "--quiet", "--out", out], "huge numbers")
    if where in ("scenario", "kick"):
        sc = example(rng.choice(["three_steps", "replan_shorter", "disturbed"]))
        number = json.loads(value) if value not in ("inf", "-inf", "nan") else float(value)
        if where == "kick":
            sc["disturbances"] = [{"t": rng.choice([0.0, 0.5, 2.0]), "com_vel_delta": [number, 0.0]}]
        else:
            table, key = rng.choice(SCENARIO_FIELDS)
            (sc[table] if table else sc)[key] = number
        path = tmp / "sc.json"
        path.write_text(json.dumps(sc, allow_nan=True))
        return Case(["plan", str(path)], "huge numbers")
    from mpcpush.models.humanoid import humanoid_urdf

    profile = user_profile(tmp, humanoid_urdf())
    section, key = rng.choice(PROFILE_NUMBERS)
    text = profile.read_text()
    if key is None:
        text = text.replace("size = [0.09, 0.09, 0.04]", f"size = [{value}, 0.09, 0.04]")
    elif f"{key} = " in text.split(section, 1)[1].split("[", 1)[0]:
        head, rest = text.split(section, 1)
        old = next(line for line in rest.splitlines() if line.startswith(f"{key} = "))
        text = head + section + rest.replace(old, f"{key} = {value}", 1)
    else:
        text = text.replace(section, f"{section}\n{key} = {value}", 1)
    profile.write_text(text)
    return Case(["push", "--robot", str(profile), "--quiet", "--out", out], "huge numbers")


def sweep_sizes(rng: random.Random, tmp: Path) -> Case:
    kind = rng.choice(["samples", "grid", "job", "seed", "valid"])
    if kind == "samples":
        n = rng.choice([10**5, 10**6, 10**9, 2**63 - 1, 10_001, 10**6 + rng.randint(0, 99)])
        text = f'job = "push"\nsamples = {n}\n[axes]\nmass = {{min = 1, max = 30}}\n'
    elif kind == "grid":  # beyond limits.max_sweep_runs (5 000), or a few runs
        big = rng.random() < 0.8
        axes = {"mass": [1 + k for k in range(rng.randint(101, 300) if big else rng.randint(1, 5))],
                "friction": [round(0.05 + 0.004 * k, 3) for k in range(100 if big else 3)],
                "duration": [1.0 + k for k in range(rng.randint(1, 30) if big else 1)]}
        text = 'job = "push"\n[axes]\n' + "".join(f"{k} = {v}\n" for k, v in axes.items())
    elif kind == "job":
        job = rng.choice(['["push"]', "1", "{a = 1}", '"Push"', "true", "1e308"])
        text = f"job = {job}\n"
    elif kind == "seed":
        text = f'job = "push"\nsamples = 3\nseed = {rng.choice(["-1", "1e308", "true", "[1]"])}\n'
    else:
        text = ONE_RUN
    (tmp / "spec.toml").write_text(text)
    return Case(["sweep", str(tmp / "spec.toml"), "--out", str(tmp / "out"), "--quiet"], "sweep sizes")


def symlinks(rng: random.Random, tmp: Path) -> Case:
    outside = tmp / "outside"
    outside.mkdir()
    precious = outside / "precious.txt"
    precious.write_text("keep me")
    out = tmp / "out"
    kind = rng.choice(["lock", "summary", "log", "figure", "plan-out", "plan-plot", "runs", "run",
                       "results", "walk-lock", "tmp"])
    guarded = [precious, outside]
    if kind in ("plan-out", "plan-plot"):
        link = tmp / ("link.npz" if kind == "plan-out" else "link.png")
        link.symlink_to(precious)
        flag = "--out" if kind == "plan-out" else "--plot"
        return Case(["plan", "three_steps", flag, str(link)], "symlinks", guarded)
    out.mkdir()
    name = {"lock": ".mpcpush.lock", "summary": "summary.json", "log": "log.npz", "figure": "cog.png",
            "results": "results.csv", "walk-lock": ".mpcpush.lock", "tmp": ".log.tmp-1-0.npz",
            "runs": "runs", "run": "runs"}[kind]
    if kind == "runs":
        (out / "runs").symlink_to(outside)
    elif kind == "run":
        (out / "runs").mkdir()
        (out / "runs" / "0123456789abcdef").symlink_to(outside)
    else:
        (out / name).symlink_to(precious)
    if kind in ("runs", "run", "results"):
        (tmp / "spec.toml").write_text(ONE_RUN)
        return Case(["sweep", str(tmp / "spec.toml"), "--out", str(out), "--quiet"], "symlinks", guarded)
    cmd = "walk" if kind == "walk-lock" else "push"
    return Case([cmd, "--duration" if cmd == "push" else "--steps", "1", "--quiet", "--out", str(out)],
                "symlinks", guarded)


CLASSES: dict[str, Callable[[random.Random, Path], Case]] = {
    "special files": special_files, "xml": xml, "huge numbers": huge_numbers,
    "sweep sizes": sweep_sizes, "symlinks": symlinks,
}


def _run_class(name: str, count: int, seed: int, factory: pytest.TempPathFactory) -> None:
    rng = random.Random(f"{name}-{seed}")
    cwd = os.getcwd()
    for _ in range(count):
        tmp = factory.mktemp("hostile")
        try:
            case = CLASSES[name](rng, tmp)
        finally:
            os.chdir(cwd)
        run_case(case)


@pytest.mark.parametrize("name", list(CLASSES))
def test_hostile_sample(name, tmp_path_factory, no_simulation) -> None:
    """A few cases of each class: one clean line or the first simulated step, within DEADLINE."""
    _run_class(name, FAST_CASES, 0, tmp_path_factory)


@pytest.mark.slow
@pytest.mark.parametrize("name", list(CLASSES))
def test_hostile_slow(name, tmp_path_factory, no_simulation) -> None:
    """SLOW_CASES cases of each class."""
    _run_class(name, SLOW_CASES, 1, tmp_path_factory)


@pytest.mark.slow
@pytest.mark.parametrize("module", ["multiprocessing.py", "numpy.py", "mujoco.py", "mpcpush.py",
                                    "concurrent/__init__.py"])
def test_working_directory_modules_slow(tmp_path, module) -> None:
    """A sweep and a plan started where a module of that name lies import it in no process."""
    path = tmp_path / module
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(MARKER_MODULE)
    (tmp_path / "spec.toml").write_text(ONE_RUN)
    for argv in (["sweep", "spec.toml", "--out", "out", "--quiet", "--workers", "1"],
                 ["plan", "three_steps"]):
        done = subprocess.run([mpcpush_script(), *argv], cwd=tmp_path, capture_output=True,
                              text=True, timeout=300)
        assert done.returncode == 0, (argv, done.stderr)
    assert sorted(p.name for p in tmp_path.rglob("MARKER-*")) == []
    COUNTS["working-directory modules: clean"] += 1
