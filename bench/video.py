"""What a video frame costs, and what a video adds to the pushing job.

1. Rendering one frame offscreen (:class:`~mpcpush.sim.render.FrameRenderer`, the side camera on
   the push scene: humanoid and a 5 kg box) at 640x480 and 320x240, with the cheap default
   settings (no shadows, reflections, skybox, haze) and with every effect on; the four
   candidates timed interleaved over poses of a pushed box, medians.
2. Writing one frame to the H.264 MP4 (:class:`~mpcpush.video.VideoWriter`, frames streamed
   to imageio-ffmpeg's ffmpeg, which encodes in its own process).
3. The pushing job as ``mpcpush push`` runs it (:func:`mpcpush.jobs.push.run_push`, default
   20 s, then :func:`~mpcpush.jobs.push.write_outputs`: summary, log, figures) without and with
   a live video (``video=Video(path)``: 640x480, cheap settings), one after the other: wall
   time, frames, the time each frame added, and the estimate ``frames x (render + write)``;
   then ``mpcpush render`` of the run without video
   (:func:`~mpcpush.jobs.video.render_directory`), whose MP4 must be the live one, byte for byte.

Run ``python bench/video.py [--quick] [--out DIR]`` (needs the ``video`` extra and offscreen
OpenGL; ``MUJOCO_GL`` is chosen before mujoco is imported).
"""

from __future__ import annotations

import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mpcpush.video import select_gl_backend

select_gl_backend()  # before anything imports mujoco

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from common import Column, header, machine, parser, report, table, time_interleaved, write_json  # noqa: E402

from mpcpush.jobs.push import PushOptions, run_push, write_outputs  # noqa: E402
from mpcpush.jobs.video import Video, render_directory  # noqa: E402
from mpcpush.sim.objects import OBJECT_BODY, PushedObject  # noqa: E402
from mpcpush.sim.render import FrameRenderer, RenderSettings, check_rendering  # noqa: E402
from mpcpush.sim.scene import Scene  # noqa: E402
from mpcpush.video import VIDEO_FPS, QposRecorder, VideoWriter, default_follow  # noqa: E402

NAME = "video"
SIZES = ((640, 480), (320, 240))


def poses(scene: Scene, n: int) -> list[np.ndarray]:
    """``n`` qpos of the scene at the video rate while a 20 N force slides the box."""
    model, data = scene.model, scene.data
    box, recorder = scene.body_id(OBJECT_BODY), QposRecorder()
    while len(recorder.arrays()["t_video"]) < n:
        data.xfrc_applied[box, 0] = 20.0
        mujoco.mj_step(model, data)
        recorder.on_tick(data.time, data)
    scene.reset()
    return list(recorder.arrays()["qpos_video"][:n])


def cycle(fn: Callable[[np.ndarray], Any], items: list[np.ndarray]) -> Callable[[], Any]:
    """A no-argument call of ``fn`` on the next item, round and round."""
    state = {"k": 0}

    def call() -> Any:
        state["k"] = (state["k"] + 1) % len(items)
        return fn(items[state["k"]])

    return call


def frame_costs(repeat: int) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Rows of render cost (size x settings) and of MP4 write cost (size), medians [ms]."""
    scene = Scene.humanoid(extra_bodies=[PushedObject().mjcf()])
    qpos = poses(scene, 30)
    follow = default_follow(scene.model)
    settings = {"cheap (default)": RenderSettings(), "full": RenderSettings.full()}
    renderers = {(size, label): FrameRenderer(scene.model, size, follow, settings=s)
                 for size in SIZES for label, s in settings.items()}
    try:
        stats = time_interleaved({f"{w}x{h} {label}": cycle(r.render, qpos)
                                  for ((w, h), label), r in renderers.items()}, repeat=repeat)
        frames = {size: [renderers[size, "cheap (default)"].render(q).copy() for q in qpos]
                  for size in SIZES}
    finally:
        for r in renderers.values():
            r.close()
    render_rows = [{"size": key.split()[0], "settings": key.split(maxsplit=1)[1], "n": s.n,
                    "median_ms": s.median_us / 1e3, "p99_ms": s.p99_us / 1e3}
                   for key, s in stats.items()]
    write_rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for (w, h), images in frames.items():
            with VideoWriter(Path(tmp) / f"{w}x{h}.mp4", (w, h)) as writer:
                samples = []
                for _ in range(max(3, repeat // len(images) + 1)):
                    for image in images:
                        t = time.perf_counter()
                        writer.append(image)
                        samples.append(time.perf_counter() - t)
            write_rows.append({"size": f"{w}x{h}", "n": len(samples),
                               "median_ms": 1e3 * float(np.median(samples)),
                               "p99_ms": 1e3 * float(np.percentile(samples, 99))})
    return render_rows, write_rows


def push_rows(duration: float, per_frame_ms: float) -> list[dict[str, Any]]:
    """The pushing job without and with a live 640x480 video, then the video rendered from the
    run without one, one after the other."""
    options = PushOptions(duration=duration)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        start = time.perf_counter()
        plain = run_push(options)
        loop = time.perf_counter()
        write_outputs(plain, out / "plain")
        rows.append({"run": f"push {duration:g} s, no video", "wall_s": time.perf_counter() - start,
                     "loop_s": plain.summary["wall_time"], "outputs_s": time.perf_counter() - loop,
                     "frames": 0})
        start = time.perf_counter()
        filmed = run_push(options, video=Video(out / "live.mp4", SIZES[0]))
        loop = time.perf_counter()
        write_outputs(filmed, out / "filmed")
        wall = time.perf_counter() - start
        frames = len(filmed.video_log["t_video"])
        rows.append({"run": f"push {duration:g} s, video 640x480 cheap", "wall_s": wall,
                     "loop_s": filmed.summary["wall_time"], "outputs_s": time.perf_counter() - loop,
                     "frames": frames, "added_per_frame_ms": 1e3 * (wall - rows[0]["wall_s"]) / frames,
                     "estimate_s": rows[0]["wall_s"] + frames * per_frame_ms / 1e3,
                     "same_outcome": bool(np.array_equal(plain.arrays["com"], filmed.arrays["com"]))})
        start = time.perf_counter()
        render_directory(out / "plain", Video(out / "after.mp4", SIZES[0]))
        wall = time.perf_counter() - start
        rows.append({"run": "mpcpush render of the run without video, 640x480", "wall_s": wall,
                     "frames": len(plain.video_log["t_video"]), "added_per_frame_ms": 1e3 * wall / frames,
                     "same_outcome": (out / "after.mp4").read_bytes() == (out / "live.mp4").read_bytes()})
    return rows


def main() -> None:
    args = parser(__doc__.splitlines()[0]).parse_args()
    backend = check_rendering()
    info = machine() | {"gl_backend": backend}
    header(f"Video frames and the push job with a video (MUJOCO_GL={backend})", info)
    render, write = frame_costs(repeat=4 if args.quick else 15)
    print("### Rendering one frame (side camera, push scene)\n")
    print(table(render, [Column("size", "size"), Column("settings", "settings"), Column("n", "frames"),
                         Column("median_ms", "median [ms]", "{:.1f}"),
                         Column("p99_ms", "p99 [ms]", "{:.1f}")]))
    print("\n### Writing one frame to the H.264 MP4 (ffmpeg encodes in its own process)\n")
    print(table(write, [Column("size", "size"), Column("n", "frames"),
                        Column("median_ms", "median [ms]", "{:.2f}"),
                        Column("p99_ms", "p99 [ms]", "{:.2f}")]))
    per_frame = next(r["median_ms"] for r in render if r["size"] == "640x480" and
                     r["settings"].startswith("cheap")) + write[0]["median_ms"]
    push = push_rows(2.0 if args.quick else PushOptions().duration, per_frame)
    print(f"\n### The pushing job without and with a live video ({VIDEO_FPS:g} fps), and the "
          "video rendered after the fact\n")
    print(table(push, [Column("run", "run"), Column("wall_s", "job wall [s]", "{:.1f}"),
                       Column("loop_s", "loop [s]", "{:.1f}"),
                       Column("outputs_s", "outputs [s]", "{:.1f}"), Column("frames", "frames"),
                       Column("added_per_frame_ms", "per frame [ms]", "{:.1f}"),
                       Column("estimate_s", "estimate [s]", "{:.1f}"),
                       Column("same_outcome", "same COM log / same MP4")]))
    print(f"\nestimate = job without video + frames x (render {per_frame - write[0]['median_ms']:.1f} "
          f"+ write {write[0]['median_ms']:.2f} ms)")
    report(args.out / f"{NAME}.json")
    write_json(args.out, NAME, args, {"render": render, "write": write, "push": push,
                                      "per_frame_ms": per_frame}, info)


if __name__ == "__main__":
    main()
