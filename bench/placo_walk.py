"""How fast is the push loop against placo's own walking recipe on the same MuJoCo robot and scene?

placo's walk recipe (its documentation's and examples' humanoid walk: ``WalkPatternGenerator``
plans the COM over the supports, ``WalkTasks`` turns the trajectory into the feet, COM and
trunk tasks of a ``KinematicsSolver``, one ``solve(True)`` and ``update_kinematics`` per tick,
a soft joints task holding the arms and chest at home) drives the built-in robot of the
``mpcpush walk`` scene in MuJoCo: every tick the solver's joint positions go to the robot's
position servos (``ctrl``) and MuJoCo takes one 500 Hz step, nothing else (no feed-forward, no
stabiliser, no log). It walks the footsteps of ``mpcpush walk --steps N`` (placo's supports of
those footsteps, as ``bench/peer_placo.py`` builds them). Against it, in the same rounds (one
recipe walk, one ``mpcpush push`` and one ``mpcpush walk`` per round, in process, no outputs
written), the push (default options, ``--push-duration`` s) and the walk (``--steps``). *RTF*
is simulated time over the loop's wall time (the push's and the walk's ``real_time_factor``;
the recipe's loop from its first tick to the end of placo's trajectory, its plan apart),
*ratio* the push's (walk's) RTF over the recipe's in the same round, medians over the rounds.
The recipe's robot must stay up: its base height and x at the end are reported (open loop on
the servos, with no stabiliser, it walks ahead of its plan: with 6 steps its base is ~0.17 m
past the planned COM at the last landing, and it falls ~0.3 s after the trajectory's end).
After the rounds one more recipe walk times its tick's parts (the walk tasks' update, the IK
solve with ``update_kinematics``, the servo targets with ``mj_step``), to set beside the push's
own split (``bench/closed_loop.py``).

Run ``python bench/placo_walk.py [--rounds 3] [--steps 6] [--push-duration 8] [--quick] [--out DIR]``.
"""

from __future__ import annotations

import statistics
import time
from typing import Any

import mujoco
import placo
from common import Column, header, machine, parser, report, table, write_json
from peer_placo import PlacoWalk

from mpcpush.jobs.push import PushOptions, run_push
from mpcpush.jobs.walk import WalkOptions, prepare, walk, walk_scene
from mpcpush.sim.joint_map import JointMap
from mpcpush.sim.measurement import JointCommand
from mpcpush.sim.plant import Plant

NAME = "placo_walk"
TARGET = 0.5
"""Push RTF at least this share of the recipe's (issue 27)."""
PARTS = ("walk_tasks", "ik", "mujoco")
"""The recipe's tick, timed in its own run."""
LEGS = ("hip", "knee", "ankle")
"""Joints the walk tasks move; the others are held at home by the joints task."""


def recipe_walk(steps: int, timed: bool = False) -> dict[str, Any]:
    """placo's walk recipe on the ``mpcpush walk --steps`` footsteps, driving the MuJoCo robot;
    ``timed``: also the mean time per tick of its parts (the walk tasks' update, the IK solve
    with ``update_kinematics``, the servo targets with ``mj_step``) [µs]."""
    options = WalkOptions(steps=steps).resolved()
    sc, robot = prepare(None, options)
    scene = walk_scene()
    plant = Plant(scene, JointMap(robot.model, scene.model))
    dt = scene.dt
    t0 = time.perf_counter()
    walk = PlacoWalk.of(sc, robot)
    walk.parameters.walk_foot_height = float(options.step_height or 0.05)
    trajectory = walk.plan()
    plan_s = time.perf_counter() - t0
    solver = placo.KinematicsSolver(robot)
    solver.enable_velocity_limits(True)
    solver.dt = dt
    tasks = placo.WalkTasks()
    tasks.initialize_tasks(solver, robot)
    home = {n: float(robot.get_joint(n)) for n in robot.joint_names() if not any(k in n for k in LEGS)}
    joints = solver.add_joints_task()
    joints.set_joints(home)
    joints.configure("joints", "soft", 1.0)
    for _ in range(100):  # onto the trajectory's start, as the recipe does before it walks
        tasks.update_tasks_from_trajectory(trajectory, 0.0)
        solver.solve(True)
        robot.update_kinematics()
    plant.reset(JointCommand(robot.state.q.copy(), None))
    model, data = scene.model, scene.data
    pin_q, actuators = plant.jmap.pin_q, plant.jmap.mj_actuator
    ticks = int(trajectory.t_end / dt)
    clock, spent = time.perf_counter_ns, [0, 0, 0]
    wall = time.perf_counter()
    for k in range(ticks):
        if timed:
            a = clock()
        tasks.update_tasks_from_trajectory(trajectory, k * dt)
        if timed:
            b = clock()
        solver.solve(True)
        robot.update_kinematics()
        if timed:
            c = clock()
        data.ctrl[actuators] = robot.state.q[pin_q]
        mujoco.mj_step(model, data)
        if timed:
            spent[0] += b - a
            spent[1] += c - b
            spent[2] += clock() - c
    wall = time.perf_counter() - wall
    base = float(data.xpos[plant.jmap.root_body][2])
    return {
        "sim_s": ticks * dt,
        "wall_s": wall,
        "rtf": ticks * dt / wall,
        "plan_s": plan_s,
        "ticks": ticks,
        "tick_us": 1e6 * wall / ticks,
        "base_height_end": base,
        "x_end": float(data.xpos[plant.jmap.root_body][0]),
        "up": base > options.loop.fall.min_base_height,
        **({f"{name}_us": ns / 1e3 / ticks for name, ns in zip(PARTS, spent, strict=True)} if timed else {}),
    }


def push_run(duration: float) -> dict[str, Any]:
    s = run_push(PushOptions(duration=duration)).summary
    return {
        "sim_s": s["sim_time"],
        "wall_s": s["wall_time"],
        "rtf": s["real_time_factor"],
        "tick_us": 1e6 * s["wall_time"] / round(s["sim_time"] / 0.002),
        "fell": s["fell"],
    }


def walk_run(steps: int) -> dict[str, Any]:
    s = walk(options=WalkOptions(steps=steps)).summary.to_dict()
    return {
        "sim_s": s["sim_time"],
        "wall_s": s["wall_time"],
        "rtf": s["real_time_factor"],
        "tick_us": 1e6 * s["wall_time"] / round(s["sim_time"] / 0.002),
        "fell": s["fell"],
    }


COLUMNS = [
    Column("run", "run"),
    Column("sim_s", "sim s", "{:.1f}"),
    Column("wall_s", "loop wall s", "{:.2f}"),
    Column("tick_us", "µs/tick", "{:.0f}"),
    Column("rtf", "RTF", "{:.2f}"),
    Column("ratio", "RTF / recipe's", "{:.3f}"),
    Column("note", "note"),
]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=3, help="rounds of the three runs (default 3)")
    p.add_argument("--steps", type=int, default=6, help="steps of the walks (default 6)")
    p.add_argument("--push-duration", type=float, default=8.0, help="simulated push [s] (default 8)")
    args = p.parse_args(argv)
    if args.quick:
        args.rounds, args.steps, args.push_duration = 1, 2, 1.0
    info = machine()
    header("placo's walk recipe against the push and the walk (same robot, same scene)", info)
    runs: dict[str, list[dict[str, Any]]] = {"recipe": [], "push": [], "walk": []}
    for k in range(args.rounds):
        runs["recipe"].append(recipe_walk(args.steps))
        runs["push"].append(push_run(args.push_duration))
        runs["walk"].append(walk_run(args.steps))
        rtf = {name: rs[-1]["rtf"] for name, rs in runs.items()}
        print(
            f"  round {k + 1}: RTF recipe {rtf['recipe']:.2f}, push {rtf['push']:.2f},"
            f" walk {rtf['walk']:.2f}",
            flush=True,
        )
    rows = []
    for name, rs in runs.items():
        row: dict[str, Any] = {
            "run": name,
            **{key: statistics.median(r[key] for r in rs) for key in ("sim_s", "wall_s", "tick_us", "rtf")},
        }
        row["ratio"] = statistics.median(r["rtf"] / b["rtf"] for r, b in zip(rs, runs["recipe"], strict=True))
        if name == "recipe":
            up = all(r["up"] for r in rs)
            row["note"] = (
                f"plan {statistics.median(r['plan_s'] for r in rs) * 1e3:.0f} ms; base at "
                f"{rs[-1]['base_height_end']:.3f} m, x {rs[-1]['x_end']:.2f} m at the end"
                f" ({'up' if up else 'FELL'})"
            )
        else:
            row["note"] = "fell" if any(r["fell"] for r in rs) else ""
        rows.append(row)
    print(table(rows, COLUMNS))
    ratio = rows[1]["ratio"]
    verdict = "met" if ratio >= TARGET else "missed"
    print(f"\npush RTF / recipe RTF = {ratio:.3f} (target >= {TARGET}): {verdict}")
    parts = recipe_walk(args.steps, timed=True)
    split = ", ".join(f"{name} {parts[f'{name}_us']:.1f}" for name in PARTS)
    print(f"the recipe's tick in a timed run: {parts['tick_us']:.1f} µs ({split} µs)")
    payload = write_json(
        args.out, NAME, args, {"rows": rows, "runs": runs, "target": TARGET, "recipe_parts": parts}, info
    )
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
