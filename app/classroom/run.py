"""`rhino-lab classroom`: the tiles, then a station's panes, then the tiles again, until ctrl+q.

The classroom's screen (`ClassroomApp`) returns the station chosen; its
panes open in the rhino-lab app in its watched mode (`RemoteStation`,
app/lab/remote.py: live, read-only, fed from the network by the same watcher),
and quitting that view comes back to the tiles with that station chosen.
The watcher stays joined to the network all along.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from app.cli.context import CliContext
    from app.network.classroom import ClassroomWatcher


def run_classroom_loop(ctx: CliContext, watcher: ClassroomWatcher) -> None:
    from app.classroom.screen import ClassroomApp
    from app.cli.app_cmd import settings_from_args
    from app.lab.remote import RemoteStation
    from app.main import make_app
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
        make_app(ctx.config, settings_from_args(ctx), remote=station).run()
