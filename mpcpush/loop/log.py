"""The log of a closed-loop run: one row per control step, written in place into chunk buffers
that go to a spool file on disk as they fill (memory bounded whatever the duration). Every
channel is described once, in :data:`CHANNELS`."""

from __future__ import annotations

import os
import tempfile
from collections.abc import Iterator, Mapping, MutableMapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mpcpush.errors import ChannelError

CHANNELS = {
    # the loop (every run)
    "t": "time since the start of the run [s]",
    "com_ref": "planned COG (x, y) [m]",
    "com_vel_ref": "planned COG velocity (x, y) [m/s]",
    "zmp_plan": "the plan's ZMP, eq (6) of the planned COG (x, y) [m]; while pushing, the "
                "virtual ZMP that leans by eq (1)",
    "com_cmd": "COG command after the DCM stabilizer (x, y) [m]",
    "com": "measured COG (x, y, z) [m]",
    "com_vel": "measured COG velocity (x, y, z) [m/s]",
    "dcm": "measured DCM, com + com_vel / omega (x, y) [m]",
    "zmp": "measured ZMP, centre of pressure of the floor contacts (x, y) [m], NaN without contact",
    "floor_force": "total floor force on the robot (x, y, z) [N]",
    "left_force_z": "vertical floor force on the left foot [N]",
    "right_force_z": "vertical floor force on the right foot [N]",
    "left_target": "left sole target position [m]",
    "right_target": "right sole target position [m]",
    "left_share": "support share of the left foot [-]",
    "left_foot": "measured left sole position [m]",
    "right_foot": "measured right sole position [m]",
    "support_drift": "measured minus planned support point (share-weighted soles, x, y) [m]",
    "q_target": "joint position targets [rad], in ``joint_names`` order",
    "base_tilt": "angle between the root body z axis and the vertical [rad]",
    # measured when the scene has hands and an object
    "left_hand": "measured left palm position [m]",
    "right_hand": "measured right palm position [m]",
    "object_pos": "measured position of the pushed object's centre [m]",
    # the pushing controller
    "hand_force": "hand force on the object from the wrist sensors, both hands (x, y, z) [N] "
                  "(the paper's f; f_x is its x)",
    # the steering controller (mpcpush/control/steering.py)
    "desired_force_lr": "desired force of the left and the right hand [N]",
    "steer": "the path follower: cross-track error [m], heading error [rad], path left [m]",
    "desired_force": "desired pushing force f_xd of eq (3) [N]",
    "zmp_expected": "expected real ZMP: zmp_plan plus eq (1)'s shift for f_xd (x, y) [m]",
    "hand_target_x": "hand target along x from eq (4) [m]",
    "pushing": "1 while the impedance pushes, else 0 [-]",
    "cycle": "index of the push/step cycle [-]",
    "phase": "stage of the cycle, a code of ``mpcpush.scenario.gait.PHASES``: 0 standing "
             "(the palms reach the object), 1 stepping phase in double support, 2 stepping "
             "phase in single support, 3 pushing phase [-]",
    # the continuous pushing gait's controller (also the channels above)
    "force_expected": "hand force the plan in force leans for (eq 1), section by section [N]",
    "force_limit": "largest hand force the support of the phase holds for the planned ZMP and "
                   "the expected force (the desired force's limit) [N]",
    "dcm_error": "measured minus planned DCM (x, y) [m] (what the step adjustment reads)",
    # the contact solver, after every control step (mpcpush.loop.contacts.ContactRecorder): the
    # state the last physics step of the row started from, at t with one MuJoCo step per
    # control step (500 Hz), at t + (control_every - 1) x 2 ms otherwise
    "left_sole_force": "floor force on the left foot from the contact solver (mj_contactForce "
                       "of its floor contacts), world (x, y, z) [N]; z >= 20 N: loaded",
    "right_sole_force": "floor force on the right foot from the contact solver, world (x, y, z) "
                        "[N]; z >= 20 N: loaded",
    "left_sole_pose": "left sole frame: position (x, y, z) and orientation quaternion "
                      "(w, x, y, z) [m, quaternion]",
    "right_sole_pose": "right sole frame: position (x, y, z) and orientation quaternion "
                       "(w, x, y, z) [m, quaternion]",
    "left_palm_force": "force of the left palm on the object from the contact solver "
                       "(palm-object contacts), world (x, y, z) [N]; zero without contact",
    "right_palm_force": "force of the right palm on the object from the contact solver, world "
                        "(x, y, z) [N]; zero without contact",
    "object_pose": "the pushed object: position of its centre (x, y, z) and orientation "
                   "quaternion (w, x, y, z) [m, quaternion]",
    # computed after the run
    "zmp_margin": "distance of the measured ZMP inside the hull of the soles carrying > 1 N "
                  "[m], NaN without support",
    "replan_t": "time of each replan of a pushing controller, one row per replan [s]",
    # one row per event, not per control step (in log.npz)
    "footsteps_planned": "the planned footsteps, each as planned when it landed (the plan in "
                         "force at its touchdown): rows t, side (0 left, 1 right), x, y, yaw "
                         "[s, -, m, m, rad]",
    "phase_schedule": "the planned phases in force, each plan from its start to the next "
                      "replan: rows t_begin, t_end, kind (0 double, 1 single, 2 stop, 3 push "
                      "support) [s, s, -]",
    # at the video's frame instants (30 per simulated second) instead of every control step,
    # in the log.npz of every push and walk, with or without a video (mpcpush.output.video.Recording)
    "t_video": "time of the state of each video frame, the first at or after k / 30 s [s]",
    "qpos_video": "MuJoCo generalised positions at t_video, one row per frame (N, nq) [m, "
                  "quaternion, rad]: ``mpcpush render`` makes the run's video from them",
    "scene_sha256": "SHA-256 of the scene's MJCF text, the model qpos_video belongs to (a string)",
}
"""Every log channel with its unit: one row per control step, except the video's."""


CHUNK_ROWS = 4096
"""Rows a log keeps in memory per channel (8 s at 500 Hz); every full chunk goes to its
spool file (:class:`Channels`), so a log's memory does not grow with the run's duration."""


class Channels:
    """Named channels of fixed-shape float rows, streamed to disk in chunks.

    A row is written in place into a chunk buffer (one array assignment per channel: no
    per-row arrays or lists, so logging costs a few microseconds per tick). When the buffers
    hold ``chunk`` rows they are appended to one spool file (an unlinked temporary file: it
    disappears with the log, even if the process is killed), channel after channel; reading a
    channel (:meth:`__getitem__`, :meth:`chunks`) reads its blocks back. Memory: the buffers,
    whatever the number of rows.
    """

    def __init__(self, shapes: Mapping[str, tuple[int, ...]], capacity: int = CHUNK_ROWS,
                 derived: tuple[str, ...] = ()) -> None:
        """Args:
            shapes: channel name → shape of one row (``()`` for a scalar), in row order.
            capacity: rows kept in memory per channel before a chunk goes to disk (at most
                :data:`CHUNK_ROWS`).
            derived: channels computed from the others once all rows are in (:meth:`fill`);
                :meth:`add` takes no value for them.
        """
        self.names = tuple(shapes)
        unknown = [d for d in derived if d not in shapes]
        if unknown:
            raise ChannelError(f"Channels: derived channels {unknown} are not channels")
        self._derived = frozenset(derived)
        chunk = min(max(capacity, 1), CHUNK_ROWS)
        self._buffers = [np.empty((chunk, *shape)) for shape in shapes.values()]
        self._added = [b for name, b in zip(self.names, self._buffers, strict=True)
                       if name not in self._derived]
        self._spool: Any = None  # the temporary file, made at the first full chunk
        self._end = 0  # bytes written to it
        self._blocks: list[list[tuple[int, int]]] = [[] for _ in self.names]  # (offset, rows)
        self._stored = 0  # rows on disk (per channel)
        self._fill = 0  # rows in the buffers
        self._size = 0

    def add(self, *values: Any) -> None:
        """Append one row: one value per channel that is not derived, in :attr:`names` order."""
        n = self._fill
        if n == len(self._buffers[0]):
            self._flush()
            n = 0
        for buffer, value in zip(self._added, values, strict=True):
            buffer[n] = value
        self._fill = n + 1
        self._size += 1

    def _flush(self) -> None:
        """The buffered rows of every channel to the end of the spool file."""
        n = self._fill
        if n == 0:
            return
        if self._spool is None:
            self._spool = tempfile.TemporaryFile(prefix="mpcpush-log-")
        fd = self._spool.fileno()
        for blocks, buffer in zip(self._blocks, self._buffers, strict=True):
            data = buffer[:n].data.cast("B")
            written = 0
            while written < len(data):
                written += os.pwrite(fd, data[written:], self._end + written)
            blocks.append((self._end, n))
            self._end += len(data)
        self._stored += n
        self._fill = 0

    def _read(self, k: int, offset: int, out: np.ndarray) -> None:
        self._spool.seek(offset)
        if self._spool.readinto(out.data.cast("B")) != out.nbytes:
            raise ChannelError(f"Channels: the spool file of {self.names[k]!r} is short")

    def chunks(self, key: str) -> Iterator[np.ndarray]:
        """The rows of channel ``key`` in blocks of at most a chunk (new arrays)."""
        k = self.names.index(key)
        buffer = self._buffers[k]
        for offset, rows in self._blocks[k]:
            out = np.empty((rows, *buffer.shape[1:]))
            self._read(k, offset, out)
            yield out
        if self._fill:
            yield buffer[:self._fill].copy()

    def shape(self, key: str) -> tuple[int, ...]:
        """The shape of channel ``key``'s array: (rows, *row shape)."""
        return (self._size, *self._buffers[self.names.index(key)].shape[1:])

    def append(self) -> tuple[int, list[np.ndarray]]:
        """Append one row that the caller writes in place: its index in the chunk buffers and
        every channel's buffer, in :attr:`names` order (``buffers[k][n] = ...``; valid until
        the next append, which may send the chunk to the spool). Every channel of the row must
        be written."""
        n = self._fill
        if n == len(self._buffers[0]):
            self._flush()
            n = 0
        self._fill = n + 1
        self._size += 1
        return n, self._buffers

    def fill(self, name: str, rows: Any) -> None:
        """Write every row of the derived channel ``name`` at once (after the last :meth:`add`)."""
        if name not in self._derived:
            raise ChannelError(f"Channels.fill: {name!r} is not a derived channel")
        k = self.names.index(name)
        values = np.broadcast_to(np.asarray(rows, dtype=float), self.shape(name))
        start = 0
        for offset, n in self._blocks[k]:
            block = np.ascontiguousarray(values[start:start + n])
            os.pwrite(self._spool.fileno(), block.data.cast("B"), offset)
            start += n
        self._buffers[k][:self._fill] = values[start:]

    def __len__(self) -> int:
        return self._size

    def __contains__(self, key: object) -> bool:
        return key in self.names

    def __getitem__(self, key: str) -> np.ndarray:
        """A copy of the rows of channel ``key``."""
        out = np.empty(self.shape(key))
        start = 0
        for block in self.chunks(key):
            out[start:start + len(block)] = block
            start += len(block)
        return out

    def arrays(self) -> LogArrays:
        """Every channel's rows, read from disk when asked (:class:`LogArrays`)."""
        return LogArrays(self)


class LogArrays(MutableMapping[str, np.ndarray]):
    """The arrays of a log as a mapping: a channel is read (a new array) each time it is asked
    for, so that only the channels in use are in memory; other arrays can be added (kept in
    memory), and the channels of other logs (:meth:`update` with a ``LogArrays``: the contact
    recorder's, still on disk). :meth:`chunks` gives any array in blocks: ``mpcpush.files``
    writes a ``log.npz`` from it a block at a time. Pickled as a plain dict."""

    def __init__(self, rows: Channels, extra: Mapping[str, Any] | None = None,
                 more: tuple[Channels, ...] = ()) -> None:
        self._sources = (rows, *more)
        self._extra: dict[str, Any] = dict(extra or {})

    def _source(self, key: str) -> Channels | None:
        return next((rows for rows in self._sources if key in rows), None)

    def __getitem__(self, key: str) -> np.ndarray:
        if key in self._extra:
            return self._extra[key]
        rows = self._source(key)
        if rows is None:
            raise KeyError(key)
        return rows[key]

    def __setitem__(self, key: str, value: Any) -> None:
        if self._source(key) is not None:
            raise ChannelError(f"LogArrays: {key!r} is a logged channel; it cannot be replaced")
        self._extra[key] = value

    def __delitem__(self, key: str) -> None:
        del self._extra[key]

    def __iter__(self) -> Iterator[str]:
        for rows in self._sources:
            yield from rows.names
        yield from self._extra

    def __len__(self) -> int:
        return sum(len(rows.names) for rows in self._sources) + len(self._extra)

    def update(self, other: Any = (), /, **kwargs: Any) -> None:
        """Add arrays; another ``LogArrays``'s channels join these ones unread (its added
        arrays are copied in); a logged channel is not replaced (:class:`ChannelError`)."""
        if isinstance(other, LogArrays):
            for name in other:
                if name in self:
                    raise ChannelError(f"LogArrays: {name!r} is in both logs")
            self._sources = (*self._sources, *other._sources)
            self._extra.update(other._extra)
            other = ()
        super().update(other, **kwargs)

    def with_extra(self, extra: Mapping[str, Any]) -> LogArrays:
        """A new mapping of the same channels with these arrays added too (``extra`` last)."""
        return LogArrays(self._sources[0], {**self._extra, **extra}, self._sources[1:])

    def chunks(self, key: str) -> Iterator[np.ndarray]:
        """The array ``key`` in blocks of rows (a whole added array as one block)."""
        if key in self._extra:
            yield np.asarray(self._extra[key])
            return
        rows = self._source(key)
        if rows is None:
            raise KeyError(key)
        yield from rows.chunks(key)

    def shape(self, key: str) -> tuple[int, ...]:
        """The shape of array ``key`` (without reading it)."""
        if key in self._extra:
            return np.shape(self._extra[key])
        rows = self._source(key)
        if rows is None:
            raise KeyError(key)
        return rows.shape(key)

    def __reduce__(self) -> tuple[Any, ...]:
        return (dict, (list(self.items()),))


OUTCOMES = ("ok", "fell", "diverged")
"""How a run ended: it ran to its end, the fall detector fired, or the simulation diverged."""


@dataclass
class RunLog:
    """Channels of a run (see :data:`CHANNELS`) and how it ended.

    Attributes:
        joint_names: names of the ``q_target`` columns.
        fell_at: time of the fall [s], ``None`` if the robot stood.
        fall_reason: why the fall detector fired.
        diverged_at: time the simulation diverged [s] (MuJoCo's bad-acceleration warning).
        mujoco_warnings: MuJoCo's warnings during the run (scene compilation included), in the
            order it issued them.
        wall_time: wall-clock duration of the loop [s].
        sim_time: simulated duration [s].
        dt: control period, the time between two rows [s].
    """

    joint_names: list[str] = field(default_factory=list)
    fell_at: float | None = None
    fall_reason: str | None = None
    diverged_at: float | None = None
    mujoco_warnings: list[str] = field(default_factory=list)
    wall_time: float = 0.0
    sim_time: float = 0.0
    dt: float = 0.0
    _rows: Channels | None = field(default=None, repr=False)

    def start(self, shapes: Mapping[str, tuple[int, ...]], capacity: int = CHUNK_ROWS,
              derived: tuple[str, ...] = ()) -> None:
        """Allocate the channels ``shapes`` (name → row shape, in row order) for :meth:`add`;
        the ``derived`` ones are written by :meth:`fill` at the end."""
        unknown = [k for k in shapes if k not in CHANNELS]
        if unknown:
            raise ChannelError(f"RunLog.start: channels without a description in CHANNELS: {unknown}")
        self._rows = Channels(shapes, capacity, derived)

    def add(self, *values: Any) -> None:
        """Add one row, values in the order of the channels given to :meth:`start` (fast path)."""
        assert self._rows is not None, "RunLog.add before RunLog.start"
        self._rows.add(*values)

    def fill(self, name: str, rows: Any) -> None:
        """Write all rows of the derived channel ``name`` (:meth:`Channels.fill`)."""
        assert self._rows is not None, "RunLog.fill before RunLog.start"
        self._rows.fill(name, rows)

    def __getitem__(self, key: str) -> np.ndarray:
        """The array of channel ``key`` (rows in time)."""
        if self._rows is None or key not in self._rows:
            logged = [] if self._rows is None else sorted(self._rows.names)
            raise ChannelError(f"RunLog: no channel {key!r}; logged: {logged}")
        return self._rows[key]

    def __contains__(self, key: object) -> bool:
        return self._rows is not None and key in self._rows

    def __len__(self) -> int:
        return 0 if self._rows is None else len(self._rows)

    @property
    def names(self) -> tuple[str, ...]:
        """The logged channels, in row order."""
        return () if self._rows is None else self._rows.names

    @property
    def fell(self) -> bool:
        """Whether the fall detector fired."""
        return self.fell_at is not None

    @property
    def outcome(self) -> str:
        """``"diverged"``, ``"fell"`` or ``"ok"`` (:data:`OUTCOMES`)."""
        if self.diverged_at is not None:
            return "diverged"
        return "fell" if self.fell else "ok"

    @property
    def real_time_factor(self) -> float:
        """Simulated time over wall-clock time [-]."""
        return self.sim_time / self.wall_time if self.wall_time > 0.0 else float("nan")

    def com_error(self, relative: bool = False) -> np.ndarray:
        """Horizontal distance between measured and planned COG at each row [m].

        With ``relative``, both are taken relative to their support point (measured soles for
        the measured COG, planned soles for the plan), which removes the drift of the feet.
        """
        error = self["com"][:, :2] - self["com_ref"]
        if relative:
            error = error - self["support_drift"]
        return np.linalg.norm(error, axis=1)

    def arrays(self) -> LogArrays:
        """Every logged channel, rows in time, read from disk when asked (:class:`LogArrays`)."""
        return (self._rows if self._rows is not None else Channels({})).arrays()
