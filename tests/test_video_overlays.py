"""The default video explains itself: a frame of a push shows the support polygon and the COG
on the floor, a ring at the ZMP and the caption (time, phase, force) and legend bands."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

from mpcpush.jobs.push import PushOptions, push_scene, run_push
from mpcpush.sim.overlay import COLORS, FLOOR_Z, FrameMarks

pytest.importorskip("PIL", reason='the video extra: pip install ".[video]"')

OPTIONS = PushOptions(duration=0.5)


@dataclass
class Frame:
    marked: np.ndarray
    plain: np.ndarray
    marks: FrameMarks
    project: object
    log: dict[str, np.ndarray]


@pytest.fixture(scope="module")
def frame(gl, tmp_path_factory) -> Frame:
    """The last frame of the default video of a 0.5 s push, with and without its overlays."""
    from mpcpush.output.recording import Video, video_renderer

    result = run_push(OPTIONS)
    qpos, t = result.video_log["qpos_video"], result.video_log["t_video"]
    video = Video(Path(tmp_path_factory.mktemp("overlay")) / "push.mp4")
    with video_renderer(push_scene(OPTIONS).xml, qpos, result.arrays, OPTIONS.body.sole, video) as r:
        marked = r.render(qpos[-1], t=float(t[-1])).copy()
        marks = r.marks.at(float(t[-1]))
        plain = r.render(qpos[-1]).copy()  # same camera, no time: no overlays
        points = np.array([[*v, FLOOR_Z] for v in marks.support] + [[*marks.zmp, FLOOR_Z]]
                          + [[*marks.com[:2], FLOOR_Z]])
        pixels = r.project(points)
    return Frame(marked, plain, marks, pixels, result.arrays)


def coloured(image: np.ndarray, colour: tuple[int, int, int], tolerance: int = 60) -> np.ndarray:
    """Pixels within ``tolerance`` of ``colour`` in every channel."""
    return np.all(np.abs(image.astype(int) - np.array(colour)) < tolerance, axis=-1)


def near(mask: np.ndarray, pixel: np.ndarray, radius: int) -> int:
    """Pixels of ``mask`` within ``radius`` of ``pixel`` (column, row)."""
    rows, cols = np.indices(mask.shape)
    return int(np.sum(mask & ((cols - pixel[0]) ** 2 + (rows - pixel[1]) ** 2 <= radius ** 2)))


def test_support_polygon_is_drawn_on_its_edges(frame: Frame) -> None:
    """Support-polygon green appears along most of the projected front edge of the polygon."""
    green = coloured(frame.marked, COLORS["support"]) & ~coloured(frame.plain, COLORS["support"])
    corners = frame.project[:len(frame.marks.support)]
    samples = [a + s * (b - a) for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True)
               for s in np.linspace(0.1, 0.9, 9)]
    assert np.mean([near(green, p, 3) > 0 for p in samples]) > 0.5


def test_zmp_ring_is_drawn_where_the_zmp_projects(frame: Frame) -> None:
    """ZMP red surrounds the projected ZMP."""
    red = coloured(frame.marked, COLORS["zmp"]) & ~coloured(frame.plain, COLORS["zmp"])
    assert near(red, frame.project[-2], 14) >= 20


def test_cog_projection_is_drawn_on_the_floor(frame: Frame) -> None:
    """COG blue marks the projected ground point of the COG."""
    blue = coloured(frame.marked, COLORS["com"]) & ~coloured(frame.plain, COLORS["com"])
    assert near(blue, frame.project[-1], 12) >= 10


def test_caption_band_carries_text(frame: Frame) -> None:
    """The top band holds light text on a dark band: not uniform, unlike the same rows unmarked."""
    band = frame.marked[:20].astype(float)
    assert band.std() > 20.0 and (band > 200).any()


def test_caption_names_the_phase_and_time(frame: Frame) -> None:
    """The marks the caption writes are the log's: time 0.5 s, a named phase, the hand force."""
    marks = frame.marks
    assert (round(marks.t, 2), marks.phase in ("stand", "pushing"), marks.force is not None) == \
        (0.5, True, True)


def test_caption_force_is_the_50_ms_mean_of_the_log(frame: Frame) -> None:
    """The hand force the caption and the arrow show is the log's hand force averaged over the
    25 rows (50 ms at 2 ms) centred on the frame's row, the ends repeated: within 1e-9 N."""
    t, raw = frame.log["t"], frame.log["hand_force"]
    row = int(np.searchsorted(t, frame.marks.t + 1e-9)) - 1
    rows = np.clip(np.arange(row - 12, row + 13), 0, len(t) - 1)
    assert frame.marks.force is not None
    np.testing.assert_allclose(frame.marks.force, raw[rows].mean(axis=0), rtol=0, atol=1e-9)
