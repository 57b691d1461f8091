"""Make README's images of the default push from its output directory.

    mpcpush push --out p            # the default push: 5 kg, mu = 0.3, 20 s, analytic planner
    python docs/img/make_images.py p

writes ``docs/img/push_top.png`` (the run's ``top.png``) and ``docs/img/push.gif``: one cycle
(3.0-8.4 s: the end of the first push, two steps, the second push) rendered from the log's
``qpos_video`` (every third frame, 10 fps, 320x240), as ``mpcpush render`` renders it.
"""

from __future__ import annotations

import json
import shutil
import sys
from pathlib import Path

from mpcpush.output.video import select_gl_backend

select_gl_backend()  # before anything imports mujoco

import imageio.v3 as iio  # noqa: E402
import numpy as np  # noqa: E402

from mpcpush.jobs.render import run_scene  # noqa: E402
from mpcpush.output.video import default_follow  # noqa: E402
from mpcpush.sim.render import FrameRenderer  # noqa: E402

HERE = Path(__file__).resolve().parent
SPAN = (3.0, 8.4)  # [s]
EVERY = 3  # frames of the 30 fps log per GIF frame
SIZE = (320, 240)


def main(run_dir: Path) -> None:
    shutil.copy(run_dir / "top.png", HERE / "push_top.png")
    log = np.load(run_dir / "log.npz")
    model = run_scene(json.loads((run_dir / "summary.json").read_text())).model
    rows = np.flatnonzero((log["t_video"] >= SPAN[0]) & (log["t_video"] < SPAN[1]))[::EVERY]
    with FrameRenderer(model, SIZE, default_follow(model)) as renderer:
        frames = np.stack([renderer.render(log["qpos_video"][k]).copy() for k in rows])
    iio.imwrite(HERE / "push.gif", frames, duration=1000 * EVERY / 30, loop=0)
    for name in ("push_top.png", "push.gif"):
        print(f"wrote {HERE / name} ({(HERE / name).stat().st_size / 1e3:.0f} kB)")


if __name__ == "__main__":
    main(Path(sys.argv[1]))
