"""A recording on disk as the commands read it (`info`, `cat`, `replay`, `export`): opened, and
judged fit to replay."""

from __future__ import annotations

from typing import TYPE_CHECKING

from app.cli.context import CliError

if TYPE_CHECKING:
    from recordings.reader import Recording, RecordingSummary


def open_recording(path: str) -> Recording:
    """The recording at `path`; a FIFO, a device or a file that does not read is a CliError."""
    from recordings.errors import RecordingError
    from recordings.reader import Recording

    try:
        return Recording.open(path)
    except RecordingError as exc:
        raise CliError(str(exc)) from None


def replay_refusal(path: str, s: RecordingSummary) -> str:
    """Why `path` cannot be replayed ("" if it can).

    An unfinished file is refused even if part of it reads: `recover` makes
    it whole (and indexed, so seeking is quick) without losing its source.
    """
    from recordings.reader import NO_FOOTER
    from recordings.recorder import is_being_recorded

    if is_being_recorded(path):
        return f"{path}: a running session is still recording it; replay it once that session has ended"
    if s.message_count == 0:
        what = "only an MCAP header" if not s.topics and not s.chunk_count else "no readable message"
        damage = f"; {s.problem}" if s.problem and s.problem != NO_FOOTER else ""
        return f"{path}: holds no messages ({what}{damage}); nothing to replay"
    if not s.finished:
        return (f"{path}: unfinished recording ({s.message_count} readable messages; {s.problem}); "
                f"`rhino-lab recover {path}` makes it whole, then replay the recovered file")
    return ""
