"""`rhino-lab classroom`'s loop: the tiles, the chosen station's app, the tiles again (app/classroom/run.py).

The loop is handed the function that makes the station's app (the command line's
config and settings are app/cli/lab_cmds.py's), so it imports nothing of the CLI.
"""

from app.classroom import run


class _Watcher:
    def __init__(self) -> None:
        self.fed: list[str] = []
        self.estopped: list[str] = []

    def feed(self, name, publish):
        self.fed.append(name)
        return lambda: None

    def estop(self, name):
        self.estopped.append(name)
        return ()


def test_the_chosen_station_opens_in_the_app_it_is_handed_then_the_tiles_come_back(monkeypatch):
    choices = ["bench2", None]  # what the tiles return each time they run (None: ctrl+q)
    tiles_selected: list[str | None] = []
    opened: list[str] = []

    class Tiles:
        def __init__(self, watcher, selected=None) -> None:
            tiles_selected.append(selected)

        def run(self):
            return choices.pop(0)

    class StationApp:
        def __init__(self, station) -> None:
            self.station = station

        def run(self) -> None:
            opened.append(self.station.name)
            self.station.start_feed(lambda topic, message: None)
            self.station.estop()

    monkeypatch.setattr("app.classroom.screen.ClassroomApp", Tiles)
    monkeypatch.setattr("app.widgets.pixel_view.detect", lambda: None)
    watcher = _Watcher()
    run.run_classroom_loop(watcher, StationApp)
    assert opened == ["bench2"]
    assert watcher.fed == ["bench2"] and watcher.estopped == ["bench2"]
    assert tiles_selected == [None, "bench2"]  # back on the tiles with that station chosen
