"""Speed against mass for both pushing-phase endings, from the logs of the bundled sweep
``speed_vs_mass`` (``mpcpush sweep speed_vs_mass --out DIR``: 0-25 kg in 1 kg steps at mu 0.3,
``push_end`` fixed and cap, 40 s each).

Per run, from its ``log.npz`` (never from its summary's figures):

- walking speed: the mean of the two soles' x travel over the run's time (``mean_walking_speed``
  of ``docs/metrics.md``); it counts whole cycles, so two masses that finish the same number of
  steps in 40 s tie;
- stepping rate: the slope of a least-squares line through the soles' mean x against time from
  the first touchdown on, which does not tie (the cycles' period and the steps' length);
- object speed: the object's x travel over the run's time;
- steps: measured touchdowns of at least 0.02 m (``MIN_STEP``) and whether the run fell.

Prints a Markdown table and, with ``--plot FILE.png``, draws the curves.
Run ``python bench/speed_vs_mass.py DIR [--plot FILE.png]``.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from metrics_recompute import touchdowns

MIN_STEP = 0.02  # [m]


def figures(run: Path) -> dict[str, float | int | str | bool]:
    """The run's mass, ending and speed figures from its ``run.json``/``summary.json`` options and
    its ``log.npz``."""
    options = json.loads((run / "summary.json").read_text())["options"]
    with np.load(run / "log.npz") as npz:
        a = {k: npz[k] for k in npz.files}
    t = a["t"]
    feet = 0.5 * (a["left_foot"][:, 0] + a["right_foot"][:, 0])
    steps = [s for s in touchdowns(a) if s["step_length_m"] >= MIN_STEP]
    rate = 0.0
    if steps:
        after = t >= steps[0]["t"]
        rate = float(np.polyfit(t[after], feet[after], 1)[0])
    obj = a["object_pos"][:, 0] if "object_pos" in a else np.zeros(len(t))
    return {"mass": float(options["mass"]), "end": str(options.get("push_end", "fixed")),
            "walking": float((feet[-1] - feet[0]) / t[-1]), "rate": rate,
            "object": float((obj[-1] - obj[0]) / t[-1]), "steps": len(steps),
            "fell": bool(t[-1] < float(options["duration"]) - 0.01)}


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", type=Path, help="the sweep's output directory (runs/)")
    p.add_argument("--plot", type=Path, help="write the curves to this PNG")
    args = p.parse_args()
    rows = sorted((figures(r) for r in (args.dir / "runs").iterdir() if (r / "log.npz").exists()),
                  key=lambda r: (r["mass"], r["end"]))
    ends = ("fixed", "cap")
    print("| mass [kg] | mu m g [N] | " + " | ".join(
        f"{e}: walking / stepping rate / object [mm/s], steps" for e in ends) + " |")
    print("|---|---|" + "---|" * len(ends))
    by = {(r["mass"], r["end"]): r for r in rows}
    masses = sorted({r["mass"] for r in rows})
    for m in masses:
        cells = []
        for e in ends:
            r = by.get((m, e))
            cells.append("–" if r is None else
                         f"{1e3 * r['walking']:.1f} / {1e3 * r['rate']:.1f} / {1e3 * r['object']:.1f}, "
                         f"{r['steps']}{' (fell)' if r['fell'] else ''}")
        print(f"| {m:g} | {0.3 * m * 9.81:.1f} | " + " | ".join(cells) + " |")
    for e in ends:
        runs = [by[(m, e)] for m in masses if (m, e) in by]
        stepping = [r for r in runs if r["steps"] > 0]
        rate = np.array([r["rate"] for r in stepping])
        walk = np.array([r["walking"] for r in runs])
        print(f"{e}: over the {len(stepping)} masses that step ({stepping[0]['mass']:g}-"
              f"{stepping[-1]['mass']:g} kg) the stepping rate falls strictly: "
              f"{bool((np.diff(rate) < 0).all())}; over all, the walking speed never rises by more "
              f"than 10 µm/s: {bool((np.diff(walk) <= 1e-5).all())} (largest rise "
              f"{1e6 * max(np.diff(walk).max(), 0.0):.1f} µm/s); fewest steps among the masses "
              f"with mu m g <= 0.95 f_xd (66.5 N): "
              f"{min(r['steps'] for r in runs if 0.3 * r['mass'] * 9.81 <= 66.5)}")
    if args.plot is not None:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(7, 4))
        for e, style in zip(ends, ("-o", "-s"), strict=True):
            ms = [m for m in masses if (m, e) in by]
            ax.plot(ms, [1e3 * by[(m, e)]["walking"] for m in ms], style, label=f"{e}: walking speed")
            ax.plot(ms, [1e3 * by[(m, e)]["rate"] for m in ms], style, alpha=0.4,
                    label=f"{e}: stepping rate")
        ax.set_xlabel("object mass [kg] (mu 0.3)")
        ax.set_ylabel("[mm/s]")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
