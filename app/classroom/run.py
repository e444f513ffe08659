"""`rhino-lab classroom`: the tiles, then a station's panes, then the tiles again, until ctrl+q.

The classroom's screen (`ClassroomApp`) returns the station chosen; its
panes open in the rhino-lab app in its watched mode (`RemoteStation`,
app/lab/remote.py: live, read-only, fed from the network by the same watcher),
and quitting that view comes back to the tiles with that station chosen.
The watcher stays joined to the network all along.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from textual.app import App

    from app.lab.remote import RemoteStation
    from app.network.classroom import ClassroomWatcher


def run_classroom_loop(watcher: ClassroomWatcher, station_app: Callable[[RemoteStation], App]) -> None:
    """`station_app(station)` is the rhino-lab app watching `station` (the command line's
    config and settings: app/cli/lab_cmds.py), run until its ctrl+q."""
    from app.classroom.screen import ClassroomApp
    from app.lab.remote import RemoteStation
    from app.widgets import pixel_view

    pixel_view.detect()  # the thumbnails in true pixels where the terminal has them
    chosen: str | None = None
    while True:
        chosen = ClassroomApp(watcher, selected=chosen).run()
        if chosen is None:
            return
        name = chosen
        station = RemoteStation(name, lambda publish, name=name: watcher.feed(name, publish),
                                lambda name=name: watcher.estop(name))
        station_app(station).run()
