"""``--rerun FILE.rrd``: a run's bodies, object, forces, ZMP, support polygon, COG and plan over
the simulated time in a rerun recording that rerun opens."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from mpcpush.errors import ScenarioError
from mpcpush.output.rerun import check_rrd

ENTITIES = {"/robot/skeleton", "/object", "/forces/hands", "/zmp/measured", "/zmp/planned",
            "/support", "/com/measured", "/com/planned"}


@pytest.fixture(scope="module")
def pushed(tmp_path_factory) -> tuple[Path, dict, dict]:
    """``mpcpush push --duration 0.5 --rerun push.rrd``: the recording's path, the run's log
    channels and its video log (``log.npz``)."""
    pytest.importorskip("rerun", reason='needs pip install ".[rerun]"')
    from mpcpush.cli import main
    from mpcpush.output.recording import VIDEO_LOG

    out = tmp_path_factory.mktemp("rerun")
    path = out / "push.rrd"
    assert main(["push", "--duration", "0.5", "--quiet", "--rerun", str(path), "--out", str(out / "p")]) == 0
    log = dict(np.load(out / "p" / "log.npz"))
    return path, log, {k: log[k] for k in VIDEO_LOG}


@pytest.fixture(scope="module")
def recording(pushed) -> tuple[Path, int]:
    """The recording's path and the number of frames logged."""
    path, _, video = pushed
    return path, len(video["t_video"])


def summary(path: Path) -> list[str]:
    """One line per chunk of the file's recording, opened by rerun (``entity rows=N ...``)."""
    from rerun.chunk import RrdReader

    return str(RrdReader(path).store().summary()).splitlines()


def test_rerun_opens_the_recording_with_every_entity(recording) -> None:
    """rerun reads the file back, with the robot, the object, the forces, the ZMP, the support
    polygon and the COG."""
    paths = {line.split()[0] for line in summary(recording[0])}
    assert ENTITIES <= paths


def test_each_frame_is_logged_on_the_sim_time_timeline(recording) -> None:
    """The measured COG is logged once per video frame, on the ``sim_time`` timeline."""
    path, frames = recording
    rows = [line for line in summary(path) if line.startswith("/com/measured ")]
    assert all("sim_time" in line for line in rows)
    assert sum(int(line.split("rows=")[1].split()[0]) for line in rows) == frames


def test_missing_rerun_is_one_line(monkeypatch: pytest.MonkeyPatch) -> None:
    """Without rerun-sdk, --rerun is refused before any work, naming the extra."""
    monkeypatch.setitem(sys.modules, "rerun", None)
    with pytest.raises(ScenarioError, match=r'pip install "mpcpush\[rerun\]"'):
        check_rrd(Path("run.rrd"))


def test_rerun_file_must_end_in_rrd() -> None:
    """--rerun run.mp4 is refused: a rerun recording is an .rrd."""
    with pytest.raises(ScenarioError, match=r"must end in \.rrd"):
        check_rrd(Path("run.mp4"))


def test_measured_cog_read_back_is_the_logged_one(pushed) -> None:
    """The ``/com/measured`` points rerun reads back are, at each frame's ``sim_time``, the
    log's COG of the last row at or before it (within float32's 1e-6 m), and the times are
    the video's frame instants (within rerun's 1 ns)."""
    from rerun.chunk import RrdReader

    path, log, video = pushed
    times, points = [], []
    for chunk in RrdReader(path).store().stream():
        if str(chunk.entity_path) == "/com/measured":
            batch = chunk.to_record_batch()
            times += [d.total_seconds() for d in batch.column("sim_time").to_pylist()]
            points += [p[0] for p in batch.column("Points3D:positions").to_pylist()]
    order = np.argsort(times)
    times, points = np.array(times)[order], np.array(points)[order]
    np.testing.assert_allclose(times, video["t_video"], rtol=0, atol=1e-9)
    rows = np.searchsorted(log["t"], video["t_video"] + 1e-9) - 1
    np.testing.assert_allclose(points, log["com"][rows], rtol=0, atol=1e-6)
