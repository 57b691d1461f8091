"""Figures of a heavy push by leaning, from its log: a side view of the posture upright and leaned
(the measured COG, palms, soles and object, the measured ZMP and the eq (1) pendulum line from it
to the COG), and the force and ZMP over time (desired and measured hand force; the measured
ZMP, the plan's real ZMP and the soles' front and rear edges along x).

Run ``mpcpush push --mass 48 --force adaptive --out DIR`` then
``python bench/heavy_figures.py DIR [--img docs/img]``: writes ``heavy_side.png`` and
``heavy_force_zmp.png``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

from mpcpush.jobs.push import PushOptions


def _leaned_row(a: dict[str, np.ndarray]) -> int:
    """The row of the largest desired force (the deepest lean)."""
    return int(np.argmax(a["desired_force"]))


def side_view(a: dict[str, np.ndarray], summary: dict, path: Path) -> None:
    """The posture at t = 1 s (upright, the palms on the object) and at the largest desired force
    (leaned)."""
    sole = summary["robot"]["sole"]
    box = PushOptions.from_dict(summary["options"]).resolved().object
    assert box is not None, "a push without an object"
    fig, ax = plt.subplots(figsize=(7, 4.5))
    rows = (int(np.searchsorted(a["t"], 1.0)), _leaned_row(a))
    for row, colour, label in zip(rows, ("0.6", "C0"), ("upright", "leaned"), strict=True):
        t = a["t"][row]
        feet = 0.5 * (a["left_foot"][row, 0] + a["right_foot"][row, 0])
        com = a["com"][row]
        hand = 0.5 * (a["left_hand"][row] + a["right_hand"][row])
        zmp = a["zmp"][row, 0]
        ax.plot([feet - sole[0] / 2, feet + sole[0] / 2], [0, 0], color=colour, lw=6, solid_capstyle="butt")
        ax.plot([zmp, com[0]], [0, com[2]], color=colour, ls="--", lw=1)
        ax.plot([com[0], hand[0]], [com[2], hand[2]], color=colour, lw=2)
        ax.plot(*com[[0, 2]], "o", color=colour, ms=9, label=f"{label} (t = {t:.1f} s): COG")
        ax.plot(zmp, 0, "^", color=colour, ms=9)
        ax.plot(*hand[[0, 2]], "s", color=colour, ms=7)
        face = box.near_face + a["object_pos"][row, 0] - a["object_pos"][0, 0]
        ax.add_patch(plt.Rectangle((face, 0), box.depth, box.height, fill=False, ec=colour, lw=1.5))
        f = a["hand_force"][row, 0]
        if f > 20.0:  # the leaned posture's push
            ax.annotate(
                "",
                xy=(hand[0] + f / 1000, hand[2]),
                xytext=(hand[0], hand[2]),
                arrowprops={"arrowstyle": "->", "color": "C3"},
            )
            ax.text(hand[0] - 0.05, hand[2] + 0.05, f"{f:.0f} N", color="C3")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("z [m]")
    ax.set_title("Side view from the log: COG (o), palms (s), measured ZMP (^), soles, object")
    ax.set_ylim(-0.05, 1.3)
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def force_zmp(a: dict[str, np.ndarray], summary: dict, path: Path) -> None:
    """Desired and measured hand force; measured and planned real ZMP against the soles' edges."""
    sole = summary["robot"]["sole"]
    t = a["t"]
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    top.plot(t, a["desired_force"], label="desired f_xd")
    top.plot(t, a["hand_force"][:, 0], lw=0.7, label="measured (wrists)")
    top.set_ylabel("hand force [N]")
    top.legend(fontsize=8)
    feet = 0.5 * (a["left_foot"][:, 0] + a["right_foot"][:, 0])
    bottom.fill_between(t, feet - sole[0] / 2, feet + sole[0] / 2, color="0.9", label="soles (x)")
    bottom.plot(t, a["zmp"][:, 0], lw=0.7, label="measured ZMP")
    bottom.plot(t, a["zmp_expected"][:, 0], lw=1, label="plan's real ZMP (eq 1)")
    bottom.set_ylabel("x [m]")
    bottom.set_xlabel("t [s]")
    bottom.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> list[Path]:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run", type=Path, help="a push's --out directory (log.npz, summary.json)")
    p.add_argument("--img", type=Path, default=Path("docs/img"))
    args = p.parse_args(argv)
    with np.load(args.run / "log.npz") as f:
        a = {k: f[k] for k in f.files}
    summary = json.loads((args.run / "summary.json").read_text())
    args.img.mkdir(parents=True, exist_ok=True)
    out = [args.img / "heavy_side.png", args.img / "heavy_force_zmp.png"]
    side_view(a, summary, out[0])
    force_zmp(a, summary, out[1])
    for path in out:
        print(path)
    return out


if __name__ == "__main__":
    main()
