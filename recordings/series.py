"""The joint angles of a recording as arrays, for the joint-angle plot.

`joint_series(recording)` reads `/robot/joint_states` (angles in degrees, as on
the bus); `JointSeries.window(start_ns, end_ns, max_points)` cuts a time window
and thins it to at most `max_points` samples (a plot has a few hundred columns).

>>> s = JointSeries(("joint1",), np.array([0, 10, 20, 30]), np.array([[0.0], [1.0], [2.0], [3.0]]))
>>> w = s.window(10, 25); w.times_ns.tolist(), w.angles_deg[:, 0].tolist()
([10, 20], [1.0, 2.0])
>>> len(JointSeries(("j",), np.arange(1000), np.zeros((1000, 1))).window(0, 1000, max_points=100).times_ns)
100
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from recordings.codec import DecodeError, decode
from recordings.reader import Recording
from rhino.topics.bus import JOINT_STATES


@dataclass(frozen=True)
class JointSeries:
    """Joint angles over time: `angles_deg[i, j]` is joint `names[j]` at `times_ns[i]` (log time)."""

    names: tuple[str, ...]
    times_ns: np.ndarray
    angles_deg: np.ndarray

    def window(self, start_ns: int, end_ns: int, max_points: int | None = None) -> JointSeries:
        """The samples with start_ns <= t <= end_ns, every k-th one if more than `max_points`."""
        i0 = int(np.searchsorted(self.times_ns, start_ns, side="left"))
        i1 = int(np.searchsorted(self.times_ns, end_ns, side="right"))
        step = 1 if not max_points or i1 - i0 <= max_points else -(-(i1 - i0) // max_points)
        return JointSeries(self.names, self.times_ns[i0:i1:step], self.angles_deg[i0:i1:step])

    def without_repeats(self) -> JointSeries:
        """Only the ends of each run of equal samples (an arm standing still is two points, not hundreds).

        >>> s = JointSeries(("j",), np.arange(6), np.array([[0.0], [0], [0], [1], [1], [1]]))
        >>> s.without_repeats().times_ns.tolist()
        [0, 2, 3, 5]
        """
        n = len(self.times_ns)
        if n <= 2:
            return self
        changed = np.any(self.angles_deg[1:] != self.angles_deg[:-1], axis=1)  # row i+1 differs from row i
        keep = np.ones(n, dtype=bool)
        keep[1:-1] = changed[:-1] | changed[1:]  # a run's first (differs from before) or last (after differs)
        return JointSeries(self.names, self.times_ns[keep], self.angles_deg[keep])

    def __len__(self) -> int:
        return len(self.times_ns)


def joint_series(recording: Recording) -> JointSeries:
    """Every `/robot/joint_states` message of `recording` (the joints of the first one; others skipped)."""
    names: tuple[str, ...] | None = None
    times: list[int] = []
    rows: list[tuple[float, ...]] = []
    for raw in recording.iter_messages([JOINT_STATES]):
        try:
            message = decode(raw.schema_name, raw.data)
        except DecodeError:
            continue
        these = tuple(j.name for j in message.joints)
        if names is None:
            names = these
        if these != names:
            continue
        times.append(raw.log_time_ns)
        rows.append(message.angles_deg)
    width = len(names or ())
    return JointSeries(names or (), np.array(times, dtype=np.int64),
                       np.array(rows, dtype=float).reshape(len(rows), width))
