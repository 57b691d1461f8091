"""``--rerun FILE.rrd``: a run's bodies, object, forces, ZMP, support polygon, COG and plan over
the simulated time in a rerun recording that rerun opens."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from mpcpush.errors import ScenarioError
from mpcpush.output.rerun import check_rrd

ENTITIES = {"/robot/skeleton", "/object", "/forces/hands", "/zmp/measured", "/zmp/planned",
            "/support", "/com/measured", "/com/planned"}


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> tuple[Path, int]:
    """A 0.5 s push written as a rerun recording; its path and the number of frames logged."""
    pytest.importorskip("rerun", reason='needs pip install ".[rerun]"')
    from mpcpush.jobs.push import PushOptions, push_scene, run_push
    from mpcpush.output.rerun import write_rrd
    from mpcpush.scenario.gait import PHASES

    options = PushOptions(duration=0.5)
    result = run_push(options)
    path = tmp_path_factory.mktemp("rerun") / "push.rrd"
    video = result.video_log
    write_rrd(path, push_scene(options).model, video["t_video"], video["qpos_video"], result.arrays,
              options.body.sole, PHASES)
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
