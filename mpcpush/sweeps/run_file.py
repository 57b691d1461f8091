"""Run files: the options of one ``push`` or ``walk`` in a TOML or JSON file (``--config``).

A run file holds the keys of a sweep's ``[base]`` table (:mod:`mpcpush.sweeps.spec`) at its
top level: any option of the job's options dataclass by its dotted path or as a nested table,
strings parsed as on the command line::

    # push.toml: mpcpush push --config push.toml --out run
    mass = 10.0
    planner = "lmpc"
    hold = "8:12"                 # as --hold
    impedance.desired_force = 60.0

A run's own ``summary.json`` is a run file too: its ``options`` (the complete, resolved options)
run the same simulation again; a walk's also carry the ``scenario`` it walked. Flags given on
the command line override the file (:func:`run_options`, the ``overrides`` by option path).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from mpcpush.errors import MpcpushError, ScenarioError
from mpcpush.input_files import parse_toml, read_text
from mpcpush.jobs.provenance import options_to_dict
from mpcpush.scenario.validation import read_json
from mpcpush.sweeps.options import (
    BUILD_ERRORS,
    JobKind,
    build,
    convert,
    described,
    flatten,
    hints_of,
    job_kinds,
    option_type,
)

INPUTS = ("scenario",)
"""Keys of a run file besides the options: a walk's scenario (a file, a bundled example name,
or the scenario itself, as a walk's ``summary.json`` records it)."""


class RunFileError(MpcpushError, ValueError):
    """A run file cannot be read or names a bad option; the message names the file and key."""


def read_run_file(path: str | Path) -> dict[str, Any]:
    """The table of a ``.toml`` or ``.json`` run file (a ``summary.json``: its ``options``)."""
    path = Path(path)
    if not path.exists():
        raise RunFileError(f"--config {str(path)!r}: no such file")
    try:  # read as every input file is (mpcpush.input_files): regular, size-capped, UTF-8
        if path.suffix.lower() == ".json":
            raw: Any = read_json(path, "--config")
        else:
            raw = parse_toml(read_text(path, "--config", what="run file"), "--config", str(path))
    except ScenarioError as exc:
        raise RunFileError(f"--config {str(path)!r}: {exc.reason}") from None
    if not isinstance(raw, dict):
        raise RunFileError(f"--config {str(path)!r}: expected a table of options")
    if isinstance(raw.get("options"), dict) and "outcome" in raw:  # a run's summary.json
        raw = raw["options"]
    return dict(raw)


def _kind(job: str) -> JobKind:
    """The job's kind as the command line runs it (no option fixed, unlike a sweep's runs)."""
    kind = job_kinds()[job]
    return JobKind(kind.name, kind.options, kind.parsers)


def run_values(table: Mapping[str, Any], job: str, where: str = "--config") -> dict[str, Any]:
    """Option path -> converted value of a run file's table (its inputs left out); every bad key
    named in one :class:`RunFileError`."""
    kind = _kind(job)
    errors: list[str] = []
    options = {k: v for k, v in table.items() if k not in INPUTS}
    out: dict[str, Any] = {}
    for path, value in flatten(kind.options, options, "", where, errors).items():
        try:
            out[path] = convert(option_type(kind.options, path), value, kind.parsers)
        except ValueError as exc:
            errors.append(f"{where}.{path}={value!r}: {exc}")
    if errors:
        raise RunFileError("; ".join(errors))
    return out


def run_options(job: str, values: Mapping[str, Any], overrides: Mapping[str, Any]) -> Any:
    """The job's options dataclass from the defaults, a run file's ``values`` and the flags'
    ``overrides`` (both option path -> value; the flags win).

    An option that is ``None`` by default and filled from the robot (``impedance``, ``timing``)
    is, when only some of its fields are given, completed from the robot's value, so that
    ``--force 50`` changes the desired force alone.
    """
    kind = _kind(job)
    merged = {**values, **overrides}
    merged = {**_robot_fill(kind, merged), **merged}
    try:
        return build(kind, merged)
    except BUILD_ERRORS as exc:
        if isinstance(exc, MpcpushError) and not isinstance(exc, ScenarioError):
            raise
        raise RunFileError(described(exc)) from None


def _robot_fill(kind: JobKind, merged: Mapping[str, Any]) -> dict[str, Any]:
    """The robot's values of the nested options given only in part (see :func:`run_options`)."""
    hints = hints_of(kind.options)
    partial = {path.split(".")[0] for path in merged if "." in path and path.split(".")[0] not in merged}
    partial = {name for name in partial if name in hints}
    if not partial:
        return {}
    rest = {k: v for k, v in merged.items() if k.split(".")[0] not in partial}
    try:
        resolved = build(kind, rest).resolved()
    except BUILD_ERRORS:
        return {}  # the complete options raise the error, with its path
    fill: dict[str, Any] = {}
    for name in partial:
        value = getattr(resolved, name)
        if value is not None:
            errors: list[str] = []
            fill.update(flatten(kind.options, {name: options_to_dict(value)}, "", "", errors))
    return fill
