"""Sweep specifications: one TOML file naming a job, its base options and the options varied.

::

    description = "mass x planner"      # one line, listed by `mpcpush examples`
    job = "push"                        # "push" (PushOptions) or "walk" (WalkOptions)
    plots = false                       # the job's figures in every run directory
    [base]                              # any option of the job's options dataclass
    duration = 12.0
    disturbance = "12:20:30"            # strings parsed as on the command line
    impedance.desired_force = 70.0      # nested options by dotted path (or a [base.impedance] table)
    [axes]                              # a grid: one run per combination, first axis slowest
    mass = [5, 10, 20]
    planner = ["analytic", "lmpc"]

With ``samples = N`` (and ``seed = S``, default 0) at the top level the runs are N random draws
instead of a grid: each axis is then a list of choices (drawn uniformly) or a range
``{min = A, max = B}`` (uniform in [A, B], integers for an integer option). Options are
addressed by their path in the options dataclass (its fields, nested dataclasses by dotted
path), so an option added to a job is sweepable with no sweep code; ``"none"`` sets an optional
option to ``None``. A walk sweep may name a ``scenario`` (a JSON file, relative to the spec, or a
bundled example name); without it each run walks a generated straight line.

:func:`load_sweep` validates everything before any run, as a scenario is: the structure, each
base value and each axis value (constructing the options dataclass with it), then every run of
the expansion; the errors are raised together in one :class:`SweepSpecError`, each with its path
(``axes.mass[2]=-1: must be > 0 kg; base.planner='x': unknown planner 'x'; ...``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
import math
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from tqdm import tqdm

import mpcpush
from mpcpush.errors import MpcpushError, ScenarioError
from mpcpush.input_files import MAX_TEXT_BYTES, parse_toml, read_text
from mpcpush.scenario.limits import LIMITS
from mpcpush.scenario.model import load_scenario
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
    problem,
    unwrap,
)

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
"""Bundled sweeps (``NAME.toml``) and scenarios (``NAME.json``)."""
TOP_KEYS = ("description", "job", "plots", "base", "axes", "samples", "seed", "scenario")
SHOW_CHECKS = 2000
"""Runs from which :func:`load_sweep` with ``progress`` shows a bar while it checks them."""
MAX_RUN_ERRORS = 10
"""Bad runs reported by name; the others are counted."""


class SweepSpecError(MpcpushError, ValueError):
    """A sweep specification is invalid; ``errors`` lists every problem with its path."""

    def __init__(self, errors: list[str]) -> None:
        self.errors = list(errors)
        super().__init__("; ".join(self.errors))


@dataclass(frozen=True)
class Axis:
    """One varied option.

    Attributes:
        path: dotted option path. values: the grid values or sample choices (converted to the
        option's type); raw: the same as written in the spec. low, high: a sampled range;
        integer: draw integers from it.
    """

    path: str
    values: tuple[Any, ...] = ()
    raw: tuple[Any, ...] = ()
    low: float | None = None
    high: float | None = None
    integer: bool = False

    def draw(self, rng: Any) -> Any:
        """One random value (``rng``: a ``numpy.random.Generator``)."""
        if self.values:
            return self.values[int(rng.integers(len(self.values)))]
        assert self.low is not None and self.high is not None
        if self.integer:
            return int(rng.integers(int(self.low), int(self.high) + 1))
        return float(rng.uniform(self.low, self.high))


@dataclass(frozen=True)
class Run:
    """One run of a sweep.

    Attributes:
        index: position in the sweep. job: job name. options: the complete options
        (``options.resolved().to_dict()``: a robot's defaults filled in). inputs: job inputs
        besides the options (a walk's scenario).
        point: the value of each axis in this run. run_id: hash naming its directory.
    """

    index: int
    job: str
    options: Mapping[str, Any]
    inputs: Mapping[str, Any]
    point: Mapping[str, Any]
    run_id: str

    def label(self) -> str:
        """``mass=5.0, planner='lmpc'``: the axis values of the run."""
        return ", ".join(f"{k}={v!r}" for k, v in self.point.items())


@dataclass(frozen=True)
class SweepSpec:
    """A validated sweep: the job, its base options, the axes and every run.

    Attributes:
        job: job name. description: one line. plots: write the job's figures in each run.
        base: option path -> value (converted). axes: the varied options. samples: number of
        random draws (``None``: a grid). seed: of the draws. inputs: job inputs (walk scenario).
        runs: the expanded runs, validated. duplicates: random draws dropped as repeats of an
        earlier one. source: where the spec came from.
    """

    job: str
    description: str
    plots: bool
    base: Mapping[str, Any]
    axes: tuple[Axis, ...]
    samples: int | None
    seed: int
    inputs: Mapping[str, Any]
    runs: tuple[Run, ...]
    duplicates: int = 0
    source: str = ""


def run_hash(job: str, options: Mapping[str, Any], inputs: Mapping[str, Any]) -> str:
    """The name of a run's directory: 16 hex digits of the SHA-256 of the canonical JSON of
    the job name, its complete options, its inputs and the mpcpush version."""
    payload: dict[str, Any] = {"job": job, "options": options, "mpcpush": mpcpush.__version__}
    if inputs:
        payload["inputs"] = inputs
    text = json.dumps(payload, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def bundled_sweeps() -> dict[str, str]:
    """Bundled sweep name -> its description."""
    out = {}
    for path in sorted(EXAMPLES.glob("*.toml")):
        try:
            out[path.stem] = str(parse_toml(path.read_text(), "SPEC", str(path)).get("description", ""))
        except ScenarioError:
            out[path.stem] = "(invalid TOML)"
    return out


# --- the spec -----------------------------------------------------------------------------


def _read(source: str | Path) -> tuple[dict[str, Any], Path, str]:
    if "\0" in str(source):
        raise SweepSpecError([f"SPEC={str(source)!r}: a path cannot hold a NUL character"])
    path = Path(source)
    if not (path.exists() or path.is_symlink()):
        bundled = EXAMPLES / f"{source}.toml"
        if "/" in str(source) or not bundled.is_file():
            names = ", ".join(bundled_sweeps()) or "none"
            raise SweepSpecError([f"SPEC={str(source)!r}: no such file, nor a bundled sweep "
                                  f"(bundled: {names})"])
        path = bundled
    try:  # a regular file of at most MAX_TEXT_BYTES, UTF-8, TOML
        raw = parse_toml(read_text(path, "SPEC", MAX_TEXT_BYTES, "sweep spec"), "SPEC", str(path))
    except ScenarioError as exc:
        raise SweepSpecError([str(exc)]) from None
    return raw, path.parent, str(path)


def load_sweep(source: str | Path | Mapping[str, Any], root: Path | None = None,
               progress: bool = False) -> SweepSpec:
    """Read (a TOML file, a bundled sweep name, or a dict) and validate a sweep spec completely.

    Relative scenario paths are taken from the spec's folder (``root`` for a dict). Raises
    :class:`SweepSpecError` with every error found; a sweep of more than
    ``limits.max_sweep_runs`` runs before any is expanded. ``progress``: a bar on stderr while
    the runs of a large sweep are checked.
    """
    if isinstance(source, Mapping):
        raw, folder, name = dict(source), root or Path.cwd(), "<dict>"
    else:
        raw, folder, name = _read(source)
    return _parse(raw, folder, name, progress)


def _parse(raw: dict[str, Any], folder: Path, name: str, progress: bool = False) -> SweepSpec:
    errors: list[str] = []
    for key in raw:
        if key not in TOP_KEYS:
            errors.append(f"{key}={raw[key]!r}: not a sweep key (known: {', '.join(TOP_KEYS)})")
    kinds = job_kinds()
    job = raw.get("job")
    if not isinstance(job, str) or job not in kinds:
        raise SweepSpecError([*errors, f"job={job!r}: expected one of {list(kinds)}"])
    kind = kinds[job]
    description = raw.get("description", "")
    if not isinstance(description, str):
        errors.append(f"description={description!r}: expected a string")
    plots = raw.get("plots", False)
    if not isinstance(plots, bool):
        errors.append(f"plots={plots!r}: expected true or false")
        plots = False
    if "plots" in hints_of(kind.options):
        kind = dataclasses.replace(kind, fixed={**kind.fixed, "plots": plots})
    samples, seed = raw.get("samples"), raw.get("seed", 0)
    if samples is not None and (isinstance(samples, bool) or not isinstance(samples, int) or samples < 1):
        errors.append(f"samples={samples!r}: expected a whole number of runs >= 1")
        samples = None
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        errors.append(f"seed={seed!r}: expected an integer >= 0")
        seed = 0
    elif "seed" in raw and samples is None and "samples" not in raw:
        errors.append(f"seed={seed!r}: only with samples = N (a grid is not random)")
    inputs = _inputs(raw, job, folder, errors)
    tables = {}
    for section in ("base", "axes"):
        table = raw.get(section, {})
        if not isinstance(table, Mapping):
            errors.append(f"{section}={table!r}: expected a table")
            table = {}
        tables[section] = flatten(kind.options, table, "", section, errors)
    before = len(errors)
    base = _base_values(kind, tables["base"], errors)
    base_ok = len(errors) == before
    axes = _axes(kind, tables["axes"], samples is not None, errors)
    for axis in axes:
        if axis.path in tables["base"]:
            errors.append(f"axes.{axis.path}: also set in base (an axis sets it in every run)")
    size = samples if samples is not None else math.prod(len(a.values) for a in axes)
    if size > LIMITS.max_sweep_runs:  # before any run is expanded
        where = f"samples={samples}" if samples is not None else \
            "axes=" + " x ".join(f"{a.path}[{len(a.values)}]" for a in axes)
        errors.append(f"{where}: {size} runs; a sweep has at most {LIMITS.max_sweep_runs} "
                      "(limits.max_sweep_runs)")
        raise SweepSpecError(errors)
    runs, duplicates = _runs(kind, base, axes, samples, seed, inputs, errors, base_ok, progress)
    if errors:
        raise SweepSpecError(errors)
    return SweepSpec(job, description, plots, base, tuple(axes), samples, seed, inputs, tuple(runs),
                     duplicates, name)


def _inputs(raw: Mapping[str, Any], job: str, folder: Path, errors: list[str]) -> dict[str, Any]:
    if "scenario" not in raw:
        return {}
    value = raw["scenario"]
    if job != "walk":
        errors.append(f"scenario={value!r}: only a walk sweep takes a scenario")
        return {}
    if not isinstance(value, str):
        errors.append(f"scenario={value!r}: expected a JSON file or a bundled example name")
        return {}

    path = folder / value
    if not path.is_file() and (EXAMPLES / f"{value}.json").is_file():
        path = EXAMPLES / f"{value}.json"
    try:
        return {"scenario": load_scenario(path).to_dict()}
    except MpcpushError as exc:
        errors.append(f"scenario={value!r}: {exc}")
        return {}


def _base_values(kind: JobKind, values: Mapping[str, Any], errors: list[str]) -> dict[str, Any]:
    """Each base value converted, and checked alone on the defaults."""
    out: dict[str, Any] = {}
    for path, value in values.items():
        try:
            converted = convert(option_type(kind.options, path), value, kind.parsers)
        except ValueError as exc:
            errors.append(f"base.{path}={value!r}: {exc}")
            continue
        try:
            build(kind, {path: converted})
        except BUILD_ERRORS as exc:
            errors.append(f"base.{path}={value!r}: {_reason(exc, path)}")
            continue
        out[path] = converted
    return out


def _reason(exc: Exception, path: str) -> str:
    """The reason of ``exc`` if it is about ``path``, else the whole error with its path."""
    where, reason = problem(exc)
    return reason if where == path else described(exc)


def _axes(kind: JobKind, table: Mapping[str, Any], sampled: bool, errors: list[str]) -> list[Axis]:
    axes = []
    for path, value in table.items():
        hint = option_type(kind.options, path)
        where = f"axes.{path}"
        if isinstance(value, Mapping) and sampled:
            axis = _range(path, hint, value, errors)
            if axis is not None:
                axes.append(axis)
            continue
        if not isinstance(value, list) or not value:
            form = "a non-empty list of choices or a range {min = A, max = B}" if sampled else \
                "a non-empty list of values"
            errors.append(f"{where}={value!r}: expected {form}")
            continue
        converted: list[Any] = []
        seen: dict[str, int] = {}
        for i, v in enumerate(value):
            try:
                c = convert(hint, v, kind.parsers)
            except ValueError as exc:
                errors.append(f"{where}[{i}]={v!r}: {exc}")
                continue
            key = json.dumps(c, sort_keys=True)
            if key in seen and not sampled:
                errors.append(f"{where}[{i}]={v!r}: repeats {where}[{seen[key]}] (the same run twice)")
            seen.setdefault(key, i)
            converted.append(c)
        if len(converted) == len(value):
            axes.append(Axis(path, tuple(converted), tuple(value)))
    return axes


def _range(path: str, hint: Any, value: Mapping[str, Any], errors: list[str]) -> Axis | None:
    where = f"axes.{path}"
    inner = unwrap(hint)[0]
    if inner not in (int, float):
        errors.append(f"{where}={dict(value)!r}: a range needs a numeric option; give a list of choices")
        return None
    if set(value) != {"min", "max"}:
        errors.append(f"{where}={dict(value)!r}: expected a range {{min = A, max = B}}")
        return None
    lo, hi = value["min"], value["max"]
    bad = [k for k, v in (("min", lo), ("max", hi)) if isinstance(v, bool) or not isinstance(
        v, int if inner is int else (int, float))]
    for k in bad:
        errors.append(f"{where}.{k}={value[k]!r}: expected {'an integer' if inner is int else 'a number'}")
    if bad:
        return None
    if not lo < hi:
        errors.append(f"{where}={dict(value)!r}: needs min < max")
        return None
    return Axis(path, raw=(lo, hi), low=float(lo), high=float(hi), integer=inner is int)


def _runs(kind: JobKind, base: Mapping[str, Any], axes: list[Axis], samples: int | None, seed: int,
          inputs: Mapping[str, Any], errors: list[str], base_ok: bool,
          progress: bool = False) -> tuple[list[Run], int]:
    """Check the base together, each axis value on the (valid part of the) base, then expand
    and check each run if no error was found."""
    varied = {a.path for a in axes}
    if base_ok:
        try:
            build(kind, base)
        except BUILD_ERRORS as exc:
            if problem(exc)[0] not in varied:  # else an axis sets that option in every run
                errors.append(f"base: {described(exc)}")
                return [], 0
    for axis in axes:
        checks: list[tuple[str, Any, Any]] = [(f"[{i}]", v, axis.raw[i]) for i, v in enumerate(axis.values)]
        if not axis.values:
            assert axis.low is not None and axis.high is not None
            checks = [(f".{k}", int(v) if axis.integer else v, raw)
                      for k, v, raw in (("min", axis.low, axis.raw[0]), ("max", axis.high, axis.raw[1]))]
        for where, value, raw in checks:
            try:
                build(kind, {**base, axis.path: value})
            except BUILD_ERRORS as exc:
                errors.append(f"axes.{axis.path}{where}={raw!r}: {_reason(exc, axis.path)}")
    if errors:
        return [], 0
    if samples is None:
        points = [dict(zip((a.path for a in axes), combo, strict=True))
                  for combo in itertools.product(*(a.values for a in axes))]
    else:
        rng = np.random.default_rng(seed)
        points = [{a.path: a.draw(rng) for a in axes} for _ in range(samples)]
    runs: list[Run] = []
    seen: dict[str, int] = {}
    failed = duplicates = 0
    shown = progress and len(points) >= SHOW_CHECKS  # a second or more: a bar on stderr
    for k, point in enumerate(tqdm(points, desc="checking runs", unit="run", file=sys.stderr,
                                   disable=not shown, leave=False)):
        label = ", ".join(f"{p}={v!r}" for p, v in point.items())
        try:
            # complete: a robot's defaults in place of the options left None
            options = build(kind, {**base, **point}).resolved().to_dict()
        except BUILD_ERRORS as exc:
            failed += 1
            if failed <= MAX_RUN_ERRORS:
                errors.append(f"runs[{k}] ({label}): {described(exc)}")
            continue
        rid = run_hash(kind.name, options, inputs)
        if rid in seen:
            duplicates += 1
            if samples is None:
                errors.append(f"runs[{k}] ({label}): the same options as runs[{seen[rid]}]")
            continue
        seen[rid] = k
        runs.append(Run(len(runs), kind.name, options, dict(inputs), point, rid))
    if failed > MAX_RUN_ERRORS:
        errors.append(f"... and {failed - MAX_RUN_ERRORS} more bad runs")
    return runs, duplicates
