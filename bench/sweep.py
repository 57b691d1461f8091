"""Sweep throughput: runs per minute of `mpcpush sweep` on 1 and 2 local workers and a local Ray.

The same sweep (``--runs`` push runs of ``--duration`` s, masses 5, 6, 7, ... kg, force mode,
analytic planner, no figures) runs on each engine into a fresh directory, in rounds (each round
runs every engine once, in turn, so that a change of the machine's load hits all of them), and
the medians over rounds are reported. *Startup* is the time until the workers are up and have
imported the jobs (process spawn for the local engine; ``ray.init`` and one warm-up task per
worker for Ray); *runs/min* counts the rest of the sweep's wall time (results table included),
*with startup* the whole of it. The tables of all engines are compared (every column but the
wall times: they must be equal). Each round first measures how many cores the machine gives
(two pure-Python loops at once against one: 2.0 on two idle cores), the ceiling of any speed-up
on a shared machine.

With ``--before REV`` every round also runs git revision REV's own ``bench/sweep.py`` (its tree
from ``git archive``, in a child process with that tree first on ``PYTHONPATH``) on the local
engines, one round each, right after this tree's: the ``× before`` column is this tree's
runs/min over REV's on the same engine, medians of the per-round ratios.

Run ``python bench/sweep.py [--runs 8] [--duration 6] [--rounds 2] [--engines local1,local2,ray]
[--before REV] [--quick] [--out DIR]``.
"""

from __future__ import annotations

import importlib.util
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

from common import Column, header, machine, parser, report, table, write_json

from mpcpush.sweeps.engines import make_engine
from mpcpush.sweeps.run import comparable, run_sweep
from mpcpush.sweeps.spec import load_sweep

NAME = "sweep"
ENGINES = {"local1": ("local", 1), "local2": ("local", 2), "ray": ("ray", 2)}
"""Candidate name -> (engine, workers)."""


def spec(runs: int, duration: float) -> dict[str, Any]:
    return {"job": "push", "base": {"duration": duration},
            "axes": {"mass": [5.0 + k for k in range(runs)]}}


def _busy(n: int) -> float:
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i
    return time.perf_counter() - t


def parallel_capacity(n: int = 20_000_000) -> dict[str, float]:
    """Cores this sweep can actually use now: a pure-Python loop alone, then in 2 processes at
    once; ``cores`` = 2 x (time alone) / (time of the pair) (2.0 on two idle cores)."""
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    with ProcessPoolExecutor(2, mp_context=multiprocessing.get_context("spawn")) as pool:
        list(pool.map(_busy, [1000, 1000]))  # both workers up
        alone = pool.submit(_busy, n).result()
        t = time.perf_counter()
        list(pool.map(_busy, [n, n]))
        pair = time.perf_counter() - t
    return {"alone_s": alone, "pair_s": pair, "cores": 2.0 * alone / pair}


def one(name: str, sweep: Any) -> dict[str, Any]:
    """Run ``sweep`` on engine ``name`` into a temporary directory; its timings and rows."""
    kind, workers = ENGINES[name]
    engine = make_engine(kind, workers=workers)
    with tempfile.TemporaryDirectory(prefix="bench-sweep-") as out:
        t0 = time.perf_counter()
        rep = run_sweep(sweep, out, engine, progress=False, figures=False)
        wall = time.perf_counter() - t0
    runs = len(sweep.runs)
    work = wall - engine.startup_s
    return {"engine": name, "workers": workers, "runs": runs, "wall_s": wall,
            "startup_s": engine.startup_s, "runs_per_min": 60.0 * runs / work,
            "runs_per_min_with_startup": 60.0 * runs / wall,
            "run_wall_median_s": statistics.median(r["run_wall_time"] for r in rep.rows),
            "run_cpu_median_s": statistics.median(r["run_cpu_time"] for r in rep.rows),
            "outcomes": dict(rep.outcomes), "rows": comparable(rep.rows)}


def one_before(tree: Any, name: str, runs: int, duration: float) -> dict[str, Any]:
    """One round of revision ``tree``'s own ``bench/sweep.py`` on engine ``name`` (a child
    process); its row."""
    with tempfile.TemporaryDirectory(prefix="bench-sweep-before-") as out:
        env = dict(os.environ, PYTHONPATH=str(tree))
        subprocess.run([sys.executable, str(tree / "bench" / "sweep.py"), "--runs", str(runs),
                        "--duration", str(duration), "--rounds", "1", "--engines", name,
                        "--out", out], env=env, cwd=tempfile.gettempdir(), check=True,
                       capture_output=True, text=True)
        payload = json.loads((Path(out) / f"{NAME}.json").read_text())
    row: dict[str, Any] = payload["results"]["rows"][0]
    return row


COLUMNS = [Column("engine", "engine"), Column("workers", "workers"), Column("runs", "runs"),
           Column("startup_s", "startup s", "{:.1f}"), Column("wall_s", "wall s", "{:.1f}"),
           Column("runs_per_min", "runs/min", "{:.1f}"),
           Column("runs_per_min_with_startup", "runs/min with startup", "{:.1f}"),
           Column("run_wall_median_s", "run wall p50 s", "{:.2f}"),
           Column("run_cpu_median_s", "run CPU p50 s", "{:.2f}"),
           Column("speedup", "× local1", "{:.2f}"),
           Column("vs_before", "× before", "{:.2f}")]


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = parser(__doc__.splitlines()[0])
    p.add_argument("--runs", type=int, default=8, help="push runs per sweep (default 8)")
    p.add_argument("--duration", type=float, default=6.0, help="simulated time per run [s] (default 6)")
    p.add_argument("--rounds", type=int, default=2, help="rounds of every engine (default 2)")
    p.add_argument("--engines", default="local1,local2,ray", help="comma-separated: local1, local2, ray")
    p.add_argument("--before", default=None, help="git revision whose sweep runs interleaved (local engines)")
    args = p.parse_args(argv)
    if args.quick:
        args.runs, args.duration, args.rounds, args.engines = 2, 0.5, 1, "local1"
    names = [n for n in args.engines.split(",") if n != "ray" or importlib.util.find_spec("ray")]
    info = machine()
    header("Sweep throughput (mpcpush sweep)", info)
    sweep = load_sweep(spec(args.runs, args.duration))
    samples: dict[str, list[dict[str, Any]]] = {n: [] for n in names}
    if args.before:
        from closed_loop import revision_tree  # here: spawned workers re-import this script

        tree = revision_tree(args.before)
    else:
        tree = None
    before: dict[str, list[dict[str, Any]]] = {n: [] for n in names if tree and n != "ray"}
    capacity = []
    for k in range(args.rounds):
        capacity.append(parallel_capacity(2_000_000 if args.quick else 20_000_000))
        print(f"  round {k + 1}: usable cores {capacity[-1]['cores']:.2f}", flush=True)
        for name in names:
            samples[name].append(one(name, sweep))
            s = samples[name][-1]
            print(f"  round {k + 1} {name}: {s['wall_s']:.1f} s ({s['startup_s']:.1f} s startup)", flush=True)
            if name in before:
                before[name].append(one_before(tree, name, args.runs, args.duration))
                b = before[name][-1]
                print(f"  round {k + 1} {name} at {args.before}: {b['runs_per_min']:.1f} runs/min",
                      flush=True)
    rows = []
    for name in names:
        rs = samples[name]
        row = {key: statistics.median(r[key] for r in rs) for key in
               ("wall_s", "startup_s", "runs_per_min", "runs_per_min_with_startup", "run_wall_median_s",
                "run_cpu_median_s")}
        rows.append({"engine": name, "workers": rs[0]["workers"], "runs": rs[0]["runs"], **row,
                     "rounds": [{k: v for k, v in r.items() if k != "rows"} for r in rs]})
    base = next((r["runs_per_min"] for r in rows if r["engine"] == "local1"), None)
    for r in rows:
        r["speedup"] = r["runs_per_min"] / base if base else None
    for name, bs in before.items():
        r = next(r for r in rows if r["engine"] == name)
        r["vs_before"] = statistics.median(a["runs_per_min"] / b["runs_per_min"]
                                           for a, b in zip(samples[name], bs, strict=True))
    rows += [{"engine": f"{name} at {args.before}", "workers": bs[0]["workers"], "runs": bs[0]["runs"],
              **{key: statistics.median(b[key] for b in bs) for key in
                 ("wall_s", "startup_s", "runs_per_min", "runs_per_min_with_startup",
                  "run_wall_median_s", "run_cpu_median_s")}} for name, bs in before.items()]
    reference = samples[names[0]][0]["rows"]
    equal = all(s["rows"] == reference for rs in samples.values() for s in rs)
    print(table(rows, COLUMNS))
    cores = statistics.median(c["cores"] for c in capacity)
    print(f"\ntables equal on every engine and round (all columns but wall times): {equal}")
    print(f"usable cores (two busy loops at once against one, median of rounds): {cores:.2f}")
    payload = write_json(args.out, NAME, args, {"rows": rows, "tables_equal": equal,
                                                 "sim_seconds_per_run": args.duration,
                                                 "usable_cores": cores, "capacity": capacity}, info)
    report(args.out / f"{NAME}.json")
    return payload


if __name__ == "__main__":
    main()
