"""A classroom without a network, for the screen's tests: a never-started watcher fed by hand."""

from __future__ import annotations

import contextlib

import numpy as np

from app.network.classroom import ClassroomWatcher, EstopReply
from app.network.lab_net import NetOptions
from rhino.topics.station_status import StationStatus
from tests.functional.conftest import _wait_for

JOINTS = ("joint1", "joint2", "joint3", "joint4", "joint5")
S = 1_000_000_000  # ns a second


class FakeClock:
    """The watcher's monotonic clock, moved by the test."""

    def __init__(self) -> None:
        self.now_ns = 0

    def __call__(self) -> int:
        return self.now_ns


def status(name: str, **changes) -> StationStatus:
    fields = dict(station=name, robot="simulator", state="idle", estopped=False, last_error="",
                  recording=f"{name}-20261217.mcap", joint_names=JOINTS, angles_deg=(10.0, -20.5, 30.0, 0.0, 5.0))
    fields.update(changes)
    return StationStatus(**fields)


def thumbnail(bgr: tuple[int, int, int]) -> np.ndarray:
    """A 160 x 120 frame: a block of `bgr` on a grey table."""
    image = np.full((120, 160, 3), 90, np.uint8)
    image[40:80, 60:100] = bgr
    return image


def make_watcher(clock: FakeClock, endpoint: str | None = "tcp/127.0.0.1:7447") -> ClassroomWatcher:
    return ClassroomWatcher(NetOptions(endpoint=endpoint), clock_ns=clock)


class FakeEstop:
    """`watcher.estop` that records the stations asked and answers with `replies(station)`."""

    def __init__(self, replies) -> None:
        self.asked: list[str | None] = []
        self.replies = replies

    def __call__(self, station: str | None) -> tuple[EstopReply, ...]:
        self.asked.append(station)
        return tuple(self.replies(station))


wait_until = _wait_for  # the functional tests' wait (tests/functional/conftest.py)


@contextlib.asynccontextmanager
async def opened(watcher: ClassroomWatcher, count: int, size: tuple[int, int] = (120, 40)):
    """A classroom app on `watcher`, running, once it shows `count` tiles: yields (app, pilot)."""
    from app.classroom import ClassroomApp

    app = ClassroomApp(watcher)
    async with app.run_test(size=size) as pilot:
        await wait_until(pilot, lambda: len(app.views) == count, what=f"{count} tiles")
        yield app, pilot
