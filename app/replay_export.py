"""From the app: export the replay's timeline window (the palette's "Export the replay window", ctrl+o).

It asks for a folder (PromptScreen), then writes there, in a worker thread,
the CSV of each main topic the recording has (`recordings.export.MAIN_TOPICS`)
and the camera frames as PNG (`frames/`), for the part of the recording the
timeline shows (`ReplayService.window_ns()`: all of it unless zoomed). The
folder must be new or empty of those names: nothing is replaced. What was
written, or why not, goes to the Log pane. In a live session it says that it
works in replay (and that `rhino-lab export` works on any recording).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from app.lab.notes import note
from app.safe_text import shown
from app.screens.prompt import PromptScreen
from rhino.numbers import duration_text

if TYPE_CHECKING:
    from textual.screen import Screen

    from app.lab.session import LabSession

LIVE_REFUSAL = ("export of the replay window: works in replay (rhino-lab replay FILE); "
                "for a recording on disk: rhino-lab export FILE --topic T --csv OUT")


def default_folder(recording: Path, start_s: float, end_s: float) -> str:
    """A folder name for the window: `NAME-export-12.0-34.5s`.

    >>> default_folder(Path("/r/rhino-1.mcap"), 12.04, 34.5)
    'rhino-1-export-12.0-34.5s'
    """
    return f"{recording.stem}-export-{start_s:.1f}-{end_s:.1f}s"


def span_text(start_s: float, end_s: float) -> str:
    """A window of the recording as the timeline shows it (m:ss.s, rhino.numbers.duration_text).

    >>> span_text(0.2, 125.0)
    '0:00.2-2:05.0'
    """
    return f"{duration_text(start_s, 1)}-{duration_text(end_s, 1)}"


def summary_text(name: str, start_s: float, end_s: float, folder: Path, csvs: list, frames) -> str:
    """One log line: the window, the folder, each file with its rows.

    >>> from types import SimpleNamespace as NS
    >>> summary_text("a.mcap", 0, 2.5, Path("out"), [NS(path=Path("out/log.csv"), rows=3)], NS(count=4))
    'exported 0:00.0-0:02.5 of a.mcap to out: log.csv (3 rows), frames/ (4 PNG + index.csv)'
    """
    parts = [f"{r.path.name} ({r.rows} rows)" for r in csvs]
    if frames is not None:
        parts.append(f"frames/ ({frames.count} PNG + index.csv)")
    return f"exported {span_text(start_s, end_s)} of {name} to {folder}: {', '.join(parts) or 'nothing'}"


def ask_export_window(screen: Screen, lab: LabSession) -> None:
    """The palette command and the replay key (`screen` asks and notifies; the Log is the session's)."""
    replay = lab.mode.replay
    if replay is None:
        note(lab, LIVE_REFUSAL, "warning")
        screen.notify(LIVE_REFUSAL, severity="warning", timeout=8)
        return
    start_ns, end_ns = replay.window_ns()
    t0 = replay.clock.start_ns
    start_s, end_s = (start_ns - t0) / 1e9, (end_ns - t0) / 1e9
    default = default_folder(replay.path, start_s, end_s)
    title = (f"Export {span_text(start_s, end_s)} of {replay.path.name} (the timeline's window): a CSV for each "
             f"main topic and the camera frames as PNG, into a new folder (relative paths are in {Path.cwd()})")
    screen.app.push_screen(
        PromptScreen(title, [("folder", default)], "Export"),
        lambda values: values and export_in_background(screen, lab, values[0], replay.path, start_ns, end_ns, t0),
    )


def export_in_background(screen: Screen, lab: LabSession, folder_text: str, path: Path, start_ns: int, end_ns: int,
                         t0: int) -> None:
    """Write the export in a worker thread; the outcome goes to the Log pane."""
    folder_text = folder_text.strip()
    if not folder_text:
        note(lab, "export of the replay window: no folder given; nothing written", "warning")
        return
    folder = Path(folder_text).expanduser()
    span = ((start_ns - t0) / 1e9, (end_ns - t0) / 1e9)
    note(lab, f"exporting {span_text(*span)} of {shown(path.name)} to {shown(folder)} ...")

    def work() -> None:
        from recordings.errors import RecordingError
        from recordings.export import export_window
        from recordings.reader import Recording

        try:
            with Recording.open(path) as rec:  # its own reader: the replay clock's is not thread-safe
                csvs, frames = export_window(rec, folder, start_ns, end_ns)
        except RecordingError as exc:
            text, level = f"export of the replay window refused: {exc}", "error"
        except OSError as exc:
            text, level = f"export of the replay window failed: {folder}: {exc.strerror or exc}", "error"
        else:
            text, level = summary_text(path.name, *span, folder, csvs, frames), "info"
        screen.app.call_from_thread(_report, screen, lab, text, level)

    screen.run_worker(work, thread=True, name="export-window", group="export")


def _report(screen: Screen, lab: LabSession, text: str, level: str) -> None:
    text = shown(text)  # file and folder names, a recording's error: no markup of ours in it
    note(lab, text, level)
    screen.notify(text, severity="error" if level == "error" else "information", timeout=8)
