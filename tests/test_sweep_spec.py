"""Sweep specifications: every validation rule, the expansion, the run hash (no simulation)."""

from __future__ import annotations

import json

import pytest

from mpcpush.cli import main
from mpcpush.control.impedance import ImpedanceParams
from mpcpush.errors import ScenarioError
from mpcpush.jobs.push import PushOptions
from mpcpush.sweeps.spec import SweepSpecError, bundled_sweeps, load_sweep, run_hash


def errors(spec: dict) -> list[str]:
    """The validation errors of ``spec`` (which must be invalid)."""
    with pytest.raises(SweepSpecError) as info:
        load_sweep(spec)
    return info.value.errors


def push(**extra: object) -> dict:
    return {"job": "push", **extra}


def test_unknown_top_level_key() -> None:
    """A key that is not a sweep key is named with the known ones."""
    assert errors(push(axis={"mass": [5]})) == [
        "axis={'mass': [5]}: not a sweep key (known: description, job, plots, base, axes, samples, "
        "seed, scenario)"]


def test_unknown_job() -> None:
    """The job must be push or walk."""
    assert errors({"job": "dance"}) == ["job='dance': expected one of ['push', 'walk']"]


def test_unknown_option_path() -> None:
    """An option path that is not a field of the options (or of a nested dataclass) is named."""
    e = errors(push(base={"mas": 5.0, "impedance": {"stiffness": 3.0}}))
    assert e[0].startswith("base.mas=5.0: not an option of PushOptions (known: mass, friction,")
    assert e[1].startswith("base.impedance.stiffness=3.0: not an option of ImpedanceParams")


def test_sub_option_of_a_plain_option() -> None:
    """A dotted path below an option that has no sub-options is refused."""
    assert errors(push(base={"mass.value": 5.0})) == ["base.mass.value=5.0: mass has no sub-options"]


def test_base_value_of_the_wrong_type() -> None:
    """A string for a number, a number for a string, a float for an integer, each by path."""
    assert errors(push(base={"mass": "heavy", "planner": 3, "loop.control_every": 2.5})) == [
        "base.mass='heavy': expected a number", "base.planner=3: expected a string",
        "base.loop.control_every=2.5: expected an integer"]


def test_base_value_refused_by_the_options() -> None:
    """A value the options dataclass refuses carries its reason (unit included)."""
    assert errors(push(base={"duration": -1})) == ["base.duration=-1: must be > 0 s"]


def test_unknown_planner() -> None:
    """An unknown planner in base is named with the registry's names."""
    (e,) = errors(push(base={"planner": "x"}))
    assert e.startswith("base.planner='x': unknown planner 'x'; known planners: analytic")


def test_disturbance_string_parsed_like_the_cli() -> None:
    """``"T0:T1:FORCE"`` sets the disturbance; a malformed one is refused with the CLI's reason."""
    spec = load_sweep(push(base={"disturbance": "12:20:30"}))
    assert spec.runs[0].options["disturbance"] == {"t0": 12.0, "t1": 20.0, "force": 30.0}
    assert errors(push(base={"disturbance": "1:2"})) == [
        "base.disturbance='1:2': expected T0:T1:FORCE, three numbers [s, s, N]"]


def test_dotted_paths_and_tables_are_the_same_option() -> None:
    """``impedance.desired_force`` as a dotted key, a quoted dotted key or a table: one run id."""
    ids = {load_sweep(push(base=b)).runs[0].run_id for b in (
        {"impedance": {"desired_force": 60.0}}, {"impedance.desired_force": 60.0})}
    assert len(ids) == 1
    assert ids == {run_hash("push", PushOptions(impedance=ImpedanceParams(
        desired_force=60.0)).resolved().to_dict(), {})}


def test_axis_must_be_a_non_empty_list() -> None:
    """A grid axis is a non-empty list of values."""
    assert errors(push(axes={"mass": 5, "friction": []})) == [
        "axes.mass=5: expected a non-empty list of values",
        "axes.friction=[]: expected a non-empty list of values"]


def test_axis_value_of_the_wrong_type() -> None:
    """A wrong-typed axis value is named by its index."""
    assert errors(push(axes={"mode": ["force", 2]})) == ["axes.mode[1]=2: expected a string"]


def test_axis_value_refused_by_the_options() -> None:
    """Each axis value is checked on the base: the bad one is named by index with its reason."""
    assert errors(push(axes={"mass": [5, 10, -1], "mode": ["force", "walk"]})) == [
        "axes.mass[2]=-1: must be >= 0 kg (0: no object)",
        "axes.mode[1]='walk': expected one of ['force', 'position']"]


def test_repeated_axis_value() -> None:
    """A value given twice (5 and 5.0 are the same option) would be the same run twice."""
    assert errors(push(axes={"mass": [5, 10, 5.0]})) == [
        "axes.mass[2]=5.0: repeats axes.mass[0] (the same run twice)"]


def test_axis_also_in_base() -> None:
    """An option set in base and varied by an axis is refused."""
    assert errors(push(base={"mass": 5.0}, axes={"mass": [5, 10]})) == [
        "axes.mass: also set in base (an axis sets it in every run)"]


def test_bad_combination_names_the_run() -> None:
    """Values valid alone but not together are reported with the run index and its axis values."""
    (e,) = errors(push(axes={"depth": [0.9, 1.5], "friction": [0.3, 0.5]}))
    assert e.startswith("runs[1] (depth=0.9, friction=0.5): object.depth=0.9: a push at 0.950 m tips it")


def test_every_error_at_once_on_one_cli_line(tmp_path, capsys) -> None:
    """The command line prints all errors on one line and exits 2 before any run."""
    spec = tmp_path / "bad.toml"
    spec.write_text('job = "push"\n[base]\nplanner = "x"\n[axes]\nmass = [5, -1]\n')
    assert main(["sweep", str(spec), "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert err.startswith("mpcpush: error: base.planner='x': unknown planner 'x'")
    assert "; axes.mass[1]=-1: must be >= 0 kg (0: no object)" in err
    assert not (tmp_path / "out").exists()


def test_invalid_toml_and_missing_file(tmp_path) -> None:
    """A TOML syntax error and a path that is neither a file nor a bundled name are one line each."""
    bad = tmp_path / "bad.toml"
    bad.write_text("job = push\n")
    assert errors_of(str(bad))[0].startswith(f"SPEC={str(bad)!r}: not valid TOML:")
    assert errors_of("no_such_sweep")[0].startswith("SPEC='no_such_sweep': no such file, nor a bundled sweep")


def errors_of(source: str) -> list[str]:
    with pytest.raises(SweepSpecError) as info:
        load_sweep(source)
    return info.value.errors


def test_grid_expansion_first_axis_slowest() -> None:
    """A grid is every combination, in order, the first axis varying slowest."""
    spec = load_sweep(push(axes={"mass": [5, 10, 15], "mode": ["force", "position"]}))
    assert [(r.options["mass"], r.options["mode"]) for r in spec.runs] == [
        (m, mode) for m in (5.0, 10.0, 15.0) for mode in ("force", "position")]
    assert [r.index for r in spec.runs] == list(range(6))


def test_samples_reproducible_from_the_seed() -> None:
    """``samples = N`` draws N runs inside the ranges and among the choices, the same for the
    same seed and different for another."""
    axes = {"mass": {"min": 1, "max": 40}, "planner": ["analytic", "lmpc"],
            "loop.control_every": {"min": 1, "max": 3}}
    a, b, c = (load_sweep(push(samples=12, seed=s, axes=axes)) for s in (3, 3, 4))
    masses = [r.options["mass"] for r in a.runs]
    assert masses == [r.options["mass"] for r in b.runs] != [r.options["mass"] for r in c.runs]
    assert all(1.0 <= m <= 40.0 for m in masses)
    assert {r.options["loop"]["control_every"] for r in a.runs} <= {1, 2, 3}
    assert {r.options["planner"] for r in a.runs} <= {"analytic", "lmpc"}


def test_sample_rules() -> None:
    """samples must be >= 1, a range needs min < max and a numeric option, a seed needs samples."""
    assert errors(push(samples=0)) == ["samples=0: expected a whole number of runs >= 1"]
    assert errors(push(samples=2, axes={"mass": {"min": 5, "max": 5}})) == [
        "axes.mass={'min': 5, 'max': 5}: needs min < max"]
    assert errors(push(samples=2, axes={"planner": {"min": 1, "max": 2}})) == [
        "axes.planner={'min': 1, 'max': 2}: a range needs a numeric option; give a list of choices"]
    assert errors(push(seed=1)) == ["seed=1: only with samples = N (a grid is not random)"]
    assert errors(push(samples=2, axes={"mass": {"min": -3, "max": 5}})) == [
        "axes.mass.min=-3: must be >= 0 kg (0: no object)"]


def test_run_hash_is_the_complete_options() -> None:
    """The run id is the hash of the job, the complete options (the robot's defaults filled in)
    and the version: 5 and 5.0 name one run, any other option value another."""
    (r,) = load_sweep(push(base={"mass": 5})).runs
    complete = PushOptions(mass=5.0).resolved().to_dict()
    assert r.options == complete and None not in (complete["distance"], complete["impedance"])
    assert r.run_id == run_hash("push", complete, {})
    assert r.run_id != run_hash("push", PushOptions(mass=5.0, friction=0.31).resolved().to_dict(), {})
    assert r.run_id != run_hash("walk", complete, {})


def test_optional_option_set_to_none() -> None:
    """``"none"`` sets an optional option (the disturbance) to None, next to a string form."""
    spec = load_sweep(push(axes={"disturbance": ["none", "12:20:30"]}))
    assert [r.options["disturbance"] for r in spec.runs] == [None, {"t0": 12.0, "t1": 20.0, "force": 30.0}]


def test_walk_sweep_with_a_bundled_scenario() -> None:
    """A walk sweep takes a scenario (a bundled name here) and sets no progress line, no viewer."""
    spec = load_sweep({"job": "walk", "scenario": "three_steps", "axes": {"planner": ["analytic", "lmpc"]}})
    assert [r.options["planner"] for r in spec.runs] == ["analytic", "lmpc"]
    assert all(not r.options["progress"] and not r.options["viewer"] for r in spec.runs)
    assert spec.runs[0].inputs["scenario"]["com_height"] == pytest.approx(0.74)


def test_scenario_only_for_walk() -> None:
    """A push sweep takes no scenario."""
    assert errors(push(scenario="three_steps")) == [
        "scenario='three_steps': only a walk sweep takes a scenario"]


def test_bundled_sweep_listed_and_expanded(capsys) -> None:
    """``mpcpush examples`` lists the bundled sweep; it is 7 masses x 4 frictions x 2 planners x
    2 modes = 112 runs of 12 s (while mass 0 is refused by PushOptions, only that value fails)."""
    assert "push_map" in bundled_sweeps()
    assert main(["examples"]) == 0
    assert "push_map" in capsys.readouterr().out
    try:
        PushOptions(mass=0.0)
    except ScenarioError:
        assert errors_of("push_map") == ["axes.mass[0]=0: must be >= 0 kg (0: no object)"]
        return
    spec = load_sweep("push_map")
    assert len(spec.runs) == 112
    assert {r.options["duration"] for r in spec.runs} == {12.0}


def test_spec_values_are_json() -> None:
    """Every run's options are JSON (they are written to run.json and hashed)."""
    spec = load_sweep(push(axes={"mass": [5, 10]}))
    for r in spec.runs:
        assert json.loads(json.dumps(r.options)) == r.options
