"""What a video frame costs, and what a video adds to the pushing job.

1. Rendering one frame offscreen (:class:`~mpcpush.sim.render.FrameRenderer`, the side camera on
   the push scene: humanoid and a 5 kg box) at 640x480 and 320x240, with the cheap default
   settings (no shadows, reflections, skybox, haze) and with every effect on; the four
   candidates timed interleaved over poses of a pushed box, medians.
2. Writing one frame to the H.264 MP4 (:class:`~mpcpush.output.video.VideoWriter`, frames streamed
   to imageio-ffmpeg's ffmpeg, which encodes in its own process): the time ``append`` takes in
   this process, and the CPU time the ffmpeg process spent per frame (``RUSAGE_CHILDREN``),
   which the same two cores pay too.
3. The pushing job as ``mpcpush push`` runs it (:func:`mpcpush.jobs.push.run_push`, default
   20 s, then :func:`~mpcpush.jobs.push.write_outputs`: summary, log, figures) without and with
   a live video (``video=Video(path)``: 640x480, cheap settings), in turn over three rounds
   (one with ``--quick``), medians: wall time, frames, the time each frame added, and the
   estimate ``frames x (render + write + encode)``; then ``mpcpush render`` of the run without
   video (:func:`~mpcpush.jobs.render.render_directory`), whose MP4 must be the live one, byte
   for byte.

Run ``python bench/video.py [--quick] [--out DIR]`` (needs the ``video`` extra and offscreen
OpenGL; ``MUJOCO_GL`` is chosen before mujoco is imported).
"""

from __future__ import annotations

import resource
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mpcpush.output.video import select_gl_backend

select_gl_backend()  # before anything imports mujoco

import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from common import Column, header, machine, parser, report, table, time_interleaved, write_json  # noqa: E402

from mpcpush.jobs.push import PushOptions, run_push, write_outputs  # noqa: E402
from mpcpush.jobs.render import render_directory  # noqa: E402
from mpcpush.output.recording import Video  # noqa: E402
from mpcpush.output.video import VIDEO_FPS, QposRecorder, VideoWriter, default_follow  # noqa: E402
from mpcpush.sim.objects import OBJECT_BODY, PushedObject  # noqa: E402
from mpcpush.sim.render import FrameRenderer, RenderSettings, check_rendering  # noqa: E402
from mpcpush.sim.scene import Scene  # noqa: E402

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


def children_cpu() -> float:
    """User + system CPU time of the finished child processes (the ffmpeg encoders) [s]."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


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
            before = children_cpu()
            with VideoWriter(Path(tmp) / f"{w}x{h}.mp4", (w, h)) as writer:
                samples = []
                for _ in range(max(3, repeat // len(images) + 1)):
                    for image in images:
                        t = time.perf_counter()
                        writer.append(image)
                        samples.append(time.perf_counter() - t)
            write_rows.append({"size": f"{w}x{h}", "n": len(samples),
                               "median_ms": 1e3 * float(np.median(samples)),
                               "p99_ms": 1e3 * float(np.percentile(samples, 99)),
                               "encode_cpu_ms": 1e3 * (children_cpu() - before) / len(samples)})
    return render_rows, write_rows


def push_rows(duration: float, per_frame_ms: float, rounds: int) -> list[dict[str, Any]]:
    """The pushing job without and with a live 640x480 video, and the video rendered from the
    run without one, in turn for ``rounds`` rounds; medians over the rounds (and the range)."""
    options = PushOptions(duration=duration)
    walls: dict[str, list[float]] = {"plain": [], "filmed": [], "render": []}
    loops: dict[str, list[float]] = {"plain": [], "filmed": []}
    outputs: dict[str, list[float]] = {"plain": [], "filmed": []}
    same_com, same_mp4 = True, True
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp)
        for k in range(rounds):
            runs = {"plain": None, "filmed": Video(out / f"live{k}.mp4", SIZES[0])}
            results = {}
            for name, video in runs.items():
                start = time.perf_counter()
                result = run_push(options, video=video)
                middle = time.perf_counter()
                write_outputs(result, out / name)
                written = time.perf_counter() - middle
                walls[name].append(time.perf_counter() - start)
                loops[name].append(result.summary["wall_time"])
                outputs[name].append(written)
                results[name] = result
            start = time.perf_counter()
            render_directory(out / "plain", Video(out / f"after{k}.mp4", SIZES[0]))
            walls["render"].append(time.perf_counter() - start)
            same_com &= bool(np.array_equal(results["plain"].arrays["com"], results["filmed"].arrays["com"]))
            same_mp4 &= (out / f"after{k}.mp4").read_bytes() == (out / f"live{k}.mp4").read_bytes()
    frames = len(results["filmed"].video_log["t_video"])
    med = {name: float(np.median(v)) for name, v in walls.items()}
    spread = {name: f"{min(v):.1f}-{max(v):.1f}" for name, v in walls.items()}
    return [
        {"run": f"push {duration:g} s, no video", "wall_s": med["plain"], "range_s": spread["plain"],
         "loop_s": float(np.median(loops["plain"])), "outputs_s": float(np.median(outputs["plain"])),
         "frames": 0},
        {"run": f"push {duration:g} s, video 640x480 cheap", "wall_s": med["filmed"],
         "range_s": spread["filmed"], "loop_s": float(np.median(loops["filmed"])),
         "outputs_s": float(np.median(outputs["filmed"])), "frames": frames,
         "added_per_frame_ms": 1e3 * (med["filmed"] - med["plain"]) / frames,
         "estimate_s": med["plain"] + frames * per_frame_ms / 1e3, "same_outcome": same_com},
        {"run": "mpcpush render of the run without video, 640x480", "wall_s": med["render"],
         "range_s": spread["render"], "frames": frames, "added_per_frame_ms": 1e3 * med["render"] / frames,
         "same_outcome": same_mp4},
    ]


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
                        Column("median_ms", "append median [ms]", "{:.2f}"),
                        Column("p99_ms", "append p99 [ms]", "{:.2f}"),
                        Column("encode_cpu_ms", "ffmpeg CPU per frame [ms]", "{:.1f}")]))
    render_ms = next(r["median_ms"] for r in render if r["size"] == "640x480" and
                     r["settings"].startswith("cheap"))
    per_frame = render_ms + write[0]["median_ms"] + write[0]["encode_cpu_ms"]
    push = push_rows(2.0 if args.quick else PushOptions().duration, per_frame, 1 if args.quick else 3)
    print(f"\n### The pushing job without and with a live video ({VIDEO_FPS:g} fps), and the "
          "video rendered after the fact (in turn; medians and range over the rounds)\n")
    print(table(push, [Column("run", "run"), Column("wall_s", "job wall [s]", "{:.1f}"),
                       Column("range_s", "range [s]"),
                       Column("loop_s", "loop [s]", "{:.1f}"),
                       Column("outputs_s", "outputs [s]", "{:.1f}"), Column("frames", "frames"),
                       Column("added_per_frame_ms", "per frame [ms]", "{:.1f}"),
                       Column("estimate_s", "estimate [s]", "{:.1f}"),
                       Column("same_outcome", "same COM log / same MP4")]))
    print(f"\nestimate = job without video + frames x (render {render_ms:.1f} + write "
          f"{write[0]['median_ms']:.2f} + encode {write[0]['encode_cpu_ms']:.1f} ms); in the loop "
          "a frame also finds the caches cold (MuJoCo and placo ran in between)")
    report(args.out / f"{NAME}.json")
    write_json(args.out, NAME, args, {"render": render, "write": write, "push": push,
                                      "per_frame_ms": per_frame}, info)


if __name__ == "__main__":
    main()
