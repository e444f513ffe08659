"""A station's message holding NaN, watched from the classroom (issue 25): dropped and counted,
never handed to the watched view (whose arm views would have crashed on it)."""

from __future__ import annotations

from types import SimpleNamespace

from app.network.classroom import ClassroomWatcher
from app.network.lab_net import NetOptions, topic_key
from recordings.codec import encode
from rhino.topics.bus import SIM_WORLD
from tests.recording_samples import NAN_WORLD, WORLD


class _Session:
    def __init__(self) -> None:
        self.callbacks = []

    def declare_subscriber(self, key, callback):
        self.callbacks.append(callback)
        return SimpleNamespace(undeclare=lambda: None)


def _sample(key: str, data: bytes):
    return SimpleNamespace(key_expr=key, payload=SimpleNamespace(to_bytes=lambda: data))


def test_a_watched_world_with_nan_is_dropped_and_the_good_ones_go_on():
    watcher = ClassroomWatcher(NetOptions(endpoint="tcp/127.0.0.1:7447"))
    watcher._session = _Session()  # the network's part is not what is tested here
    shown = []
    watcher.feed("b1", lambda topic, message: shown.append((topic, message)))
    (on_sample,) = watcher._session.callbacks
    key = topic_key("b1", SIM_WORLD)
    for world in (WORLD, NAN_WORLD, WORLD):
        on_sample(_sample(key, encode("rhino.SimWorld", world, 1)))
    assert [topic for topic, _ in shown] == [SIM_WORLD, SIM_WORLD]
    assert all(message == WORLD for _, message in shown)
    assert watcher.dropped == 1
