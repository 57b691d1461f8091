"""Figures of a push, a walk and a plan: built with the object API (the caller's backend kept),
one name per quantity, phases, replans, the disturbance and a fall where the log puts them,
the hand force filtered, and the top view's footprints and object outlines.

One 6 s push of the 5 kg box (the first push, held back by 10 N between 2 and 3 s, two steps,
the start of the second push) feeds the push figures.
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

import mpcpush
from mpcpush.examples import example_path
from mpcpush.jobs.push import PushOptions, object_box, run_push, write_outputs
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.lipm.model import GRAVITY
from mpcpush.output.figures import NAMES
from mpcpush.output.figures.push import push_figures
from mpcpush.output.figures.walk import walk_figure
from mpcpush.sim.perturbations import ObjectForce

OPTIONS = PushOptions(mass=5.0, duration=6.0, disturbance=ObjectForce(2.0, 3.0, 10.0))
DT = 0.002  # [s] between log rows
TIME_FIGURES = ("positions", "force", "zmp", "cog")


@pytest.fixture(scope="module")
def push():
    result = run_push(OPTIONS)
    return result.arrays, result.summary, result


@pytest.fixture(scope="module")
def figures(push) -> dict[str, Figure]:
    arrays, summary, _ = push
    return push_figures(arrays, summary, object_box(OPTIONS))


def time_axes(figures: dict[str, Figure]) -> list[Axes]:
    return [ax for name in TIME_FIGURES for ax in figures[name].axes]


def runs(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """[first time, last time + DT] of each run of True rows."""
    edges = np.diff(np.concatenate([[0], mask.astype(int), [0]]))
    return [(t[b], t[e - 1] + DT) for b, e in zip(np.flatnonzero(edges == 1),
                                                   np.flatnonzero(edges == -1), strict=True)]


def marked(ax: Axes, gid: str) -> list:
    return [a for a in (*ax.patches, *ax.lines) if a.get_gid() == gid]


def legend_texts(fig: Figure) -> list[str]:
    legends = [ax.get_legend() for ax in fig.axes]
    return [t.get_text() for legend in legends if legend is not None for t in legend.get_texts()]


def test_no_figure_module_uses_pyplot_or_sets_a_backend():
    """No mpcpush module imports matplotlib.pyplot or calls matplotlib.use."""
    package = Path(mpcpush.__file__).resolve().parent
    found = []
    for path in package.rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            names = ([a.name for a in node.names] if isinstance(node, ast.Import) else
                     [f"{node.module}.{a.name}" for a in node.names] if isinstance(node, ast.ImportFrom)
                     else [])
            found += [f"{path.name}: {n}" for n in names if n.startswith("matplotlib.pyplot")]
            if isinstance(node, ast.Attribute) and node.attr == "use" and \
                    getattr(node.value, "id", "") == "matplotlib":
                found.append(f"{path.name}: matplotlib.use")
    assert found == []


SCRIPT = """
import json, sys
import matplotlib
matplotlib.use("svg")
import numpy as np
from matplotlib.figure import Figure
import mpcpush.output.figures, mpcpush.output.figures.marks, mpcpush.output.figures.plan
import mpcpush.output.figures.push, mpcpush.output.figures.walk
from mpcpush.cli import example_path
from mpcpush.output.figures.plan import plan_figure, plans_figure
from mpcpush.output.figures.push import push_figures
from mpcpush.output.figures.walk import walk_figure
from mpcpush.jobs.walk import WalkOptions, walk
from mpcpush.planning.scenario_plan import plan

figures = dict(push_figures(dict(np.load(sys.argv[1])), json.loads(open(sys.argv[2]).read())))
figures["plan"] = plan_figure(plan(example_path("three_steps"), "analytic"))
figures["plans"] = plans_figure({"analytic": plan(example_path("three_steps"), "analytic")})
one = walk(None, WalkOptions(steps=1, progress=False, plots=False))
figures["walk"] = walk_figure(one, one.log.arrays())
print(json.dumps({
    "backend": matplotlib.get_backend(), "pyplot": "matplotlib.pyplot" in sys.modules,
    "figures": {k: isinstance(f, Figure) for k, f in figures.items()},
    "labels": {k: [t.get_text() for ax in f.axes if ax.get_legend()
                   for t in ax.get_legend().get_texts()] for k, f in figures.items()}}))
"""


@pytest.fixture(scope="module")
def fresh(push, tmp_path_factory) -> dict:
    """Every figure function called in a fresh process whose backend is svg (not Agg)."""
    out = tmp_path_factory.mktemp("figures")
    write_outputs(push[2], out)
    proc = subprocess.run([sys.executable, "-c", SCRIPT, str(out / "log.npz"),
                           str(out / "summary.json")], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout.strip().splitlines()[-1])


def test_figures_keep_the_callers_backend(fresh):
    """With the svg backend chosen before the figure modules are imported, building every push,
    walk and plan figure leaves it svg, loads no pyplot, and returns Figures."""
    assert fresh["backend"] == "svg" and not fresh["pyplot"]
    assert fresh["figures"] == dict.fromkeys(("positions", "force", "zmp", "cog", "top", "plan",
                                              "plans", "walk"), True)


def test_every_legend_entry_is_a_named_quantity(fresh):
    """Every legend entry of every figure (push, walk, plan) begins with a name of NAMES."""
    names = tuple(NAMES.values())
    odd = {k: [t for t in texts if not t.startswith(names)] for k, texts in fresh["labels"].items()}
    assert all(not v for v in odd.values()), odd


def test_one_name_per_channel_across_the_push_figures(push, figures):
    """Each plotted log channel carries the same legend name in every figure (a line is told by
    its data; the y of the expected and the virtual ZMP are equal, so told by x only): the plan's
    ZMP is the virtual ZMP in the COG and the ZMP figures alike."""
    arrays = push[0]
    channels = {f"{k}[{c}]": v[:, c] for k, v in arrays.items() if v.ndim == 2 and v.shape[1] in (2, 3)
                for c in range(2)} | {k: v for k, v in arrays.items() if v.ndim == 1}
    labels: dict[str, set[str]] = {}
    where: dict[str, set[str]] = {}
    for figure, fig in figures.items():
        for ax in fig.axes:
            for line in ax.lines:
                y = np.asarray(line.get_ydata(), dtype=float)
                match = [name for name, values in channels.items()
                         if y.shape == values.shape and np.array_equal(y, values, equal_nan=True)]
                if len(match) == 1 and not line.get_label().startswith("_"):
                    labels.setdefault(match[0], set()).add(line.get_label())
                    where.setdefault(match[0], set()).add(figure)
    assert all(len(v) == 1 for v in labels.values()), labels
    assert labels["zmp_plan[0]"] == {NAMES["zmp_virtual"]} and where["zmp_plan[0]"] >= {"cog", "zmp"}
    assert labels["zmp_expected[0]"] == {NAMES["zmp_expected"]}
    assert labels["zmp[1]"] == {NAMES["zmp"]} and "zmp" in where["zmp[1]"]  # y as well as x


def test_pushing_phases_shaded_where_the_log_says(push, figures):
    """In every time axes the pushing-phase shading spans exactly the rows of phase 3 (to 1e-9 s)."""
    arrays = push[0]
    expected = runs(arrays["t"], arrays["phase"] == 3)
    assert len(expected) == 2  # the first push and the start of the second
    for ax in time_axes(figures):
        got = sorted((p.get_x(), p.get_x() + p.get_width()) for p in marked(ax, "pushing"))
        assert np.allclose(got, expected, atol=1e-9)


def test_single_supports_shaded_where_one_sole_is_unloaded(push, figures):
    """The shaded single supports are exactly the runs of rows in which a sole carries less
    than 20 N of normal force (the contact solver's), after 10 ms (to 1e-9 s): at least the two
    steps of the 6 s run."""
    arrays = push[0]
    t = arrays["t"]
    unloaded = np.minimum(arrays["left_sole_force"][:, 2], arrays["right_sole_force"][:, 2]) < 20.0
    spans = sorted((p.get_x(), p.get_x() + p.get_width())
                   for p in marked(figures["zmp"].axes[0], "single_support"))
    expected = runs(t, unloaded & (t >= 0.01))
    assert len(expected) >= 2
    assert np.allclose(spans, expected, atol=1e-9)


def test_walk_single_supports_shaded_where_measured():
    """A 1-step walk's figure shades the rows in which a sole carries less than 20 N (after
    10 ms, to 1e-9 s), not the planned single supports: at least its two footsteps."""
    one = walk(None, WalkOptions(steps=1, progress=False, plots=False))
    arrays = {**one.log.arrays(), **one.contacts}
    t = arrays["t"]
    unloaded = np.minimum(arrays["left_sole_force"][:, 2], arrays["right_sole_force"][:, 2]) < 20.0
    figure = walk_figure(one, arrays)
    spans = sorted((p.get_x(), p.get_x() + p.get_width())
                   for p in marked(figure.axes[0], "single_support"))
    expected = runs(t, unloaded & (t >= 0.01))
    assert len(expected) >= 2
    assert np.allclose(spans, expected, atol=1e-9)


def test_replans_named_in_the_legend(push, figures):
    """Every time axes draws a line at each replan time and the legend names it a replan."""
    replans = push[0]["replan_t"]
    assert len(replans) == 1
    for ax in time_axes(figures):
        assert sorted(line.get_xdata()[0] for line in marked(ax, "replan")) == list(replans)
    for name in TIME_FIGURES:
        assert f"{NAMES['replan']} (push end)" in legend_texts(figures[name])


def test_disturbance_window_marked(figures):
    """Every time axes hatches the disturbance window 2-3 s, named with its force."""
    for ax in time_axes(figures):
        (window,) = marked(ax, "disturbance")
        assert (window.get_x(), window.get_x() + window.get_width()) == pytest.approx((2.0, 3.0))
    assert f"{NAMES['disturbance']} (−10 N on the object)" in legend_texts(figures["force"])


def test_fall_marked_where_it_happens(push):
    """Given a fall at 4.0 s, every time axes draws it at 4.0 s and the top view marks the
    measured COG of that instant."""
    arrays, summary, _ = push
    fell = push_figures(arrays, dict(summary, fell_at=4.0, fall_reason="trunk tilt"), object_box(OPTIONS))
    for ax in time_axes(fell):
        (line,) = marked(ax, "fall")
        assert line.get_xdata()[0] == 4.0
    (cross,) = marked(fell["top"].axes[0], "fall")
    i = int(np.searchsorted(arrays["t"], 4.0))
    assert np.allclose(np.ravel(cross.get_data()), arrays["com"][i, :2], atol=1e-12)


def test_force_is_drawn_raw_and_averaged_over_50_ms(push, figures):
    """The force figure draws f_x, its centred 25-sample (50 ms) mean, f_xd and mu m g."""
    arrays = push[0]
    lines = {line.get_label(): line for line in figures["force"].axes[0].lines}
    fx = arrays["hand_force"][:, 0]
    mean = np.convolve(fx, np.ones(25) / 25, mode="valid")  # rows 12 .. n - 13
    assert np.allclose(lines[NAMES["hand_force_mean"]].get_ydata()[12:-12], mean, atol=1e-9)
    assert np.array_equal(lines[NAMES["hand_force"]].get_ydata(), fx)
    assert np.array_equal(lines[NAMES["desired_force"]].get_ydata(), arrays["desired_force"])
    friction = next(v for k, v in lines.items() if k.startswith(NAMES["friction_force"]))
    assert friction.get_ydata()[0] == pytest.approx(0.3 * 5.0 * GRAVITY, rel=1e-12)


def test_top_view_outlines_the_object_at_each_push(push, figures):
    """The top view outlines the 0.8 x 0.7 m box where it stands when each push begins."""
    arrays = push[0]
    ax = figures["top"].axes[0]
    starts = [np.searchsorted(arrays["t"], t0) for t0, _ in runs(arrays["t"], arrays["phase"] == 3)]
    boxes = marked(ax, "object_outline")
    assert len(boxes) == len(starts) == 2
    for box, i in zip(boxes, starts, strict=True):
        centre = (box.get_x() + 0.5 * box.get_width(), box.get_y() + 0.5 * box.get_height())
        assert np.allclose(centre, arrays["object_pos"][i, :2], atol=1e-12)
        assert (box.get_width(), box.get_height()) == pytest.approx((OPTIONS.object.depth, 0.7))


def test_top_view_footprints_are_where_the_soles_stand_while_pushing(push, figures):
    """Each push's mid-time sole positions are footprint centres of the top view (to 1 mm)."""
    arrays = push[0]
    ax = figures["top"].axes[0]
    for side in ("left", "right"):
        prints = np.array([(p.get_x() + 0.5 * p.get_width(), p.get_y() + 0.5 * p.get_height())
                           for p in marked(ax, f"{side}_print")])
        assert len(prints) == 2  # where it started, and after its step
        for t0, t1 in runs(arrays["t"], arrays["phase"] == 3):
            sole = arrays[f"{side}_foot"][np.searchsorted(arrays["t"], 0.5 * (t0 + t1)), :2]
            assert np.linalg.norm(prints - sole, axis=1).min() < 1e-3, (side, t0)


def test_hold_window_marked(push):
    """A summary's hold window is hatched on every time axes, named with its force."""
    arrays, summary, _ = push
    held = push_figures(arrays, {**summary, "hold": {"t0": 1.0, "t1": 1.5, "max_force": 70.0}})
    for ax in time_axes(held):
        (window,) = marked(ax, "hold")
        assert (window.get_x(), window.get_x() + window.get_width()) == pytest.approx((1.0, 1.5))


def test_position_mode_force_plot_has_no_desired_force(push):
    """The position mode does not use f_xd: its force plot does not draw it."""
    arrays, summary, _ = push
    from mpcpush.output.figures.push import force_figure

    assert marked(force_figure(arrays, {**summary, "mode": "position"}).axes[0], "desired_force") == []


def test_virtual_zmp_is_drawn_unlike_the_replans(figures):
    """In cog.png the virtual ZMP's line style differs from the replans' lines."""
    ax = figures["cog"].axes[0]
    (virtual,), replans = marked(ax, "zmp_virtual"), marked(ax, "replan")
    assert replans and {r.get_linestyle() for r in replans} != {virtual.get_linestyle()}


def test_compare_figure_has_a_difference_panel():
    """compare.png's last panel draws each planner's COG minus the analytic COG [mm]."""
    from mpcpush.output.figures.plan import plans_figure

    plans = {name: mpcpush.plan(example_path("three_steps"), name)
             for name in ("analytic", "preview")}
    ax = plans_figure(plans).axes[-1]
    x = next(line for line in marked(ax, "com_difference") if line.get_label() == "preview, x")
    gap = 1e3 * (plans["preview"].com[:, 0] - plans["analytic"].com[:, 0])
    assert np.allclose(x.get_ydata(), gap, atol=1e-9)


def test_summary_records_a_hold():
    """A run with --hold records the hold in summary.json (not a null disturbance)."""
    from mpcpush.sim.perturbations import ObjectHold

    summary = run_push(PushOptions(duration=0.5, hold=ObjectHold(0.1, 0.3, 50.0))).summary
    assert summary["hold"] == {"t0": 0.1, "t1": 0.3, "max_force": 50.0, "active": False}
